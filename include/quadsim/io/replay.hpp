// Replay commands in reports: a shell word for a path or an option, and the REPORT/DIR placeholders that
// build_report leaves in each worst run's command filled in once the report's path is known.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace quadsim::io {

/// A word for a shell command line: as it is when it is safe, else in single quotes.
std::string shell_word(const std::string& w);

/// build_report writes each worst run's replay command with the placeholders REPORT and DIR; put in the
/// report's real path and a directory of its own per run (out/run_<index>), so the command can be pasted.
void fill_replay_commands(nlohmann::json& rep, const std::string& report_path);

}  // namespace quadsim::io
