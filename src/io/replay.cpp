// Replay commands in reports (replay.hpp).
#include "quadsim/io/replay.hpp"

#include <cctype>
#include <cstdint>
#include <sstream>

namespace quadsim::io {

std::string shell_word(const std::string& w) {
  bool safe = !w.empty();
  for (char ch : w)
    safe = safe && (std::isalnum(static_cast<unsigned char>(ch)) || std::string("_./-+=:,@%").find(ch) != std::string::npos);
  if (safe) return w;
  std::string q = "'";
  for (char ch : w) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

void fill_replay_commands(nlohmann::json& rep, const std::string& report_path) {
  if (!rep.contains("worst_runs") || !rep["worst_runs"].is_object()) return;
  for (auto& [claim, list] : rep["worst_runs"].items()) {
    (void)claim;
    if (!list.is_array()) continue;
    for (auto& item : list) {
      if (!item.is_object() || !item.contains("replay") || !item["replay"].is_string()) continue;
      const std::string dir = item.contains("index") && item["index"].is_number_integer()
                                  ? "out/run_" + std::to_string(item["index"].get<std::uint64_t>())
                                  : "out/replay";
      std::string cmd, word;
      std::istringstream in(item["replay"].get<std::string>());
      while (in >> word) {
        if (word == "REPORT") word = shell_word(report_path);
        else if (word == "DIR") word = shell_word(dir);
        cmd += (cmd.empty() ? "" : " ") + word;
      }
      item["replay"] = cmd;
    }
  }
}

}  // namespace quadsim::io
