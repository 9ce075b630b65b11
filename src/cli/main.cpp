// quadsim: the command line's entry point (the subcommands are quadsim_cli's, command_line.hpp).
#include "command_line.hpp"

int main(int argc, char** argv) { return quadsim::cli::run_command_line(argc, argv); }
