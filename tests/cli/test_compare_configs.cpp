// The RotorPy-tuned Lee comparison configs (configs/compare/lee_rotorpy*.json): they validate through the
// CLI, their gains are RotorPy's SE3Control gains (per unit mass and per unit inertia) times the Table I
// vehicle's mass and roll/pitch inertia, and a copy with a bad gain is refused naming the field.
#include <catch2/catch.hpp>

#include <algorithm>

#include "sandbox.hpp"

using namespace quadsim_test_cli;

namespace {

const std::string kConfigs = std::string(QUADSIM_SOURCE_DIR) + "/configs";

}  // namespace

SCENARIO("the RotorPy-tuned Lee configs validate and carry RotorPy's gains scaled to the vehicle", "[cli][compare]") {
  const Sandbox box;
  const json vehicle = json::parse(slurp(kConfigs + "/vehicles/paper_simulation.json"));
  const double m = vehicle["mass"], J_xx = vehicle["inertia"][0], J_yy = vehicle["inertia"][1];
  REQUIRE(J_xx == J_yy);  // one roll/pitch inertia, so the scalar attitude gains are RotorPy's on both axes
  // rotorpy/controllers/quadrotor_control.py (SE3Control): kp_pos (6.5, 6.5, 15), kd_pos (4, 4, 9), kp_att 544,
  // kd_att 46.64; the horizontal position gains.
  const double kp_pos = 6.5, kd_pos = 4.0, kp_att = 544.0, kd_att = 46.64;
  WHEN("quadsim config validate reads both, and config show resolves them") {
    const Result ok = box.quadsim("config validate " + quote(kConfigs + "/compare/lee_rotorpy.json") + " " +
                                  quote(kConfigs + "/compare/lee_rotorpy_lag.json"));
    const Result shown = box.quadsim("config show " + quote(kConfigs + "/compare/lee_rotorpy.json"));
    THEN("they are valid Lee configs with k_x = m kp, k_v = m kd, k_R = J_xx kp_att, k_Omega = J_xx kd_att") {
      CHECK(ok.code == 0);
      INFO(ok.err);
      CHECK(std::count(ok.out.begin(), ok.out.end(), '\n') == 4);  // a valid line and a vehicle line each
      CHECK(contains(ok.out, "lee_rotorpy.json: valid (lee controller"));
      CHECK(contains(ok.out, "lee_rotorpy_lag.json: valid (lee controller"));
      REQUIRE(shown.code == 0);
      const json c = json::parse(shown.out)["controller"];
      CHECK(c["k_x"].get<double>() == Approx(m * kp_pos).epsilon(1e-12));
      CHECK(c["k_v"].get<double>() == Approx(m * kd_pos).epsilon(1e-12));
      CHECK(c["k_R"].get<double>() == Approx(J_xx * kp_att).epsilon(1e-9));
      CHECK(c["k_Omega"].get<double>() == Approx(J_xx * kd_att).epsilon(1e-9));
      CHECK(c["actuator"] == "saturated");
    }
  }
  WHEN("the two lag and no-lag configs are compared key by key") {
    const json a = json::parse(slurp(kConfigs + "/compare/lee_rotorpy.json"));
    const json b = json::parse(slurp(kConfigs + "/compare/lee_rotorpy_lag.json"));
    THEN("they share the controller, the reference and the starts; only the vehicle's rotor lag differs") {
      CHECK(a["controller"] == b["controller"]);
      CHECK(a["reference"] == b["reference"]);
      CHECK(a["montecarlo"] == b["montecarlo"]);
      CHECK(b["vehicle"]["rotor_dynamics"]["enabled"] == true);
    }
  }
  WHEN("a copy has a negative attitude-rate gain (negative control)") {
    json doc = json::parse(slurp(kConfigs + "/compare/lee_rotorpy.json"));
    doc["vehicle"] = vehicle;
    doc["controller"]["k_Omega"] = -1.0;
    std::ofstream(box.path("bad.json")) << doc.dump();
    const Result bad = box.quadsim("config validate bad.json");
    THEN("it exits 2 naming the file and the field") {
      CHECK(bad.code == 2);
      INFO(bad.err);
      CHECK(contains(bad.err, "bad.json"));
      CHECK(contains(bad.err, "k_Omega"));
    }
  }
}

SCENARIO("tools/count_lee_losses.py classifies Lee's lost starts by the report's first-sample keys", "[cli][compare]") {
  const Sandbox box;
  const std::string tool = "/usr/bin/python3 " + quote(std::string(QUADSIM_SOURCE_DIR) + "/tools/count_lee_losses.py");
  const Result flown = box.quadsim("compare " + quote(kConfigs + "/compare/lee.json") + " -n 20 -j 1 -o r.json");
  REQUIRE(flown.code == 0);
  const json rep = box.load("r.json");
  const json& c = rep["configurations"][0];
  WHEN("the tool reads the report") {
    const Result r = box.shell(tool + " r.json --json");
    REQUIRE(r.code == 0);
    const json counts = json::parse(r.out);
    THEN("its classes partition the runs, and each lost run sits in the class its f(0) and clip counts name") {
      const json& lee = counts["lee"]["lee"];
      int starts = 0, lost = 0, nonpositive = 0;
      for (const auto& [name, v] : lee.items()) {
        starts += v["starts"].get<int>();
        lost += v["lost"].get<int>();
      }
      CHECK(starts == 20);
      CHECK(lost == 20 - c["recovered"].get<int>());
      for (std::size_t i = 0; i < 20; ++i) {
        if (c["runs"]["recovered"][i].get<bool>()) continue;
        const double f0 = c["lee_runs"]["f0"][i];
        const int clipped = c["lee_runs"]["rotors_clipped0"][i];
        const char* cls = f0 <= 0 ? "thrust_nonpositive" : clipped >= 3 ? "yaw_clip" : "other";
        nonpositive += f0 <= 0;
        bool found = false;
        for (const auto& [name, v] : lee.items())
          for (const auto& run : v["runs_lost"])
            if (run == c["runs"]["index"][i]) found = name.rfind(cls, 0) == 0;
        CHECK(found);
      }
      CHECK(nonpositive > 0);  // the f(0) <= 0 class is reached on these 20 starts
      CHECK(lee["thrust_nonpositive"]["lost"] == nonpositive);
      // The tool's own bisection against the report's Boost interval (two independent computations).
      for (int k = 0; k < 2; ++k)
        CHECK(counts["configurations"][0]["interval_95"][k].get<double>() ==
              Approx(c["recovered_interval_95"][k].get<double>()).epsilon(1e-9));
    }
  }
  WHEN("the report's interval has been tampered with, or the file is not a compare report (negative controls)") {
    json bad = rep;
    bad["configurations"][0]["recovered_interval_95"][0] = 0.0;
    std::ofstream(box.path("bad.json")) << bad.dump();
    std::ofstream(box.path("other.json")) << R"({"schema": "quadsim.montecarlo/2"})";
    const Result tampered = box.shell(tool + " bad.json");
    const Result other = box.shell(tool + " other.json");
    THEN("it exits 2 naming what is wrong") {
      CHECK(tampered.code == 2);
      CHECK(contains(tampered.err, "recovered_interval_95"));
      CHECK(other.code == 2);
      CHECK(contains(other.err, "not a quadsim.compare/1 report"));
    }
  }
}
