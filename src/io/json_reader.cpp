// Validating reads from a JSON object (JsonObject): the typed accessors, the required/unknown-key checks
// with their "did you mean" hints, and the bounded rendering of values in messages — see json_reader.hpp.
// The parser that reports syntax errors, overflows and duplicate keys at their path is json_parse.cpp.
#include "quadsim/io/json_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>

namespace quadsim::io {

using nlohmann::json;

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

namespace {
// Renders at most about `limit` characters: dump() of a huge or deeply nested value would be slow
// and, for a nesting depth of ~10^5, overflow the stack (dump recurses).
void render_bounded(const json& v, std::string& out, std::size_t limit) {
  if (out.size() > limit) return;
  if (v.is_array()) {
    out += '[';
    for (auto it = v.begin(); it != v.end() && out.size() <= limit; ++it) {
      if (it != v.begin()) out += ',';
      render_bounded(*it, out, limit);
    }
    out += ']';
  } else if (v.is_object()) {
    out += '{';
    for (auto it = v.begin(); it != v.end() && out.size() <= limit; ++it) {
      if (it != v.begin()) out += ',';
      out += json(it.key()).dump() + ':';
      render_bounded(it.value(), out, limit);
    }
    out += '}';
  } else {
    out += v.dump();
  }
}
}  // namespace

std::string describe(const json& v) {
  std::string s;
  render_bounded(v, s, 60);
  if (s.size() > 60) {
    std::size_t cut = 57;
    while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;  // keep UTF-8 whole
    s = s.substr(0, cut) + "...";
  }
  return s;
}

namespace {
std::string type_name(const json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "a boolean";
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  return "an object";
}
std::string fmt(double x) { return format_number(x); }
/// "null", or the kind and the value ("a string \"abc\"").
std::string got(const json& v) { return v.is_null() ? "null" : type_name(v) + " " + describe(v); }
}  // namespace

std::string format_number(double x) {
  std::ostringstream o;
  o.precision(10);
  o << x;
  return o.str();
}

JsonObject::JsonObject(const json& value, std::string path) : value_(&value), path_(std::move(path)) {
  if (!value.is_object())
    throw ConfigError(path_.empty() ? "(top level)" : path_, "must be an object (got " + type_name(value) + ")");
}

std::string JsonObject::child_path(const std::string& key) const {
  if (key.empty()) return path_;  // fail("", ...) is about this object itself
  return path_.empty() ? key : path_ + "." + key;
}

bool JsonObject::has(const std::string& key) const { return value_->contains(key); }

void JsonObject::accept(const std::string& key) const { used_.insert(key); }

const json& JsonObject::raw(const std::string& key) const { return required(key); }

void JsonObject::fail(const std::string& key, const std::string& message) const {
  throw ConfigError(child_path(key), message);
}

const json& JsonObject::required(const std::string& key) const {
  used_.insert(key);
  auto it = value_->find(key);
  if (it == value_->end()) {
    // Name a present key that is probably meant: a near miss or the same name in another unit.
    std::string hint;
    const auto stem = [](const std::string& k) {
      for (const char* suf : {"_rad", "_deg", "_hz", "_s"}) {
        const std::string f = suf;
        if (k.size() > f.size() && k.compare(k.size() - f.size(), f.size(), f) == 0) return k.substr(0, k.size() - f.size());
      }
      return k;
    };
    for (auto other = value_->begin(); other != value_->end() && hint.empty(); ++other)
      if (edit_distance(other.key(), key) <= 2 || (stem(other.key()) == stem(key) && other.key() != key))
        hint = " (found \"" + other.key() + "\": did you mean \"" + key + "\"?)";
    fail(key, "required key is missing" + hint);
  }
  return *it;
}

double JsonObject::as_number(const json& v, const std::string& path) const {
  if (!v.is_number()) throw ConfigError(path, "must be a number (got " + got(v) + ")");
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw ConfigError(path, "must be finite (got " + describe(v) + ")");
  return x;
}

double JsonObject::number(const std::string& key) const { return as_number(required(key), child_path(key)); }
double JsonObject::number(const std::string& key, double fallback) const {
  return has(key) ? number(key) : (accept(key), fallback);
}
double JsonObject::positive(const std::string& key) const {
  const double x = number(key);
  if (!(x > 0)) fail(key, "must be > 0 (got " + fmt(x) + ")");
  return x;
}
double JsonObject::positive(const std::string& key, double fallback) const {
  return has(key) ? positive(key) : (accept(key), fallback);
}
double JsonObject::nonnegative(const std::string& key) const {
  const double x = number(key);
  if (!(x >= 0)) fail(key, "must be >= 0 (got " + fmt(x) + ")");
  return x;
}
double JsonObject::nonnegative(const std::string& key, double fallback) const {
  return has(key) ? nonnegative(key) : (accept(key), fallback);
}

long JsonObject::integer(const std::string& key, long fallback, long min, long max) const {
  if (!has(key)) {
    accept(key);
    return fallback;
  }
  const json& v = required(key);
  if (!v.is_number_integer() && !(v.is_number_float() && std::floor(v.get<double>()) == v.get<double>()))
    fail(key, "must be an integer (got " + describe(v) + ")");
  auto range_error = [&] {
    fail(key, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "] (got " + describe(v) + ")");
  };
  // Integers are compared exactly (a seed above 2^53 must not round through a double).
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (max < 0 || u > static_cast<std::uint64_t>(max) || (min > 0 && u < static_cast<std::uint64_t>(min))) range_error();
    return static_cast<long>(u);
  }
  if (v.is_number_integer()) {
    const std::int64_t i = v.get<std::int64_t>();
    if (i < min || i > max) range_error();
    return static_cast<long>(i);
  }
  const double d = v.get<double>();
  if (d < static_cast<double>(min) || d > static_cast<double>(max)) range_error();
  return static_cast<long>(d);
}

bool JsonObject::boolean(const std::string& key, bool fallback) const {
  if (!has(key)) {
    accept(key);
    return fallback;
  }
  const json& v = required(key);
  if (!v.is_boolean()) fail(key, "must be true or false (got " + describe(v) + ")");
  return v.get<bool>();
}

std::string JsonObject::string(const std::string& key) const {
  const json& v = required(key);
  if (!v.is_string()) fail(key, "must be a string (got " + got(v) + ")");
  return v.get<std::string>();
}
std::string JsonObject::string(const std::string& key, const std::string& fallback) const {
  return has(key) ? string(key) : (accept(key), fallback);
}

std::string JsonObject::choice(const std::string& key, const std::vector<std::string>& allowed,
                               const std::optional<std::string>& fallback) const {
  if (!has(key) && fallback) {
    accept(key);
    return *fallback;
  }
  const std::string s = string(key);
  if (std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
    std::string hint;
    for (const auto& a : allowed)
      if (edit_distance(a, s) <= 2) hint = "; did you mean \"" + a + "\"?";
    fail(key, "must be one of " + list + " (got \"" + s + "\")" + hint);
  }
  return s;
}

Eigen::VectorXd JsonObject::vector(const std::string& key, int length, bool positive) const {
  const json& v = required(key);
  const std::string p = child_path(key);
  if (!v.is_array()) throw ConfigError(p, "must be an array of " + std::to_string(length) + " numbers (got " + describe(v) + ")");
  if (static_cast<int>(v.size()) != length)
    throw ConfigError(p, "must have " + std::to_string(length) + " entries (got " + std::to_string(v.size()) + ")");
  Eigen::VectorXd out(length);
  for (int i = 0; i < length; ++i) {
    const std::string pi = p + "[" + std::to_string(i) + "]";
    out[i] = as_number(v[i], pi);
    if (positive && !(out[i] > 0)) throw ConfigError(pi, "must be > 0 (got " + fmt(out[i]) + ")");
  }
  return out;
}

Eigen::Vector3d JsonObject::vec3(const std::string& key) const { return vector(key, 3); }
Eigen::Vector3d JsonObject::vec3(const std::string& key, const Eigen::Vector3d& fallback) const {
  return has(key) ? vec3(key) : (accept(key), fallback);
}
Eigen::Vector3d JsonObject::positive_vec3(const std::string& key) const { return vector(key, 3, true); }
Eigen::Vector3d JsonObject::positive_vec3(const std::string& key, const Eigen::Vector3d& fallback) const {
  return has(key) ? positive_vec3(key) : (accept(key), fallback);
}

std::vector<Eigen::Vector3d> JsonObject::vec3_list(const std::string& key, std::size_t min_count) const {
  const json& v = required(key);
  const std::string p = child_path(key);
  if (!v.is_array()) throw ConfigError(p, "must be an array of 3-vectors (got " + describe(v) + ")");
  if (v.size() < min_count) throw ConfigError(p, "must have at least " + std::to_string(min_count) + " entries (got " + std::to_string(v.size()) + ")");
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string pi = p + "[" + std::to_string(i) + "]";
    if (!v[i].is_array() || v[i].size() != 3) throw ConfigError(pi, "must be an array of 3 numbers (got " + describe(v[i]) + ")");
    Eigen::Vector3d e;
    for (int k = 0; k < 3; ++k) e[k] = as_number(v[i][k], pi + "[" + std::to_string(k) + "]");
    out.push_back(e);
  }
  return out;
}

std::vector<double> JsonObject::number_list(const std::string& key, std::size_t min_count) const {
  const json& v = required(key);
  const std::string p = child_path(key);
  if (!v.is_array()) throw ConfigError(p, "must be an array of numbers (got " + describe(v) + ")");
  if (v.size() < min_count) throw ConfigError(p, "must have at least " + std::to_string(min_count) + " entries (got " + std::to_string(v.size()) + ")");
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(as_number(v[i], p + "[" + std::to_string(i) + "]"));
  return out;
}

JsonObject JsonObject::object(const std::string& key) const { return JsonObject(required(key), child_path(key)); }

std::optional<JsonObject> JsonObject::optional_object(const std::string& key) const {
  if (!has(key)) {
    accept(key);
    return std::nullopt;
  }
  return object(key);
}

void JsonObject::finish() const {
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    const std::string& key = it.key();
    if (used_.count(key)) continue;
    std::string best;
    std::size_t best_d = 3;
    for (const auto& known : used_) {
      const std::size_t d = edit_distance(key, known);
      if (d < best_d) {
        best_d = d;
        best = known;
      }
    }
    // A key that differs from a known one only in its unit suffix (angle_rad for angle_deg, ...):
    // say which unit this key takes.
    if (best.empty()) {
      const std::pair<const char*, const char*> units[] = {{"_rad", "_deg"}, {"_deg", "_rad"}, {"_hz", "_s"}, {"_s", "_hz"}};
      for (const auto& [from, to] : units) {
        const std::string f = from;
        if (key.size() > f.size() && key.compare(key.size() - f.size(), f.size(), f) == 0) {
          const std::string alt = key.substr(0, key.size() - f.size()) + to;
          if (used_.count(alt)) best = alt;
        }
      }
    }
    std::string known_list;
    for (const auto& k : used_) known_list += (known_list.empty() ? "" : ", ") + k;
    std::string msg = "unknown key";
    if (!best.empty()) msg += "; did you mean \"" + best + "\"?";
    else msg += " (known keys here: " + known_list + ")";
    throw ConfigError(child_path(key), msg);
  }
}

}  // namespace quadsim::io
