// quadsim command line: parse, call the library, map errors to exit codes (command_line.hpp; one file
// per subcommand, cmd_*.cpp; shared pieces in common.hpp).
//   0 success; 1 runtime error, or an output that could not be written after the work; 2 usage,
//   configuration or output-path error, refused before any work; 3 a flight ended not ok, the gain
//   condition fails (certify) or the study's verdict is "fails" (montecarlo, merge); 130 interrupted.
#include <CLI/CLI.hpp>

#include <iostream>

#include "command_line.hpp"
#include "common.hpp"
#include "provenance.hpp"
#include "suggest.hpp"
#include "quadsim/io/output.hpp"

namespace quadsim::cli {

int run_command_line(int argc, char** argv, bool embedded) {
  set_embedded(embedded);
  overrides().clear();  // process-wide (the --set list, the stop flag): fresh for every command line
  stop_flag() = false;
  CLI::App app{"quadsim: batch simulator for the quaternion quadrotor controller of Kang, Sadegh & Urschel.\n"
               "Exit codes: 0 ok; 1 runtime error, or an output that could not be written after the work (nothing\n"
               "half-written); 2 usage, configuration or output-path error, refused before any work (the message\n"
               "names the option or JSON path); 3 a flight ended with a status other than ok (its summary is still\n"
               "written), certify found the gain condition fails, or montecarlo's verdict is \"fails\" (its\n"
               "complete report is still written); 130 montecarlo, compare or falsify was interrupted by\n"
               "SIGINT/SIGTERM (partial report written, \"complete\": false; montecarlo continues it with --resume;\n"
               "a second Ctrl-C stops at once).\n"
               "Counts, seeds and indices on the command line (-n, -s, -j, --index, --budget, ...) are decimal\n"
               "integers: digits only, no sign; leading zeros are plain decimal (010 = 10). Probabilities and\n"
               "levels (--until-bound 1e-3, --confidence 0.95) are real numbers; --set values are JSON.\n"
               "Configs are files or the NAME of a shipped one (quadsim config list), from any folder.\n"
               "Start with: quadsim config list; quadsim run tilt30_recovery"};
  app.require_subcommand(1);
  set_command_line(argc, argv);
  app.set_version_flag("--version", version_text());

  const Command commands[] = {add_run(app),   add_certify(app), add_montecarlo(app),
                              add_merge(app), add_export(app),  add_config(app),
                              add_compare(app), add_falsify(app), add_sweep(app), add_margin(app), add_region(app), add_show(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    if (code != 0) std::cerr << did_you_mean(app, argc, argv);
    return code == 0 ? kExitOk : kExitUsage;
  }
  try {
    for (const Command& c : commands)
      if (*c.app) return c.run();
  } catch (const quadsim::io::ConfigError& e) {
    if (embedded) throw;
    std::cerr << "error: " << e.what() << '\n';
    return kExitUsage;
  } catch (const std::exception& e) {
    if (embedded) throw;
    std::cerr << "error: " << e.what() << '\n';
    return kExitRuntime;
  }
  return kExitUsage;
}

}  // namespace quadsim::cli

