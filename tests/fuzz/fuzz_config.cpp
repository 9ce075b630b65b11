// libFuzzer target (issue 8): the config parser and validator on arbitrary bytes.
// Contract: parse_json_text + parse_config either succeed or throw quadsim::io::ConfigError. Any
// other exception escaping (libFuzzer reports it as a deadly signal via std::terminate), a crash, a
// sanitizer report or a hang is a bug. A config that parses must also re-parse from its resolved
// form (to_json), since the CLI and the Monte-Carlo report rely on that.
//   Build and run: tools/fuzz.sh [SECONDS]
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "quadsim/io/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  quadsim::io::Config config;
  try {
    const nlohmann::json doc = quadsim::io::parse_json_text(text);
    config = quadsim::io::parse_config(doc, "fuzz");
  } catch (const quadsim::io::ConfigError&) {
    return 0;  // a rejected input: fine
  }
  try {
    (void)quadsim::io::parse_config(quadsim::io::to_json(config), "fuzz round-trip");
  } catch (const quadsim::io::ConfigError& e) {
    std::fprintf(stderr, "accepted config does not re-parse from to_json: %s\n", e.what());
    std::abort();
  }
  return 0;
}
