// Issue 5: determinism across thread counts and shard splits, merge, replay, interrupt.
#include <catch2/catch.hpp>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <thread>
#include <unistd.h>
#include <sys/wait.h>

#include "quadsim/io/config.hpp"
#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim//io/json_reader.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/verify/checked_flight.hpp"
#include "quadsim/verify/statistics.hpp"

using nlohmann::json;

namespace {
const std::string bin = QUADSIM_BINARY;
std::string tmpdir() {
  char t[] = "/tmp/quadsim_mc_XXXXXX";
  return mkdtemp(t);
}
json load(const std::string& p) { return json::parse(quadsim::io::read_text_file(p)); }
// Timing and provenance are the report's only non-deterministic parts; the replay commands name the
// report's own file.
json strip_timing(json j) {
  j.erase("timing");
  j.erase("provenance");
  for (auto& [claim, list] : j["worst_runs"].items())
    for (auto& w : list) w.erase("replay");
  return j;
}
// montecarlo exits 3 when the study's verdict is "fails" (after writing the report), 0 otherwise.
int expected_exit(const json& report) { return report["verdict"]["status"] == "fails" ? 3 : 0; }
int sh(const std::string& cmd) { return WEXITSTATUS(std::system(cmd.c_str())); }
// A small, fast study: the default config with short flights and RK4 (the claims are not the point).
std::string small_config(const std::string& dir) {
  json doc = json::parse(quadsim::io::default_config_text());
  doc["simulation"]["duration"] = 1.0;
  doc["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
  doc["montecarlo"]["n"] = 24;
  const std::string p = dir + "/mc.json";
  std::ofstream(p) << doc.dump(2);
  return p;
}
}  // namespace

SCENARIO("The embedded default equals configs/montecarlo_default.json", "[montecarlo][batch]") {
  CHECK(json::parse(quadsim::io::default_config_text()) ==
        load(std::string(QUADSIM_SOURCE_DIR) + "/configs/montecarlo_default.json"));
}

SCENARIO("Reports are byte-identical for 1, 2 and 4 threads and for merged shards", "[montecarlo][determinism]") {
  const std::string d = tmpdir(), cfg = small_config(d);
  for (int t : {1, 2, 4})
    REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " --threads " + std::to_string(t) + " -o " + d + "/t" +
               std::to_string(t) + ".json") == 0);
  const json r1 = strip_timing(load(d + "/t1.json"));
  CHECK(r1.dump() == strip_timing(load(d + "/t2.json")).dump());
  CHECK(r1.dump() == strip_timing(load(d + "/t4.json")).dump());
  CHECK(r1["finished"] == 24);
  REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " --shard 1/2 -o " + d + "/s1.json") == 0);
  REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " --shard 2/2 --threads 1 -o " + d + "/s2.json") == 0);
  CHECK(load(d + "/s1.json")["finished"] == 12);
  REQUIRE(sh(bin + " merge " + d + "/s2.json " + d + "/s1.json -o " + d + "/merged.json 2>/dev/null") == 0);
  CHECK(r1.dump() == strip_timing(load(d + "/merged.json")).dump());
  // A different seed changes the runs; merging reports of different seeds is refused.
  REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " --seed 9 --shard 2/2 -o " + d + "/x2.json") == 0);
  CHECK(sh(bin + " merge " + d + "/s1.json " + d + "/x2.json -o " + d + "/bad.json 2>/dev/null") == 2);
  CHECK(access((d + "/bad.json").c_str(), F_OK) != 0);
}

SCENARIO("quadsim run --replay reproduces one run of a report bit for bit", "[montecarlo][replay]") {
  const std::string d = tmpdir(), cfg = small_config(d);
  REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " -o " + d + "/r.json") == 0);
  const json rep = load(d + "/r.json");
  const int i = 7;
  REQUIRE(sh(bin + " run --replay " + d + "/r.json --index 7 -o " + d + "/replay > /dev/null") == 0);
  const json s = load(d + "/replay/summary.json");
  CHECK(s["min_ud_norm"] == rep["runs"]["min_ud_norm"][i]);
  CHECK(s["min_qtilde0"] == rep["runs"]["min_qtilde0"][i]);
  CHECK(s["final"]["position_error"] == rep["runs"]["position_error"][i]);
}

namespace {
/// Starts `quadsim montecarlo` on `config` writing `out`, sends SIGINT after 1.5 s, returns the wait status.
int interrupted_study(const std::string& config, const std::string& out) {
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    execl(bin.c_str(), bin.c_str(), "montecarlo", "-q", "--config", config.c_str(), "--threads", "2", "-o", out.c_str(),
          (char*)nullptr);
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}
}  // namespace

SCENARIO("SIGINT during a batch leaves a valid partial report", "[montecarlo][interrupt]") {
  const std::string d = tmpdir();
  json doc = json::parse(quadsim::io::default_config_text());
  doc["montecarlo"]["n"] = 100000;  // far more than can finish before the signal
  doc["simulation"]["duration"] = 2.0;
  std::ofstream(d + "/big.json") << doc.dump();
  const int status = interrupted_study(d + "/big.json", d + "/partial.json");
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);
  const json rep = load(d + "/partial.json");
  CHECK(rep["complete"] == false);
  CHECK(rep["finished"].get<int>() > 0);
  CHECK(rep["finished"].get<int>() < 100000);
  CHECK(rep["runs"]["index"].size() == rep["finished"].get<std::size_t>());
}

SCENARIO("An interrupted study does not replace an existing report (issue 15)", "[montecarlo][interrupt]") {
  const std::string d = tmpdir();
  const std::string complete = "{\"schema\": \"quadsim.montecarlo/2\", \"complete\": true}\n";
  std::ofstream(d + "/r.json") << complete;
  json doc = json::parse(quadsim::io::default_config_text());
  doc["montecarlo"]["n"] = 100000;
  doc["simulation"]["duration"] = 2.0;
  std::ofstream(d + "/big.json") << doc.dump();
  const int status = interrupted_study(d + "/big.json", d + "/r.json");
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);
  CHECK(quadsim::io::read_text_file(d + "/r.json") == complete);  // untouched
  const json rep = load(d + "/r.json.partial.json");               // the partial report, beside it
  CHECK(rep["complete"] == false);
  CHECK(rep["finished"].get<int>() > 0);
}

SCENARIO("A failing flight inside a batch is recorded and the batch goes on", "[montecarlo][fault]") {
  const std::string d = tmpdir();
  json doc = json::parse(quadsim::io::default_config_text());
  doc["simulation"]["duration"] = 1.0;
  // Every sampled start is inside the limit (a range reaching outside it is refused), but some
  // flights speed up past it while they recover from a steep tilt.
  doc["simulation"]["divergence"] = {{"max_velocity", 1.5}};
  doc["montecarlo"]["n"] = 20;
  std::ofstream(d + "/f.json") << doc.dump();
  const int rc = sh(bin + " montecarlo -q --config " + d + "/f.json -o " + d + "/f_rep.json");
  const json rep = load(d + "/f_rep.json");
  CHECK(rc == expected_exit(rep));
  CHECK(rep["complete"] == true);
  CHECK(rep["finished"] == 20);
  CHECK(rep["failures"]["diverged"].get<int>() > 0);
  CHECK(rep["failures"]["ok"].get<int>() > 0);
  CHECK(rep["failures"]["list"][0]["message"].get<std::string>().find("max_velocity") != std::string::npos);
}

SCENARIO("The RK4 fast path agrees with CVODE on every claim verdict of the default study", "[montecarlo][rk4]") {
  const std::string d = tmpdir();
  json doc = json::parse(quadsim::io::default_config_text());
  doc["montecarlo"]["n"] = 200;
  std::ofstream(d + "/cv.json") << doc.dump();
  doc["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
  std::ofstream(d + "/rk.json") << doc.dump();
  REQUIRE(sh(bin + " montecarlo -q --config " + d + "/cv.json -o " + d + "/cv_rep.json") == 0);
  REQUIRE(sh(bin + " montecarlo -q --config " + d + "/rk.json -o " + d + "/rk_rep.json") == 0);
  const json a = load(d + "/cv_rep.json")["runs"], b = load(d + "/rk_rep.json")["runs"];
  for (const char* c : {"claim_ud_bounded_away_from_zero", "claim_qtilde0_bounded_away_from_zero",
                        "claim_exponential_decay", "claim_lyapunov_nonincreasing", "claim_converged",
                        "inside_assumptions", "status"}) {
    INFO(c);
    CHECK(a[c] == b[c]);
  }
  // The verdicts agree because the flights agree: min |u_d| to well within the thresholds' margins.
  double worst = 0;
  for (std::size_t i = 0; i < a["min_ud_norm"].size(); ++i)
    worst = std::max(worst, std::abs(a["min_ud_norm"][i].get<double>() - b["min_ud_norm"][i].get<double>()));
  CHECK(worst < 1e-4);
  CHECK(sh(bin + " montecarlo -q --threads 0 -n 2 -o " + d + "/z.json 2>/dev/null") == 2);
}

SCENARIO("A loop that diverges faster than the step budget allows is reported as diverging (issue 14)",
         "[montecarlo][fault]") {
  // Sampled at 10 or 15 Hz the 400 Hz gains drive the body rate up about fivefold per period; CVODE
  // then runs out of steps in a period (CV_TOO_MUCH_WORK) while |w| is still under the limit. That is
  // the loop diverging, not a numerical failure: the flight must say so, and not be a solver failure.
  for (int hz : {10, 15}) {
    INFO(hz << " Hz");
    const std::string d = tmpdir();
    json doc = json::parse(quadsim::io::default_config_text());
    doc["controller"]["rate_hz"] = hz;
    doc["simulation"]["output_rate_hz"] = hz;
    doc["simulation"]["duration"] = 3.0;
    doc["montecarlo"]["n"] = 30;
    std::ofstream(d + "/slow.json") << doc.dump();
    const int rc = sh(bin + " montecarlo -q --config " + d + "/slow.json -o " + d + "/r.json");
    const json rep = load(d + "/r.json");
    CHECK(rc == expected_exit(rep));
    // None is a solver failure; every flight that is not ok diverged (most do within 3 s).
    CHECK(rep["failures"]["solver_failure"] == 0);
    const int diverged = rep["failures"]["diverged"].get<int>();
    CHECK(diverged + rep["failures"]["ok"].get<int>() == 30);
    CHECK(diverged >= 25);
    // The branch is reached: some flights' divergence was found after CVODE had stopped.
    int after_cvode_stopped = 0;
    for (const auto& m : rep["runs"]["message"])
      after_cvode_stopped += m.get<std::string>().find("CV_TOO_MUCH_WORK") != std::string::npos;
    CHECK(after_cvode_stopped > 0);
    // Diverged flights fail convergence and decay (judged), never "not judged".
    CHECK(rep["claims"]["converged"]["fails_all"].get<int>() >= diverged);
    CHECK(rep["claims"]["exponential_decay"]["fails_all"].get<int>() >= diverged);
    CHECK(rep["verdict"]["numerical_failures"] == 0);
  }
}

SCENARIO("A solver failure is counted apart and judges no claim (issue 14)", "[montecarlo][fault]") {
  const std::string d = tmpdir();
  json doc = json::parse(quadsim::io::default_config_text());
  doc["simulation"]["duration"] = 1.0;
  doc["simulation"]["max_total_steps"] = 2000;  // a healthy 1 s flight needs more
  doc["montecarlo"]["n"] = 6;
  std::ofstream(d + "/budget.json") << doc.dump();
  REQUIRE(sh(bin + " montecarlo -q --config " + d + "/budget.json -o " + d + "/r.json") == 0);
  const json rep = load(d + "/r.json");
  REQUIRE(rep["failures"]["solver_failure"] == 6);
  CHECK(rep["verdict"]["numerical_failures"] == 6);
  CHECK(rep["verdict"]["runs_inside_with_a_failed_claim"] == 0);
  CHECK(rep["verdict"]["status"] == "inconclusive");  // nothing judged: never "holds"
  for (const char* c : {"ud_bounded_away_from_zero", "qtilde0_bounded_away_from_zero", "exponential_decay",
                        "lyapunov_nonincreasing", "converged"}) {
    CHECK(rep["claims"][c]["not_judged_all"] == 6);
    CHECK(rep["claims"][c]["fails_all"] == 0);
  }
  // The gate refuses it for its solver failures and for judging nothing, not for a failed claim.
  const std::string gate = "/usr/bin/python3 " + std::string(QUADSIM_SOURCE_DIR) + "/tools/stability_gate ";
  CHECK(sh(gate + d + "/r.json > " + d + "/g.txt") == 1);
  const std::string out = quadsim::io::read_text_file(d + "/g.txt");
  CHECK(out.find("solver failure") != std::string::npos);
  CHECK(out.find("INCONCLUSIVE") != std::string::npos);
  CHECK(out.find("FAILED claim") == std::string::npos);
}

SCENARIO("Every count of a report carries its exact 95 % interval, and the verdict its bound in words",
         "[montecarlo][stats]") {
  const std::string d = tmpdir(), cfg = small_config(d);
  REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " -o " + d + "/r.json") == 0);
  const json rep = load(d + "/r.json");
  // Each interval is the two-sided 95 % Clopper-Pearson interval of count / its denominator, and holds
  // the fraction.
  auto check_interval = [](const json& iv, std::uint64_t k, std::uint64_t n) {
    INFO(iv.dump() << " for " << k << " of " << n);
    if (n == 0) {
      CHECK(iv.is_null());
      return;
    }
    const quadsim::verify::Interval e = quadsim::verify::clopper_pearson(k, n, 0.95);
    REQUIRE(iv.is_array());
    CHECK(iv[0].get<double>() == e.lo);
    CHECK(iv[1].get<double>() == e.hi);
    CHECK(iv[0].get<double>() <= double(k) / n);
    CHECK(iv[1].get<double>() >= double(k) / n);
  };
  for (const auto& [name, c] : rep["claims"].items()) {
    INFO(name);
    const json& iv = c.at("interval_95");
    const std::uint64_t total = c["total"], inside = c["inside"], out = c["not_inside"];
    for (const char* k : {"holds_all", "fails_all", "not_judged_all"}) check_interval(iv.at(k), c[k], total);
    for (const char* k : {"holds_inside", "fails_inside", "not_judged_inside"}) check_interval(iv.at(k), c[k], inside);
    for (const char* k : {"holds_outside", "fails_outside", "not_judged_outside"}) check_interval(iv.at(k), c[k], out);
    check_interval(iv.at("fraction_all"), c["holds_all"], c["judged_all"]);
    check_interval(iv.at("fraction_inside"), c["holds_inside"], c["judged_inside"]);
  }
  const std::uint64_t finished = rep["finished"], inside = rep["inside_assumptions"]["count"];
  for (const char* k : {"count", "outside", "unknown"})
    check_interval(rep["inside_assumptions"]["interval_95"].at(k), rep["inside_assumptions"][k], finished);
  for (const char* k : {"ok", "diverged", "solver_failure", "controller_failure"})
    check_interval(rep["failures"]["interval_95"].at(k), rep["failures"][k], finished);
  check_interval(rep["verdict"]["interval_95"]["numerical_failures"], rep["verdict"]["numerical_failures"], finished);
  const json& fp = rep["verdict"]["failure_probability_inside"];
  CHECK(fp["k"] == rep["verdict"]["runs_inside_with_a_failed_claim"]);
  CHECK(fp["n"] == inside);
  CHECK(fp["upper_95"].get<double>() == quadsim::verify::clopper_pearson_upper(fp["k"], inside, 0.95));
  CHECK(fp["upper"] == fp["upper_95"]);
  CHECK(fp["text"] == quadsim::verify::bound_text("failure probability inside the assumptions", fp["k"], inside,
                                                  fp["upper_95"], 0.95));
  CHECK(fp["text"].get<std::string>().find(" (95 %, 0 of " + std::to_string(inside) + ")") != std::string::npos);
  // merge builds the same keys (it calls build_report).
  REQUIRE(sh(bin + " merge " + d + "/r.json -o " + d + "/m.json > /dev/null 2>&1") == 0);
  const json m = load(d + "/m.json");
  CHECK(m["verdict"]["failure_probability_inside"] == fp);
  CHECK(m["claims"] == rep["claims"]);
}

namespace {
/// The small study with `edit` applied to its document.
template <class F>
std::string small_config_with(const std::string& dir, const std::string& name, F edit) {
  json doc = json::parse(quadsim::io::default_config_text());
  doc["simulation"]["duration"] = 1.0;
  doc["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
  doc["montecarlo"]["n"] = 24;
  edit(doc);
  const std::string p = dir + "/" + name;
  std::ofstream(p) << doc.dump(2);
  return p;
}
}  // namespace

SCENARIO("Runs outside Theorem 2's assumptions are counted by assumption, and merge rebuilds the counts",
         "[montecarlo][assumptions]") {
  const std::string d = tmpdir();
  const std::string cfg = small_config_with(d, "sat_config.json", [](json& doc) { doc["controller"]["actuator"] = "saturated"; });
  REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " -o " + d + "/sat.json 2> " + d + "/sat.err") == 0);
  const json rep = load(d + "/sat.json");
  const json& in = rep["inside_assumptions"];
  THEN("every run is outside, all of them for ideal_actuator, and nothing else is named") {
    REQUIRE(in["outside"] == 24);
    CHECK(in["outside_by_assumption"]["ideal_actuator"] == 24);
    for (const char* other : {"dt_shaping", "gain_condition", "theory_attitude_mode", "smooth_reference"})
      CHECK(in["outside_by_assumption"][other] == 0);
    for (const auto& f : rep["runs"]["failed_assumptions"]) CHECK(f.get<std::string>().find("ideal_actuator") == 0);
    // the warning before flying: no run can be inside, and which assumption rules them out
    const std::string err = quadsim::io::read_text_file(d + "/sat.err");
    CHECK(err.find("no run can be inside Theorem 2's assumptions") != std::string::npos);
    CHECK(err.find("ideal_actuator") != std::string::npos);
  }
  THEN("two shards merge into the same counts, recomputed from the per-run columns") {
    REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " --shard 1/2 -o " + d + "/a.json 2>/dev/null") == 0);
    REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " --shard 2/2 -o " + d + "/b.json 2>/dev/null") == 0);
    CHECK(load(d + "/a.json")["inside_assumptions"]["outside_by_assumption"]["ideal_actuator"] == 12);
    REQUIRE(sh(bin + " merge " + d + "/a.json " + d + "/b.json -o " + d + "/m.json > /dev/null 2>&1") == 0);
    CHECK(load(d + "/m.json")["inside_assumptions"] == in);
  }
  THEN("negative control: the default small study names an assumption exactly for its outside runs") {
    const std::string def = small_config_with(d, "def_config.json", [](json&) {});
    REQUIRE(sh(bin + " montecarlo -q --config " + def + " -o " + d + "/def.json 2> " + d + "/def.err") == 0);
    const json r = load(d + "/def.json");
    const json& t = r["runs"];
    std::size_t outside = 0, named = 0;
    for (std::size_t i = 0; i < t["index"].size(); ++i) {
      outside += t["assumptions"][i] == "outside";
      named += !t["failed_assumptions"][i].get<std::string>().empty();
      CHECK((t["assumptions"][i] == "outside") == !t["failed_assumptions"][i].get<std::string>().empty());
    }
    CHECK(named == outside);
    CHECK(r["inside_assumptions"]["outside_by_assumption"]["ideal_actuator"] == 0);
    CHECK(quadsim::io::read_text_file(d + "/def.err").find("no run can be inside") == std::string::npos);
  }
}

SCENARIO("Each run's peak commanded rotor speed is reported, and the runs above max_rotor_speed counted",
         "[montecarlo][rotor_speed]") {
  const std::string d = tmpdir();
  // The ideal actuator applies any speed; 700 rad/s (hover 597, thrust-to-weight 1.37) is exceeded by some starts.
  const std::string cfg = small_config_with(d, "r_config.json", [](json& doc) { doc["vehicle"]["max_rotor_speed"] = 700.0; });
  REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " -o " + d + "/r.json") == 0);
  const json rep = load(d + "/r.json");
  const json& peaks = rep["runs"]["peak_rotor_speed"];
  REQUIRE(peaks.size() == 24);
  std::size_t above = 0;
  for (const auto& p : peaks) {
    CHECK(p.get<double>() > 500.0);  // at least near hover
    above += p.get<double>() > 700.0;
  }
  CHECK(rep["rotor_speed"]["max_rotor_speed"] == 700.0);
  CHECK(rep["rotor_speed"]["exceeding_max_rotor_speed"] == above);
  CHECK(above > 0);
  CHECK(above < 24);
  // The replay's controller-independent metrics (verify/flight_metrics.hpp, another code path) agree bit for bit.
  const int i = 5;
  REQUIRE(sh(bin + " run --replay " + d + "/r.json --index 5 -o " + d + "/replay > /dev/null") == 0);
  CHECK(load(d + "/replay/summary.json")["recovery"]["peak_rotor_speed"] == peaks[i]);
}

SCENARIO("A worst run of converged gives the raw final error with its threshold, and the ratio beside it",
         "[montecarlo][worst_runs]") {
  const std::string d = tmpdir(), cfg = small_config(d);
  REQUIRE(sh(bin + " montecarlo -q --config " + cfg + " -o " + d + "/w.json") == 0);
  const json rep = load(d + "/w.json");
  const json& list = rep["worst_runs"]["converged"];
  REQUIRE(list.size() > 0);
  const json& checks = rep["config"]["checks"];
  const std::map<std::string, std::string> threshold_key = {{"position_error", "converged_position"},
                                                           {"velocity_error", "converged_velocity"},
                                                           {"attitude_error_deg", "converged_attitude_deg"},
                                                           {"body_rate_error", "converged_body_rate"}};
  for (const json& w : list) {
    const std::string q = w["quantity"];
    const std::size_t i = w["index"];
    INFO("run " << i << ": " << w.dump());
    CHECK(w["value"] == rep["runs"][q][i]);  // what run --replay prints as the final error
    CHECK(w["threshold"] == checks[threshold_key.at(q)]);
    CHECK(w["ratio"] == rep["runs"]["converged_ratio"][i]);
    CHECK(w["ratio"].get<double>() == Approx(w["value"].get<double>() / w["threshold"].get<double>()).epsilon(1e-12));
  }
  // The other claims' entries: their value and the threshold it is judged against.
  CHECK(rep["worst_runs"]["ud_bounded_away_from_zero"][0]["threshold"] == checks["min_ud_norm"]);
  CHECK(rep["worst_runs"]["exponential_decay"][0]["threshold"] == checks["min_decay_rate"]);
}

namespace {
// A compare config as a small, fast study (short flights, RK4).
std::string small_study_of(const std::string& dir, const std::string& compare_config, const char* name) {
  // The resolved config (its vehicle include read), so that the copy flies from another folder.
  const std::string resolved = dir + "/" + name + "_resolved.json";
  REQUIRE(sh(bin + " config show " + std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/" + compare_config + " > " +
             resolved) == 0);
  json doc = load(resolved);
  doc["simulation"]["duration"] = 6.0;
  doc["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
  doc["montecarlo"] = {{"n", 16}, {"seed", 3}};
  const std::string p = dir + "/" + name + ".json";
  std::ofstream(p) << doc.dump(2);
  return p;
}
}  // namespace

SCENARIO("Lee and PX4 studies carry their claim sets and the generic claims, deterministic across threads, shards and merge, exported",
         "[montecarlo][determinism][claim_sets]") {
  const std::string d = tmpdir();
  for (const auto& [file, set] : {std::pair<std::string, std::string>{"lee.json", "lee"}, {"px4.json", "generic"}}) {
    const std::string cfg = small_study_of(d, file, set.c_str());
    GIVEN("the " + file + " study flown on 1 and 2 threads and as two shards") {
      const int e1 = sh(bin + " montecarlo -q -c " + cfg + " -j 1 -o " + d + "/" + set + "1.json");
      REQUIRE((e1 == 0 || e1 == 3));
      REQUIRE(sh(bin + " montecarlo -q -c " + cfg + " -j 2 -o " + d + "/" + set + "2.json") == e1);
      for (const char* k : {"1", "2"}) {
        const int es = sh(bin + " montecarlo -q -c " + cfg + " --shard " + k + "/2 -o " + d + "/" + set + "s" + k + ".json");
        REQUIRE((es == 0 || es == 3));  // 3: a claim failed inside (the report is written)
      }
      REQUIRE(sh(bin + " merge " + d + "/" + set + "s1.json " + d + "/" + set + "s2.json -o " + d + "/" + set +
                 "m.json 2>/dev/null") == e1);
      const json r1 = strip_timing(load(d + "/" + set + "1.json"));
      THEN("the reports agree byte for byte, and carry the set's claims and the generic claims") {
        CHECK(r1.dump() == strip_timing(load(d + "/" + set + "2.json")).dump());
        CHECK(r1.dump() == strip_timing(load(d + "/" + set + "m.json")).dump());
        CHECK(r1["claim_set"]["name"] == set);
        CHECK(r1["generic_claims"]["claims"]["recovered"]["total"] == 16);
        CHECK(r1["runs"]["generic_recovered"].size() == 16);
        if (set == "lee") {
          CHECK(r1["claims"].contains("attitude_error_bounded"));
          CHECK(r1["runs"].contains("assumptions_attitude_error_bounded"));
          CHECK_FALSE(r1["claims"].contains("ud_bounded_away_from_zero"));
          CHECK_FALSE(r1.contains("certificate"));
        } else {
          CHECK(r1["claims"].empty());
        }
      }
      AND_THEN("export writes one row per run with the generic columns") {
        REQUIRE(sh(bin + " export " + d + "/" + set + "1.json --csv " + d + "/" + set + ".csv 2>/dev/null") == 0);
        std::ifstream in(d + "/" + set + ".csv");
        std::string header, line;
        std::getline(in, header);
        int rows = 0;
        while (std::getline(in, line)) ++rows;
        CHECK(rows == 16);
        CHECK(header.find("generic_tracking_error_bounded") != std::string::npos);
      }
    }
  }
}

SCENARIO("A study with sampled model error lists each run's factors, the ones its flight flew with",
         "[montecarlo][model_error]") {
  json doc = json::parse(quadsim::io::default_config_text());
  doc["simulation"]["duration"] = 0.5;
  doc["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
  doc["montecarlo"]["n"] = 12;
  doc["environment"]["seed"] = 7;  // the world's seed, not montecarlo.seed, draws the factors
  doc["model_error"] = {{"mass", {0.8, 1.2}}, {"inertia", 1.1}, {"arm_length", {0.9, 1.1}}};
  const quadsim::io::Config config = quadsim::io::parse_config(doc);
  const auto mc = quadsim::io::parse_montecarlo(doc, config.simulation.divergence);
  const auto model = std::make_shared<const quadsim::verify::CheckedModel>(config, config.checks);
  const auto b = quadsim::montecarlo::run_batch(model, mc, {});
  const json runs = quadsim::montecarlo::build_report(*model, json::object(), mc, b.records, true, 0, 1, {})["runs"];
  THEN("only the factors drawn per run are columns (a fixed factor is in the config)") {
    CHECK(runs.contains("model_error_mass"));
    CHECK(runs.contains("model_error_arm_length"));
    CHECK_FALSE(runs.contains("model_error_inertia"));
    CHECK_FALSE(runs.contains("model_error_thrust_coefficient"));
  }
  THEN("each run's factors are those its flight flew with (sim::FlightResult::model_error), within the range") {
    quadsim::verify::CheckedSimulator sim(model);
    std::size_t distinct = 0;
    for (std::size_t i = 0; i < 12; ++i) {
      const auto f = sim.fly(quadsim::montecarlo::initial_state_of(mc, i), nullptr, {}, i);
      INFO("run " << i);
      CHECK(runs["model_error_mass"][i].get<double>() == f.model_error.mass);
      CHECK(runs["model_error_arm_length"][i].get<double>() == f.model_error.arm_length);
      CHECK(f.model_error.inertia == 1.1);
      CHECK(f.model_error.mass >= 0.8);
      CHECK(f.model_error.mass <= 1.2);
      distinct += i > 0 && runs["model_error_mass"][i] != runs["model_error_mass"][i - 1];
    }
    CHECK(distinct == 11);  // drawn per run
  }
  THEN("a study without model error has no such column (its report unchanged)") {
    json plain = doc;
    plain.erase("model_error");
    const quadsim::io::Config c2 = quadsim::io::parse_config(plain);
    const auto m2 = std::make_shared<const quadsim::verify::CheckedModel>(c2, c2.checks);
    const auto b2 = quadsim::montecarlo::run_batch(m2, mc, {});
    const json r2 = quadsim::montecarlo::build_report(*m2, json::object(), mc, b2.records, true, 0, 1, {})["runs"];
    for (const auto& [name, col] : r2.items()) CHECK(name.rfind("model_error_", 0) != 0);
  }
}
