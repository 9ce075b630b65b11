// parse_json_text (json_reader.hpp): JSON text to a DOM through nlohmann's SAX interface, with the JSON
// path of the value being parsed tracked, so that a syntax error is reported with its line and column,
// and a number overflowing a double (nlohmann's out_of_range.406) or a duplicate key (which nlohmann
// would resolve silently to the last one) as a ConfigError at its path.
#include "quadsim/io/json_reader.hpp"

#include <algorithm>
#include <cctype>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

namespace quadsim::io {

using nlohmann::json;

namespace {

std::string line_column(const std::string& text, std::size_t byte) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i + 1 < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

/// The word (letters, digits, sign, dot) around byte offset `byte` (1-based, as nlohmann counts).
std::string word_at(const std::string& text, std::size_t byte) {
  auto in_word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.'; };
  std::size_t b = std::min(byte == 0 ? 0 : byte - 1, text.size());
  while (b > 0 && in_word(text[b - 1])) --b;
  std::size_t e = b;
  while (e < text.size() && in_word(text[e])) ++e;
  return text.substr(b, e - b);
}

/// NaN, Infinity, inf, -Infinity, ... (what other tools write for non-finite numbers).
bool is_non_finite_word(std::string w) {
  if (!w.empty() && (w[0] == '-' || w[0] == '+')) w.erase(0, 1);
  for (char& c : w) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return w == "nan" || w == "inf" || w == "infinity";
}

/// nlohmann's message without its own "[json.exception.parse_error.101] parse error at line L, column C: "
/// (the position is given once, ours).
std::string without_position(const std::string& what) {
  const std::size_t p = what.find("parse error at line ");
  const std::size_t colon = p == std::string::npos ? p : what.find(": ", p);
  return colon == std::string::npos ? what : what.substr(colon + 2);
}

// SAX handler: nlohmann's own DOM builder plus the JSON path of the value being parsed, so that a
// number overflow (1e999, which nlohmann refuses as out_of_range.406) and a duplicate key (which
// nlohmann would silently resolve to the last one) are reported at their path.
class PathTrackingSax {
 public:
  PathTrackingSax(json& root, const std::string& text) : dom_(root, true), text_(text) {}

  bool null() { return element(), dom_.null(); }
  bool boolean(bool v) { return element(), dom_.boolean(v); }
  bool number_integer(json::number_integer_t v) { return element(), dom_.number_integer(v); }
  bool number_unsigned(json::number_unsigned_t v) { return element(), dom_.number_unsigned(v); }
  bool number_float(json::number_float_t v, const json::string_t& s) { return element(), dom_.number_float(v, s); }
  bool string(json::string_t& v) { return element(), dom_.string(v); }
  bool binary(json::binary_t& v) { return element(), dom_.binary(v); }
  bool start_object(std::size_t n) {
    element();
    frames_.push_back(Frame{});
    return dom_.start_object(n);
  }
  bool key(json::string_t& k) {
    Frame& f = frames_.back();
    f.key = k;
    f.has_key = true;
    if (!f.keys.insert(k).second) throw ConfigError(path(false), "duplicate key (each key may appear once)");
    return dom_.key(k);
  }
  bool end_object() {
    frames_.pop_back();
    return dom_.end_object();
  }
  bool start_array(std::size_t n) {
    element();
    Frame f;
    f.array = true;
    frames_.push_back(f);
    return dom_.start_array(n);
  }
  bool end_array() {
    frames_.pop_back();
    return dom_.end_array();
  }
  template <class Exception>
  bool parse_error(std::size_t byte, const std::string& token, const Exception& e) {
    const std::string where = line_column(text_, byte);
    if constexpr (std::is_same_v<Exception, json::out_of_range>) {
      const std::string p = path(true);
      throw ConfigError(p.empty() ? "(top level)" : p,
                        "must be a finite number (got " + token + ", which overflows a double; " + where + ")");
    }
    if (const std::string word = word_at(text_, byte); is_non_finite_word(word))
      throw ConfigError(path(true), word + " is not JSON; use null or a number (" + where + ")");
    throw ConfigError("", "malformed JSON at " + where + ": " + without_position(e.what()));
  }

 private:
  struct Frame {
    bool array = false;
    std::size_t count = 0;  // array: elements started
    bool has_key = false;   // object: a key was read
    std::string key;        // object: the last key read
    std::set<std::string> keys;
  };
  void element() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().count;
  }
  /// The path of the value being parsed; `pending`: the innermost array's next element is not started yet.
  std::string path(bool pending) const {
    std::string p;
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      const Frame& f = frames_[i];
      if (f.array) {
        const bool top = i + 1 == frames_.size();
        p += "[" + std::to_string(top && pending ? f.count : f.count - 1) + "]";
      } else if (f.has_key) {
        p += (p.empty() ? "" : ".") + f.key;
      } else {
        break;
      }
    }
    return p;
  }

  nlohmann::detail::json_sax_dom_parser<json> dom_;
  const std::string& text_;
  std::vector<Frame> frames_;
};

}  // namespace

json parse_json_text(const std::string& text) {
  json doc;
  PathTrackingSax sax(doc, text);
  try {
    json::sax_parse(text, &sax);
  } catch (const json::exception& e) {  // none expected: parse_error() turns errors into ConfigError
    throw ConfigError("", std::string("malformed JSON: ") + e.what());
  }
  return doc;
}

}  // namespace quadsim::io
