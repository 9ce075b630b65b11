// Verdicts and numbers at the edges, end to end: the run table names the failed Theorem 2 assumption,
// config validate and certify show the vehicle against its rotors and refuse one that cannot hover (or
// has no rigid body's inertia), and falsify stops on a claim whose margin does not vary.
#include <catch2/catch.hpp>
#include <cmath>
#include <sstream>

#include "sandbox.hpp"

using namespace quadsim_test_cli;

namespace {
const std::string src = QUADSIM_SOURCE_DIR;
}  // namespace

SCENARIO("run's table names the failed Theorem 2 assumption", "[cli][assumptions]") {
  Sandbox box;
  const std::string cfg = quote(src + "/configs/tilt30_recovery.json");
  WHEN("the saturated actuator is set") {
    const Result r = box.quadsim("run " + cfg + " --set controller.actuator=saturated -o out");
    INFO(r.out << r.err);
    REQUIRE(r.code == 0);
    THEN("the theorem2_assumptions row says outside and why") {
      std::string row;
      std::istringstream in(r.out);
      for (std::string line; std::getline(in, line);)
        if (contains(line, "theorem2_assumptions")) row = line;
      CHECK(contains(row, "outside"));
      CHECK(contains(row, "failed: ideal_actuator"));
      // summary.json is as before: the names are its theorem2_assumptions.failed
      const json s = box.load("out/summary.json");
      CHECK(s["claims"]["theorem2_assumptions"]["failed"] == json::array({"ideal_actuator"}));
      CHECK_FALSE(s["claims"]["theorem2_assumptions"].contains("reason"));
    }
  }
  WHEN("negative control: the shipped config, inside") {
    const Result r = box.quadsim("run " + cfg + " -o out2");
    REQUIRE(r.code == 0);
    THEN("no assumption is named") { CHECK_FALSE(contains(r.out, "failed:")); }
  }
}

SCENARIO("config validate and certify show the vehicle against its rotors", "[cli][vehicle]") {
  Sandbox box;
  const std::string cfg = quote(src + "/configs/tilt30_recovery.json");
  WHEN("a shipped config is validated") {
    const Result r = box.quadsim("config validate " + cfg);
    INFO(r.out << r.err);
    REQUIRE(r.code == 0);
    THEN("the hover rotor speed and the thrust-to-weight ratio are printed") {
      CHECK(contains(r.out, "hover rotor speed 597.2 rad/s"));
      CHECK(contains(r.out, "thrust-to-weight 4.38"));
    }
  }
  WHEN("it is certified") {
    const Result r = box.quadsim("certify " + cfg + " -o cert.json");
    REQUIRE(r.code == 0);
    const json c = box.load("cert.json");
    THEN("the certificate carries them as numbers") {
      CHECK(c["hover_rotor_speed"].get<double>() == Approx(std::sqrt(1.5 * 9.806 / (4 * 1.031e-5))).epsilon(1e-12));
      CHECK(c["max_rotor_speed"] == 1250.0);
      CHECK(c["thrust_to_weight"].get<double>() == Approx(4 * 1.031e-5 * 1250.0 * 1250.0 / (1.5 * 9.806)).epsilon(1e-12));
    }
  }
  for (const char* cmd : {"config validate", "certify", "run"}) {
    WHEN(std::string(cmd) + " gets a vehicle whose rotors cannot lift it (max_rotor_speed 100 rad/s)") {
      const std::string out = std::string(cmd) == "config validate" ? "" : " -o bad_out";
      const Result r = box.quadsim(std::string(cmd) + " " + cfg + " --set vehicle.max_rotor_speed=100" + out);
      THEN("exit 2, naming vehicle.max_rotor_speed and vehicle.mass, nothing written") {
        CHECK(r.code == 2);
        CHECK(contains(r.err, "vehicle.max_rotor_speed"));
        CHECK(contains(r.err, "vehicle.mass"));
        CHECK_FALSE(box.exists("bad_out"));
      }
    }
  }
  WHEN("the inertia breaks the triangle inequality ([0.01, 0.01, 0.055])") {
    const Result r = box.quadsim("config validate " + cfg + " --set 'vehicle.inertia=[0.01,0.01,0.055]'");
    THEN("exit 2, naming vehicle.inertia") {
      CHECK(r.code == 2);
      CHECK(contains(r.err, "vehicle.inertia"));
      CHECK(contains(r.err, "triangle inequality"));
    }
  }
}

SCENARIO("falsify stops on a claim whose margin does not vary", "[cli][falsify]") {
  Sandbox box;
  WHEN("exponential_decay is searched on the default study (every decaying flight's margin is the envelope's 1)") {
    const Result r = box.quadsim("falsify --claim exponential_decay --budget 40 -j 2 -o f.json");
    INFO(r.out << r.err);
    REQUIRE(r.code == 0);
    const json rep = box.load("f.json");
    THEN("it stops after the 12 starting flights and says so") {
      CHECK(rep["margin_constant"] == true);
      CHECK(rep["stopped"] == "margin_constant");
      CHECK(rep["flights_used"] == 12);
      CHECK(contains(r.out, "does not vary"));
    }
  }
  WHEN("negative control: ud_bounded_away_from_zero, whose margin varies") {
    const Result r = box.quadsim("falsify small.json --claim ud_bounded_away_from_zero --budget 30 --continue -j 2 -o g.json");
    const json rep = box.load("g.json");
    THEN("the search goes on") {
      CHECK(rep["margin_constant"] == false);
      CHECK(rep["stopped"] != "margin_constant");
      CHECK(rep["flights_used"].get<int>() > 12);
    }
  }
}
