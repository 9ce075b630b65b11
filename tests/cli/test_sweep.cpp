// `quadsim sweep`: each point is the Monte-Carlo study of its config (the same numbers as `montecarlo
// --set KEY=VALUE` with the same seed: common random numbers), independent of the thread count, and every
// point is validated before the first flight.
#include <catch2/catch.hpp>

#include "sandbox.hpp"

using namespace quadsim_test_cli;
using nlohmann::json;

namespace {
json without_timing(json rep) {
  rep.erase("provenance");
  return rep;
}
}  // namespace

SCENARIO("sweep: each point's claims and statuses are those of the montecarlo study at that value", "[cli][sweep]") {
  const Sandbox box;
  const Result r = box.quadsim("sweep small.json --vary 'controller.rate_hz=[25,400]' -n 12 -j 2 -o s.json");
  REQUIRE(r.code == 0);
  const json rep = box.load("s.json");
  REQUIRE(rep["schema"] == "quadsim.sweep/1");
  REQUIRE(rep["points"].size() == 2);
  for (const auto& p : rep["points"]) {
    const int rate = p["values"][0];
    INFO("rate " << rate);
    const std::string out = "mc_" + std::to_string(rate) + ".json";
    REQUIRE(box.quadsim("montecarlo -c small.json -n 12 -q --refine-rate 0 --set controller.rate_hz=" + std::to_string(rate) + " -o " + out)
                .code != 2);
    const json mc = box.load(out);
    CHECK(p["config_hash"] == mc["config_hash"]);
    CHECK(p["report"]["claims"] == mc["claims"]);
    CHECK(p["report"]["failures"] == mc["failures"]);
    CHECK(p["report"]["generic_claims"] == mc["generic_claims"]);
    CHECK(p["report"]["verdict"] == mc["verdict"]);
  }
  AND_THEN("a 2-D sweep orders its points row by row, and the report does not depend on -j") {
    REQUIRE(box.quadsim("sweep small.json --vary 'controller.rate_hz=[100,400]' --vary controller.k_q=lin:1.5:2.5:3 -n 6 "
                        "-j 1 -q -o a.json").code == 0);
    REQUIRE(box.quadsim("sweep small.json --vary 'controller.rate_hz=[100,400]' --vary controller.k_q=lin:1.5:2.5:3 -n 6 "
                        "-j 2 -q -o b.json").code == 0);
    const json a = box.load("a.json");
    CHECK(a["points"].size() == 6);
    CHECK(a["points"][1]["values"] == json::array({100, 2.0}));
    CHECK(a["points"][3]["values"] == json::array({400, 1.5}));
    CHECK(without_timing(a) == without_timing(box.load("b.json")));
  }
}

SCENARIO("sweep: bad specs and invalid points are refused before flying, naming --vary", "[cli][sweep]") {
  const Sandbox box;
  for (const char* bad : {"controller.rate_hz", "controller.rate_hz=log:0:1:3", "controller.rate_hz=lin:1:2",
                          "controller.rate_hz=lin:1:2:0", "controller.rate_hz=[]", "controller.rate_hz=[0,400]"}) {
    INFO(bad);
    const Result r = box.quadsim(std::string("sweep small.json --vary '") + bad + "' -o x.json");
    CHECK(r.code == 2);
    CHECK(r.err.find("--vary") != std::string::npos);
    CHECK_FALSE(fs::exists(box.path("x.json")));
  }
}

SCENARIO("sweep: shards of the grid merge into the unsharded report byte for byte, and --resume takes finished points",
         "[cli][sweep]") {
  const Sandbox box;
  const std::string cmd = "sweep small.json --vary 'controller.rate_hz=[10,25,400]' --vary controller.k_q=lin:1.5:2.5:3 -n 8 -q";
  REQUIRE(box.quadsim(cmd + " -o full.json").code == 0);
  for (int k = 1; k <= 4; ++k)
    REQUIRE(box.quadsim(cmd + " --shard " + std::to_string(k) + "/4 -o s" + std::to_string(k) + ".json").code == 0);
  CHECK(box.load("s1.json")["shard"]["count"] == 4);
  REQUIRE(box.quadsim("merge s4.json s2.json s1.json s3.json -o m.json").code == 0);
  CHECK(without_timing(box.load("m.json")) == without_timing(box.load("full.json")));
  AND_THEN("a missing shard is named and the merge is marked incomplete (exit 1)") {
    CHECK(box.quadsim("merge s1.json s2.json s3.json -o part.json").code == 1);
    const json part = box.load("part.json");
    CHECK_FALSE(part["complete"].get<bool>());
    CHECK(part["missing_points"].size() == box.load("s4.json")["points"].size());
    CHECK(box.quadsim("merge s1.json s1.json -o twice.json").code == 2);
  }
  AND_THEN("a sweep resumed from a partial report flies only the missing points and equals the full one") {
    json partial = box.load("full.json");
    partial["points"].erase(partial["points"].begin() + 4, partial["points"].end());
    partial["points"][3]["report"]["complete"] = false;  // an interrupted point is flown again
    partial["complete"] = false;
    std::ofstream(box.path("partial.json")) << partial.dump();
    REQUIRE(box.quadsim(cmd + " --resume partial.json -o resumed.json").code == 0);
    CHECK(without_timing(box.load("resumed.json")) == without_timing(box.load("full.json")));
    CHECK(box.quadsim("sweep small.json --vary 'controller.rate_hz=[10,400]' -n 8 -q --resume partial.json -o x.json").code == 2);
  }
  AND_THEN("export writes one CSV row per point, and each point names its worst runs and its replay command") {
    REQUIRE(box.quadsim("export full.json --csv points.csv").code == 0);
    std::ifstream in(box.path("points.csv"));
    std::string header, line;
    std::getline(in, header);
    CHECK(header.rfind("controller.rate_hz,controller.k_q,verdict,runs,", 0) == 0);
    int rows = 0;
    while (std::getline(in, line)) ++rows;
    CHECK(rows == 9);
    const json p = box.load("full.json")["points"][0];  // 10 Hz: every run fails
    REQUIRE(p["report"]["worst_runs"].contains("converged"));
    const std::string replay = p["replay"];
    REQUIRE(box.quadsim(replay.substr(8) + " -q").code == 3);
    const json mc = box.load("sweep_point.json");
    CHECK(mc["worst_runs"]["converged"][0]["index"] == p["report"]["worst_runs"]["converged"]);
    CHECK(mc["claims"] == p["report"]["claims"]);
  }
}

SCENARIO("region: cells fix the start's tilt and |w(0)|, the rest random, and carry the certificate's numbers",
         "[cli][sweep][region]") {
  const Sandbox box;
  REQUIRE(box.quadsim("region small.json --tilt '[30,150]' --body-rate '[0,2]' -n 6 -q -o r.json").code == 0);
  const json r = box.load("r.json");
  CHECK(r["preset"] == "region");
  CHECK(r["axes"][0]["key"] == "start.tilt_deg");
  CHECK(r["axes"][1]["key"] == "start.body_rate");
  REQUIRE(r["points"].size() == 4);
  for (const auto& p : r["points"]) {
    const double w = p["values"][1];
    INFO("cell " << p["values"]);
    const json& s = p["report"]["starts"];
    CHECK(s["runs"] == 6);
    // A hover reference has w_r(0) = 0, so ||w~(0)|| is ||w(0)||, the cell's value.
    CHECK(s["omega_tilde0"]["min"].get<double>() == Approx(w).margin(1e-12));
    CHECK(s["omega_tilde0"]["max"].get<double>() == Approx(w).margin(1e-12));
    CHECK(s["omega_tilde0_bound"]["count"] == 6);
    CHECK(p["report"]["certificate"]["gain_condition"] == true);
    // A start is inside exactly when ||w~(0)|| is within its bound (every other assumption holds here).
    if (w == 0) CHECK(s["inside"] == 6);
  }
  AND_THEN("the cell's replay flies exactly that tilt and body rate") {
    const std::string replay = r["points"][3]["replay"];  // 150 deg, 2 rad/s
    REQUIRE(box.quadsim(replay.substr(8) + " -q").code != 2);
    const json mc = box.load("sweep_point.json")["config"]["montecarlo"];
    CHECK(mc["attitude"]["min_tilt_deg"] == 150);
    CHECK(mc["attitude"]["max_tilt_deg"] == 150);
    CHECK(mc["body_rate_min_radius"] == 2);
    CHECK(mc["body_rate_radius"] == 2);
  }
  AND_THEN("a tilt of 0 is refused naming the point") {
    const Result bad = box.quadsim("region small.json --tilt '[0,90]' -n 2 -q -o bad.json");
    CHECK(bad.code == 2);
    CHECK(bad.err.find("max_tilt_deg must be in (0, 180]") != std::string::npos);
  }
}
