// Issue 8: replays every input under tests/fuzz/regressions/ (crashes and escapes found by fuzzing
// the config parser, plus hand-made ones for the bugs fixed alongside) through the same contract as
// tests/fuzz/fuzz_config.cpp: parse_json_text + parse_config either succeed or throw ConfigError,
// and an accepted config re-parses from to_json.
#include <catch2/catch.hpp>
#include <filesystem>
#include <typeinfo>

#include "quadsim/io/config.hpp"

namespace fs = std::filesystem;
using namespace quadsim;

TEST_CASE("every fuzz regression input yields a config or a ConfigError", "[io][fuzz]") {
  const fs::path dir = fs::path(QUADSIM_SOURCE_DIR) / "tests/fuzz/regressions";
  std::vector<fs::path> inputs;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string().rfind("README", 0) != 0) inputs.push_back(e.path());
  std::sort(inputs.begin(), inputs.end());
  REQUIRE(inputs.size() >= 3);
  for (const auto& input : inputs) {
    DYNAMIC_SECTION(input.filename().string()) {
      const std::string text = io::read_text_file(input.string());
      try {
        const io::Config c = io::parse_config(io::parse_json_text(text), input.filename().string());
        CHECK_NOTHROW(io::parse_config(io::to_json(c), "round-trip"));
      } catch (const io::ConfigError& e) {
        // Rejected: the message must name something (a path or a rule), never be empty.
        CHECK(std::string(e.what()).size() > 0);
        CHECK(e.rule().size() > 0);
      } catch (const std::exception& e) {
        FAIL("escaped as " << typeid(e).name() << " (not ConfigError): " << e.what());
      }
    }
  }
}
