// Provenance of a summary or report (issue 15): what produced it, left out of determinism
// comparisons (like `timing`).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace quadsim::cli {

/// {quadsim_version, git_commit, git_dirty, sundials_version, sundials_build, compiler, cxx_flags,
///  build_type, command_line, utc_time, host}. The command line is the one given to set_command_line().
nlohmann::json provenance();

/// Records argv (shell-quoted where needed) for provenance().
void set_command_line(int argc, char** argv);

/// The `quadsim --version` text: the same facts, one per line.
std::string version_text();

}  // namespace quadsim::cli
