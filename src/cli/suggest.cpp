// Did-you-mean for subcommands and long options (suggest.hpp).
#include "suggest.hpp"

#include <algorithm>
#include <vector>

namespace quadsim::cli {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

namespace {

/// The nearest of `names` to `word`, or "" when none is near enough.
std::string nearest(const std::string& word, const std::vector<std::string>& names) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const auto& n : names) {
    const std::size_t d = n.rfind(word, 0) == 0 && word.size() >= 3 ? 1 : edit_distance(word, n);
    if (d < best_d) {
      best_d = d;
      best = n;
    }
  }
  return best;
}

std::vector<std::string> subcommand_names(CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(s->get_name());
  return names;
}

std::vector<std::string> long_options(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options())
    for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
  return names;
}

}  // namespace

std::string did_you_mean(CLI::App& app, int argc, const char* const* argv) {
  std::string out;
  CLI::App* cur = &app;
  bool positional_seen = false;  // after a subcommand's first positional, words are its arguments
  for (int i = 1; i < argc; ++i) {
    const std::string w = argv[i];
    if (w == "--") break;
    if (w.rfind("--", 0) == 0) {
      const std::string name = w.substr(0, w.find('='));
      if (cur->get_option_no_throw(name) != nullptr || name == "--help") continue;
      const std::string n = nearest(name, long_options(*cur));
      if (!n.empty()) out += "did you mean " + n + " (for " + name + ")?\n";
      continue;
    }
    if (w.empty() || w[0] == '-' || positional_seen) continue;
    const std::vector<std::string> subs = subcommand_names(*cur);
    if (std::find(subs.begin(), subs.end(), w) != subs.end()) {
      cur = cur->get_subcommand(w);
      continue;
    }
    if (!subs.empty() && cur->get_require_subcommand_min() > 0) {
      const std::string n = nearest(w, subs);
      if (!n.empty()) out += "did you mean " + std::string(cur == &app ? "quadsim " : "") + n + " (for " + w + ")?\n";
      positional_seen = true;
    }
  }
  return out;
}

}  // namespace quadsim::cli
