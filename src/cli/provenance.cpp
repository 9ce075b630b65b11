// Provenance block — see provenance.hpp.
#include "provenance.hpp"

#include <sundials/sundials_config.h>
#include <unistd.h>

#include <ctime>
#include <sstream>

#include "quadsim/io/replay.hpp"
#include "quadsim_git.h"  // generated at every build (tools/cmake/provenance.cmake)

namespace quadsim::cli {

namespace {
std::string g_command_line;

}  // namespace

void set_command_line(int argc, char** argv) {
  g_command_line.clear();
  for (int i = 0; i < argc; ++i) g_command_line += (i ? " " : "") + io::shell_word(argv[i]);
}

nlohmann::json provenance() {
  char host[256] = "unknown";
  if (gethostname(host, sizeof host) != 0) host[0] = '\0';
  host[sizeof host - 1] = '\0';
  char when[32] = "";
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  if (gmtime_r(&now, &utc)) std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return {{"quadsim_version", QUADSIM_VERSION},
          {"git_commit", QUADSIM_GIT_COMMIT},
          {"git_dirty", QUADSIM_GIT_DIRTY},
          {"sundials_version", SUNDIALS_VERSION},
          {"sundials_build", QUADSIM_SUNDIALS_BUILD},
          {"compiler", QUADSIM_COMPILER},
          {"cxx_flags", QUADSIM_CXX_FLAGS},
          {"build_type", QUADSIM_BUILD_TYPE},
          {"command_line", g_command_line},
          {"utc_time", when},
          {"host", host}};
}

std::string version_text() {
  const nlohmann::json p = provenance();
  std::ostringstream o;
  o << "quadsim " << p["quadsim_version"].get<std::string>() << "\n"
    << "git commit: " << p["git_commit"].get<std::string>() << (p["git_dirty"].get<bool>() ? " (uncommitted changes)" : "")
    << "\n"
    << "SUNDIALS " << p["sundials_version"].get<std::string>() << ", " << p["sundials_build"].get<std::string>() << "\n"
    << "compiler: " << p["compiler"].get<std::string>() << ", " << p["build_type"].get<std::string>() << ", flags:"
    << p["cxx_flags"].get<std::string>() << "\n"
    << "host: " << p["host"].get<std::string>() << "\n";
  return o.str();
}

}  // namespace quadsim::cli
