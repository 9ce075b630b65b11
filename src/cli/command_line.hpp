// The whole command line as a function: parse argv, run the subcommand, map errors to exit codes. main.cpp
// calls it; the Python module runs it in-process (quadsim.command), embedded.
#pragma once

namespace quadsim::cli {

/// Runs `quadsim ARGS...` (argv[0] the program's name) and returns its exit code (command_line.cpp's header lists
/// them). Embedded (the Python module): no signal handlers are installed (the caller sets stop_flag() to
/// interrupt, and resets it), and a ConfigError or other exception escapes instead of being printed and
/// mapped to 2 or 1.
int run_command_line(int argc, char** argv, bool embedded = false);

}  // namespace quadsim::cli
