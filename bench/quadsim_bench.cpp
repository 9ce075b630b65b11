// quadsim_bench — the performance benchmark of issue 7. Prints one JSON document on stdout.
//
// Sections:
//  * flights[]: for a representative flight (a config file, default configs/tilt30_recovery.json) and
//    a random-attitude flight (same config, initial state from the Monte-Carlo sampler), every
//    integrator setting's CPU time per flight (median over repeats, thread CPU time), work counters
//    and its accuracy against a tight reference flight, compared at every controller sample.
//  * montecarlo: flights/s of montecarlo::run_batch (the path of `quadsim montecarlo`, report writing
//    aside) on the first runs of the embedded default study, at 1 and 2 threads, with the study's CVODE
//    integrator and with RK4.
//  * allocations: heap allocations per controller sample inside Simulator::fly.
//  * rotor_lag: per-flight cost with vehicle.rotor_dynamics on (17 states) against off (13), timed A/B
//    interleaved flight by flight, and allocations per sample with the lag on.
//  * controllers: Kang, Lee and PX4 (controller.type) on the same flights (the config's, and random-attitude
//    starts) and integrators (the study's CVODE, RK4 x1), flown in rotation flight by flight: CPU time and
//    steps per flight, the ratios Lee/Kang and PX4/Kang, each controller's own cost per update() (its
//    recorded states replayed in a tight loop), and allocations per sample for each controller. A fourth,
//    diagnostic case, px4_no_vel_i (PX4 without its velocity integrators), shows what the cascade's slow
//    integral mode costs CVODE (docs/performance.md "Controllers").
//
// Timings are CPU time of the measuring thread (clock_gettime(CLOCK_THREAD_CPUTIME_ID)), so other
// processes on a shared machine inflate them less than wall time; the Monte-Carlo section reports
// wall time too (that is what scaling is about). Nothing here asserts on time.
#include <dlfcn.h>
#include <sundials/sundials_version.h>
#include <cvode/cvode.h>
#include <sys/resource.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <type_traits>
#include <vector>

#include "alloc_counter.hpp"
#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim//io/config.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/sampler.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/sim/trajectory_log.hpp"
#include "quadsim/verify/monitor.hpp"

#ifndef QUADSIM_SOURCE_DIR
#define QUADSIM_SOURCE_DIR "."
#endif

namespace {

using nlohmann::json;
using quadsim::io::Config;
using quadsim::io::IntegratorConfig;
using quadsim::sim::CvodeSettings;
// Flights as quadsim flies them: with the claims monitor of the configuration (Kang) attached.
using FlightModel = quadsim::verify::CheckedModel;
using Simulator = quadsim::verify::CheckedSimulator;
using quadsim::sim::TrajectoryLog;

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double process_cpu_s() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// ---- integrator settings ----

struct Setting {
  std::string name;
  IntegratorConfig integrator;
};

// h0 < 0: the config's default initial step 1e-5 s·sqrt(rtol/1e-8) (no name suffix); 0: CVODE's own
// estimate at every restart ("_h0_estimate"); > 0: that step.
constexpr double kConfigH0 = -1.0;
double config_h0(double rtol) { return 1e-5 * std::sqrt(rtol / 1e-8); }

Setting cvode(CvodeSettings::Method method, double rtol, double atol, double h0 = kConfigH0, int max_order = 0) {
  IntegratorConfig ic;
  ic.type = IntegratorConfig::Type::Cvode;
  ic.cvode.method = method;
  ic.cvode.rtol = rtol;
  ic.cvode.atol = atol;
  ic.cvode.initial_step = h0 < 0 ? config_h0(rtol) : h0;
  ic.cvode.max_order = max_order;
  char name[128];
  std::snprintf(name, sizeof name, "cvode_%s_rtol%g_atol%g", method == CvodeSettings::Method::Adams ? "adams" : "bdf",
                rtol, atol);
  std::string s = name;
  if (h0 == 0.0) s += "_h0_estimate";
  if (h0 > 0) {
    std::snprintf(name, sizeof name, "_h0_%g", h0);
    s += name;
  }
  if (max_order > 0) s += "_maxord" + std::to_string(max_order);
  return {s, ic};
}

// One CVODE setting changed, and the setting's name suffixed with tag and value (e.g. "_es4").
Setting with_cvode(Setting st, double CvodeSettings::*field, const char* tag, double value) {
  st.integrator.cvode.*field = value;
  char buf[32];
  std::snprintf(buf, sizeof buf, "_%s%g", tag, value);
  st.name += buf;
  return st;
}

Setting early_step_growth(Setting st, double eta) {
  return with_cvode(std::move(st), &CvodeSettings::eta_max_early_step, "es", eta);
}

Setting convergence_coefficient(Setting st, double coef) {
  return with_cvode(std::move(st), &CvodeSettings::nonlinear_conv_coef, "ncc", coef);
}

Setting serial_vector(Setting st) {
  st.integrator.cvode.fixed_length_vector = false;
  st.name += "_serial";
  return st;
}

// "--cvode METHOD,RTOL,ATOL[,H0[,VECTOR[,ETA_ES[,NCC]]]]".
Setting parse_setting(const std::string& text) {
  std::vector<std::string> f;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) f.push_back(item);
  if (f.size() < 3 || f.size() > 7 || (f[0] != "adams" && f[0] != "bdf"))
    throw std::invalid_argument("--cvode " + text + ": expected METHOD,RTOL,ATOL[,H0[,VECTOR[,ETA_ES[,NCC]]]]");
  const double rtol = std::stod(f[1]), atol = std::stod(f[2]);
  const double h0 = f.size() < 4 || f[3] == "default" ? kConfigH0 : std::stod(f[3]);
  Setting st = cvode(f[0] == "adams" ? CvodeSettings::Method::Adams : CvodeSettings::Method::Bdf, rtol, atol, h0);
  if (f.size() >= 5) {
    if (f[4] != "fixed" && f[4] != "serial") throw std::invalid_argument("--cvode " + text + ": VECTOR must be fixed or serial");
    st.integrator.cvode.fixed_length_vector = f[4] == "fixed";
    st.name += "_" + f[4];
  }
  if (f.size() >= 6) st = early_step_growth(st, std::stod(f[5]));
  if (f.size() == 7) st = convergence_coefficient(st, std::stod(f[6]));
  return st;
}

// A resolved CVODE integrator as a named setting, named like the settings above: the suffixes of
// cvode() and of the helpers for whatever differs from the config rule and CVODE's defaults.
Setting named(const IntegratorConfig& ic) {
  const CvodeSettings& c = ic.cvode;
  const CvodeSettings defaults;
  Setting st = cvode(c.method, c.rtol, c.atol, c.initial_step == config_h0(c.rtol) ? kConfigH0 : c.initial_step,
                     c.max_order);
  if (c.eta_max_early_step != defaults.eta_max_early_step) st = early_step_growth(std::move(st), c.eta_max_early_step);
  if (c.nonlinear_conv_coef != defaults.nonlinear_conv_coef)
    st = convergence_coefficient(std::move(st), c.nonlinear_conv_coef);
  if (!c.fixed_length_vector) st = serial_vector(std::move(st));
  st.integrator = ic;  // every other key as the config resolved it
  return st;
}

// The general default: what a config that says only {"type": "cvode"} gets.
Setting default_setting() {
  json doc = json::parse(quadsim::io::default_config_text());
  doc["simulation"]["integrator"] = {{"type", "cvode"}};
  return named(quadsim::io::parse_config(doc, "<general default>").simulation.integrator);
}

// The default Monte-Carlo study's integrator (configs/montecarlo_default.json, embedded).
Setting study_setting() {
  const Config c = quadsim::io::parse_config(json::parse(quadsim::io::default_config_text()), "<embedded default>");
  return named(c.simulation.integrator);
}

Setting rk4(int substeps) {
  IntegratorConfig ic;
  ic.type = IntegratorConfig::Type::Rk4;
  ic.rk4_substeps = substeps;
  return {"rk4_x" + std::to_string(substeps), ic};
}

// The integrator as the config writes it (every key resolved).
json describe(const IntegratorConfig& ic) { return quadsim::io::to_json(ic); }

std::shared_ptr<const FlightModel> make_model(Config c, const IntegratorConfig& ic) {
  c.simulation.integrator = ic;
  // Log every controller sample: accuracy is compared at the samples (logging is off while timing).
  c.simulation.output_rate_hz = c.controller.rate_hz;
  return std::make_shared<const FlightModel>(c, c.checks);
}

// ---- accuracy ----

struct Errors {
  double position_m = 0;     ///< max_k |x_k − x_ref,k|
  double attitude_rad = 0;   ///< max_k angle(q_ref,k^* q_k)
  bool comparable = true;    ///< same number of rows (both flights completed)
};

Errors compare(const TrajectoryLog& a, const TrajectoryLog& ref) {
  Errors e;
  const auto& ra = a.rows();
  const auto& rr = ref.rows();
  e.comparable = ra.size() == rr.size();
  const std::size_t n = std::min(ra.size(), rr.size());
  for (std::size_t k = 0; k < n; ++k) {
    const auto& x = ra[k];
    const auto& y = rr[k];
    // Columns (TrajectoryLog contract): t, x,y,z (1..3), vx,vy,vz, qw,qx,qy,qz (7..10), ...
    const double dp = std::sqrt((x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]) + (x[3] - y[3]) * (x[3] - y[3]));
    const Eigen::Quaterniond qa(x[7], x[8], x[9], x[10]), qr(y[7], y[8], y[9], y[10]);
    const Eigen::Quaterniond d = qr.conjugate() * qa;
    const double ang = 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));  // q and −q: same attitude
    e.position_m = std::max(e.position_m, dp);
    e.attitude_rad = std::max(e.attitude_rad, ang);
  }
  return e;
}

// ---- one setting on one flight ----

struct Timed {
  double cpu_us_median = 0, cpu_us_min = 0;
  quadsim::verify::CheckedFlight result;
};

Timed time_flights(Simulator& sim, const quadsim::io::InitialStateConfig& x0, int repeats) {
  Timed t;
  t.result = sim.fly(x0);  // warm-up (caches, lazy set-up); not timed
  std::vector<double> us;
  for (int r = 0; r < repeats; ++r) {
    const double c0 = thread_cpu_s();
    t.result = sim.fly(x0);
    us.push_back(1e6 * (thread_cpu_s() - c0));
  }
  t.cpu_us_median = median(us);
  t.cpu_us_min = *std::min_element(us.begin(), us.end());
  return t;
}

json run_setting(const Config& base, const Setting& s, const quadsim::io::InitialStateConfig& x0,
                 const TrajectoryLog& ref, int repeats) {
  auto model = make_model(base, s.integrator);
  Simulator sim(model);
  const Timed t = time_flights(sim, x0, repeats);
  TrajectoryLog log;
  sim.fly(x0, &log);
  const Errors e = compare(log, ref);
  const auto& st = t.result.integrator;
  json j = {{"name", s.name},
            {"integrator", describe(s.integrator)},
            {"status", quadsim::sim::to_string(t.result.status)},
            {"cpu_us_per_flight", t.cpu_us_median},
            {"cpu_us_per_flight_min", t.cpu_us_min},
            {"flights_per_s", 1e6 / t.cpu_us_median},
            {"steps_per_flight", st.steps},
            {"rhs_evals_per_flight", st.rhs_evals},
            {"error_test_fails_per_flight", st.error_test_fails},
            {"nonlinear_conv_fails_per_flight", st.nonlinear_conv_fails},
            {"cpu_ns_per_step", 1e3 * t.cpu_us_median / std::max(1L, st.steps)},
            {"max_position_error_m", e.position_m},
            {"max_attitude_error_rad", e.attitude_rad}};
  if (!t.result.message.empty()) j["message"] = t.result.message;
  if (!e.comparable) j["note"] = "trajectories of different length (a flight did not complete)";
  return j;
}

quadsim::io::InitialStateConfig to_initial_state(const quadsim::montecarlo::InitialCondition& ic) {
  quadsim::io::InitialStateConfig s;
  s.position_W = ic.position_W;
  s.velocity_W = ic.velocity_W;
  s.body_rate_B = ic.body_rate_B;
  s.attitude_WB = ic.attitude_WB;
  return s;
}

json state_json(const quadsim::io::InitialStateConfig& s) {
  const auto v = [](const Eigen::Vector3d& a) { return json::array({a.x(), a.y(), a.z()}); };
  const double tilt_deg = std::acos(std::clamp(quadsim::math::body_z(s.attitude_WB).z(), -1.0, 1.0)) * 180.0 / quadsim::math::kPi;
  return {{"position_m", v(s.position_W)},
          {"velocity_m_per_s", v(s.velocity_W)},
          {"body_rate_rad_per_s", v(s.body_rate_B)},
          {"attitude_wxyz", {s.attitude_WB.w(), s.attitude_WB.x(), s.attitude_WB.y(), s.attitude_WB.z()}},
          {"tilt_deg", tilt_deg}};
}

// The reference flight: CVODE Adams at rtol 1e-12 / atol 1e-14 (bench_flight cross-checks it
// against RK4 with 64 substeps).
Setting reference_setting() { return cvode(CvodeSettings::Method::Adams, 1e-12, 1e-14, 0.0); }

// Accuracy over many flights: runs 0..n-1 of the random-attitude sampler, each setting's worst
// position and attitude error against that flight's reference (no timing). One flight's error says
// little about a default; this is what the defaults are chosen on.
json bench_accuracy(const Config& base, const quadsim::montecarlo::SamplerParams& sp, std::uint64_t seed, std::size_t n,
                    const std::vector<Setting>& settings) {
  struct Acc {
    double max_pos = 0, sum_pos = 0, max_att = 0, sum_steps = 0;
    std::size_t over_1e6 = 0, incomplete = 0;
  };
  std::vector<Acc> acc(settings.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto x0 = to_initial_state(quadsim::montecarlo::sample_initial_condition(sp, seed, i));
    TrajectoryLog ref;
    Simulator(make_model(base, reference_setting().integrator)).fly(x0, &ref);
    for (std::size_t k = 0; k < settings.size(); ++k) {
      TrajectoryLog log;
      const auto r = Simulator(make_model(base, settings[k].integrator)).fly(x0, &log);
      const Errors e = compare(log, ref);
      Acc& a = acc[k];
      a.max_pos = std::max(a.max_pos, e.position_m);
      a.sum_pos += e.position_m;
      a.max_att = std::max(a.max_att, e.attitude_rad);
      a.sum_steps += static_cast<double>(r.integrator.steps);
      a.over_1e6 += e.position_m > 1e-6;
      a.incomplete += !e.comparable;
    }
  }
  json rows = json::array();
  for (std::size_t k = 0; k < settings.size(); ++k) {
    const Acc& a = acc[k];
    rows.push_back({{"name", settings[k].name},
                    {"integrator", describe(settings[k].integrator)},
                    {"flights", n},
                    {"max_position_error_m", a.max_pos},
                    {"mean_max_position_error_m", a.sum_pos / static_cast<double>(n)},
                    {"max_attitude_error_rad", a.max_att},
                    {"flights_over_1e-6_m", a.over_1e6},
                    {"flights_incomplete", a.incomplete},
                    {"mean_steps_per_flight", a.sum_steps / static_cast<double>(n)}});
  }
  return {{"config", base.source},
          {"flights", n},
          {"initial_states", "runs 0..n-1 of the random-attitude sampler (uniform SO(3), see flights[1])"},
          {"sampler_seed", seed},
          {"reference", describe(reference_setting().integrator)},
          {"settings", rows}};
}

json bench_flight(const std::string& name, const Config& base, const quadsim::io::InitialStateConfig& x0,
                  const std::vector<Setting>& settings, const std::vector<Setting>& tuning, int repeats) {
  // Reference: CVODE Adams at rtol 1e-12 / atol 1e-14, cross-checked against RK4 with 64 substeps.
  const Setting ref_setting = reference_setting();
  TrajectoryLog ref, ref_rk4;
  double ref_cpu_us = 0;
  {
    Simulator sim(make_model(base, ref_setting.integrator));
    const double c0 = thread_cpu_s();
    sim.fly(x0, &ref);
    ref_cpu_us = 1e6 * (thread_cpu_s() - c0);
    Simulator sim64(make_model(base, rk4(64).integrator));
    sim64.fly(x0, &ref_rk4);
  }
  const Errors cross = compare(ref_rk4, ref);
  json j = {{"name", name},
            {"config", base.source},
            {"duration_s", base.simulation.duration},
            {"controller_rate_hz", base.controller.rate_hz},
            {"samples_per_flight", base.samples()},
            {"initial_state", state_json(x0)},
            {"reference",
             {{"integrator", describe(ref_setting.integrator)},
              {"compared_at", "every controller sample"},
              {"cpu_us_per_flight", ref_cpu_us},
              {"cross_check_rk4_x64_max_position_error_m", cross.position_m},
              {"cross_check_rk4_x64_max_attitude_error_rad", cross.attitude_rad}}}};
  json rows = json::array();
  double rk4_us = 0;
  for (const auto& s : settings) {
    rows.push_back(run_setting(base, s, x0, ref, repeats));
    if (s.name == "rk4_x1") rk4_us = rows.back()["cpu_us_per_flight"];
  }
  json tune = json::array();
  for (const auto& s : tuning) tune.push_back(run_setting(base, s, x0, ref, repeats));
  if (rk4_us > 0) {
    for (auto& r : rows) r["cost_ratio_to_rk4_x1"] = r["cpu_us_per_flight"].get<double>() / rk4_us;
    for (auto& r : tune) r["cost_ratio_to_rk4_x1"] = r["cpu_us_per_flight"].get<double>() / rk4_us;
  }
  j["settings"] = rows;
  j["tuning"] = tune;
  return j;
}

// ---- Monte-Carlo throughput ----

// The embedded default study of `quadsim montecarlo` (configs/montecarlo_default.json), with its
// integrator section replaced by `integrator` when that is not null.
std::pair<Config, quadsim::montecarlo::MonteCarloConfig> default_study(const json& integrator) {
  json doc = json::parse(quadsim::io::default_config_text());
  if (!integrator.is_null()) doc["simulation"]["integrator"] = integrator;
  quadsim::io::Config config = quadsim::io::parse_config(doc, "<embedded default>");
  return {config, quadsim::io::parse_montecarlo(doc, config.simulation.divergence)};
}

// Throughput of run_batch (the code path of `quadsim montecarlo`, without writing the report) on the
// default study's first n runs.
json bench_montecarlo(const json& integrator, std::size_t n, const std::vector<unsigned>& thread_counts) {
  auto [config, mc] = default_study(integrator);
  mc.n = n;
  const json integ = describe(config.simulation.integrator);
  auto model = std::make_shared<const FlightModel>(config, config.checks);
  json runs = json::array();
  double fps1 = 0;
  std::map<std::string, int> statuses;
  long theorem2_first = -1;
  bool same_verdicts = true;
  for (unsigned threads : thread_counts) {
    quadsim::montecarlo::BatchOptions opt;
    opt.threads = threads;
    const double cpu0 = process_cpu_s();
    const auto res = quadsim::montecarlo::run_batch(model, mc, opt);
    const double cpu = process_cpu_s() - cpu0;
    const double fps = n / res.wall_s;
    if (threads == 1) fps1 = fps;
    long theorem2 = 0;
    for (const auto& r : res.records) theorem2 += r.theorem2_claims();
    if (theorem2_first < 0) theorem2_first = theorem2;
    same_verdicts = same_verdicts && theorem2 == theorem2_first;
    if (statuses.empty())
      for (const auto& r : res.records) ++statuses[r.status];
    json r = {{"threads", res.threads},
              {"wall_s", res.wall_s},
              {"cpu_s", cpu},
              {"flights_per_s", fps},
              {"cpu_us_per_flight", 1e6 * cpu / n},
              {"projected_wall_s_for_10000_flights", 10000.0 / fps},
              {"theorem2_claims_hold", theorem2}};
    if (fps1 > 0 && threads > 1) r["scaling_vs_1_thread"] = fps / fps1;
    runs.push_back(r);
  }
  return {{"integrator", integ},
          {"study", "embedded default (configs/montecarlo_default.json), runs 0..n-1"},
          {"flights", n},
          {"seed", mc.seed},
          {"statuses", statuses},
          {"same_verdicts_for_all_thread_counts", same_verdicts},
          {"runs", runs}};
}

// ---- allocations per sample ----

json bench_allocations(const Config& base, const Setting& s, const quadsim::io::InitialStateConfig& x0, bool trace) {
  // Allocations of a full flight minus those of a 1-sample flight (the fixed set-up: log reserve,
  // result), divided by the sample difference. Both are measured with the log on (the logging path
  // must not allocate either), on an already-warm simulator.
  Config short_cfg = base;
  short_cfg.simulation.duration = 1.0 / base.controller.rate_hz;
  auto long_model = make_model(base, s.integrator);
  auto short_model = make_model(short_cfg, s.integrator);
  Simulator long_sim(long_model), short_sim(short_model);
  TrajectoryLog log_long, log_short;
  long_sim.fly(x0, &log_long);  // warm-up: the log's capacity is now enough
  short_sim.fly(x0, &log_short);

  auto count = [](Simulator& sim, const quadsim::io::InitialStateConfig& x, TrajectoryLog& log, long& samples) {
    const auto a0 = quadsim::bench::alloc_counts();
    samples = sim.fly(x, &log).samples;
    const auto a1 = quadsim::bench::alloc_counts();
    return quadsim::bench::AllocCounts{a1.operator_new - a0.operator_new, a1.malloc - a0.malloc};
  };
  long n_short = 0, n_long = 0;
  const auto a_short = count(short_sim, x0, log_short, n_short);
  if (trace) quadsim::bench::set_alloc_trace(true, 5);
  const auto a_long = count(long_sim, x0, log_long, n_long);
  quadsim::bench::set_alloc_trace(false);
  const double dn = std::max(1L, n_long - n_short);
  return {{"integrator", s.name},
          {"samples_long_flight", n_long},
          {"samples_short_flight", n_short},
          {"operator_new_calls_long_flight", a_long.operator_new},
          {"operator_new_calls_short_flight", a_short.operator_new},
          {"malloc_calls_long_flight", a_long.malloc},
          {"malloc_calls_short_flight", a_short.malloc},
          {"operator_new_per_sample", (a_long.operator_new - a_short.operator_new) / dn},
          {"malloc_per_sample", (a_long.malloc - a_short.malloc) / dn}};
}

// ---- rotor lag: cost on vs off, allocations with it on ----

// The same flight with ideal rotors (A) and with first-order rotor lag τ = 0.02 s (B). The two are timed
// alternately, flight by flight (A, B, A, B, ...), so that a change of machine load hits both alike; the
// ratio of the medians is reported (issue: lag on ≤ 1.5× the cost off).
json bench_rotor_lag(const Config& base, const quadsim::io::InitialStateConfig& x0, const std::vector<Setting>& settings,
                     int repeats, bool trace) {
  Config lag = base;
  lag.vehicle.rotor_dynamics.enabled = true;
  lag.vehicle.rotor_dynamics.time_constant_up = 0.02;
  lag.vehicle.rotor_dynamics.time_constant_down = 0.02;
  json rows = json::array(), allocs = json::array();
  for (const auto& s : settings) {
    Simulator off(make_model(base, s.integrator)), on(make_model(lag, s.integrator));
    quadsim::verify::CheckedFlight r_off = off.fly(x0), r_on = on.fly(x0);  // warm-up
    std::vector<double> us_off, us_on;
    for (int r = 0; r < std::max(repeats, 3); ++r) {
      double c0 = thread_cpu_s();
      r_off = off.fly(x0);
      us_off.push_back(1e6 * (thread_cpu_s() - c0));
      c0 = thread_cpu_s();
      r_on = on.fly(x0);
      us_on.push_back(1e6 * (thread_cpu_s() - c0));
    }
    const double m_off = median(us_off), m_on = median(us_on);
    rows.push_back({{"integrator", s.name},
                    {"status_off", quadsim::sim::to_string(r_off.status)},
                    {"status_on", quadsim::sim::to_string(r_on.status)},
                    {"cpu_us_per_flight_off", m_off},
                    {"cpu_us_per_flight_on", m_on},
                    {"cost_ratio_on_to_off", m_on / m_off},
                    {"steps_per_flight_off", r_off.integrator.steps},
                    {"steps_per_flight_on", r_on.integrator.steps},
                    {"rhs_evals_per_flight_off", r_off.integrator.rhs_evals},
                    {"rhs_evals_per_flight_on", r_on.integrator.rhs_evals}});
    allocs.push_back(bench_allocations(lag, s, x0, trace));
  }
  return {{"rotor_dynamics", {{"time_constant_up_s", 0.02}, {"time_constant_down_s", 0.02}}},
          {"timing", "thread CPU time, off and on timed alternately, median over repeats"},
          {"flights", rows},
          {"allocations_lag_on", allocs}};
}

// ---- controllers: Kang, Lee and PX4 on the same plant and integrator ----

// The flight of `base` (its vehicle, initial state, reference, actuator, integrator) flown by `type`:
// the controller section replaced by {type, rate_hz, actuator} (Lee's and PX4's default gains for the
// vehicle) and, for Lee and PX4, without the DT shaping that only Kang's law takes. Kang: base as is.
Config controller_config(const Config& base, quadsim::io::ControllerConfig::Type type) {
  if (type == quadsim::io::ControllerConfig::Type::Kang) return base;
  json doc = quadsim::io::to_json(base);
  const json actuator = doc["controller"]["actuator"];
  doc["controller"] = {{"type", quadsim::io::to_string(type)}, {"rate_hz", base.controller.rate_hz}, {"actuator", actuator}};
  if (doc.contains("reference")) doc["reference"].erase("dt_shaping");
  return quadsim::io::parse_config(doc, base.source + " (controller " + quadsim::io::to_string(type) + ")");
}

// A diagnostic, not a controller of the comparison: PX4's defaults with the velocity loop's integral
// gains (MPC_XY_VEL_I_ACC, MPC_Z_VEL_I_ACC) set to 0, as Kang's study has K_i = 0. On the ideal plant
// the integrators hold no bias to cancel; what they add is the cascade's slow closed-loop pole (≈ −I·P_pos
// / (P_vel·P_pos + I): 0.18 1/s horizontal, 0.33 1/s vertical with PX4's defaults), the tail during which
// PX4 is still moving when Kang has settled. Flying both isolates what that tail costs the integrator.
Config px4_without_velocity_integrators(const Config& base) {
  json doc = quadsim::io::to_json(controller_config(base, quadsim::io::ControllerConfig::Type::Px4));
  doc["controller"]["MPC_XY_VEL_I_ACC"] = 0.0;
  doc["controller"]["MPC_Z_VEL_I_ACC"] = 0.0;
  return quadsim::io::parse_config(doc, base.source + " (controller px4, velocity integrators off)");
}

// The states at every controller sample of a flight (log rows: t, x, v, q, ω in columns 0..13).
std::vector<quadsim::model::StateVector> recorded_states(const TrajectoryLog& log) {
  std::vector<quadsim::model::StateVector> xs;
  xs.reserve(log.rows().size());
  for (const auto& r : log.rows())
    xs.push_back(quadsim::model::make_state({r[1], r[2], r[3]}, {r[4], r[5], r[6]},
                                            quadsim::math::Quat(r[7], r[8], r[9], r[10]), {r[11], r[12], r[13]}));
  return xs;
}

volatile double g_sink = 0;  // keeps the replayed commands alive

// One replay of `xs` through ctrl.update() (and, with `monitor`, the Kang flight's per-sample monitor):
// thread CPU seconds of the update loop; `allocs` gets the heap allocations made inside it.
template <class C>
double replay_once(const C& ctrl, const std::vector<quadsim::model::StateVector>& xs, double T,
                   const quadsim::verify::KangClaimsSetup* monitor, quadsim::bench::AllocCounts& allocs) {
  std::optional<quadsim::verify::KangMonitor> mon;
  if (monitor) mon.emplace(*monitor);
  typename C::State cs = ctrl.initial_state(xs.front(), 0.0);
  quadsim::control::ControlOutput out;
  typename C::DiagnosticsType diag;
  double acc = 0;
  const auto a0 = quadsim::bench::alloc_counts();
  const double c0 = thread_cpu_s();
  const std::size_t n = xs.size();
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * T;
    if (!ctrl.update(t, xs[k], cs, out, diag)) break;
    if constexpr (std::is_same_v<typename C::DiagnosticsType, quadsim::control::KangDiagnostics>)
      if (mon) acc += mon->observe(t, diag);  // the claims monitor watches Kang's law only
    acc += out.rotor_speed_sq[0];
  }
  const double dt = thread_cpu_s() - c0;
  const auto a1 = quadsim::bench::alloc_counts();
  allocs = {a1.operator_new - a0.operator_new, a1.malloc - a0.malloc};
  g_sink = g_sink + acc;
  return dt;
}

struct ControllerCase {
  std::string name;
  Config config;
};

json bench_controllers(const Config& base, const std::vector<std::pair<std::string, quadsim::io::InitialStateConfig>>& flights,
                       const std::vector<Setting>& settings, int repeats, int update_repeats, bool trace) {
  using Type = quadsim::io::ControllerConfig::Type;
  const std::vector<ControllerCase> cases = {{"kang", controller_config(base, Type::Kang)},
                                             {"lee", controller_config(base, Type::Lee)},
                                             {"px4", controller_config(base, Type::Px4)},
                                             {"px4_no_vel_i", px4_without_velocity_integrators(base)}};
  const std::size_t nc = cases.size();
  const double T = 1.0 / base.controller.rate_hz;
  json described = json::object();
  for (const auto& c : cases) described[c.name] = quadsim::io::to_json(c.config)["controller"];

  // Per-flight cost: the controllers timed in rotation (A B C D, B C D A, ...) flight by flight.
  json flight_rows = json::array();
  std::map<std::string, std::vector<double>> total_us;  // per setting: sum over flights, per controller
  for (const auto& [fname, x0] : flights) {
    json per_setting = json::array();
    for (const auto& s : settings) {
      std::vector<std::unique_ptr<Simulator>> sims;
      std::vector<quadsim::verify::CheckedFlight> res(nc);
      std::vector<std::vector<double>> us(nc);
      for (std::size_t c = 0; c < nc; ++c) {
        sims.push_back(std::make_unique<Simulator>(make_model(cases[c].config, s.integrator)));
        res[c] = sims[c]->fly(x0);  // warm-up
      }
      for (int r = 0; r < std::max(repeats, 3); ++r)
        for (std::size_t j = 0; j < nc; ++j) {
          const std::size_t c = (static_cast<std::size_t>(r) + j) % nc;
          const double c0 = thread_cpu_s();
          res[c] = sims[c]->fly(x0);
          us[c].push_back(1e6 * (thread_cpu_s() - c0));
        }
      json per = json::object();
      auto& tot = total_us[s.name];
      tot.resize(nc, 0.0);
      for (std::size_t c = 0; c < nc; ++c) {
        const double m = median(us[c]);
        tot[c] += m;
        const auto& st = res[c].integrator;
        per[cases[c].name] = {{"status", quadsim::sim::to_string(res[c].status)},
                              {"cpu_us_per_flight", m},
                              {"cpu_us_per_flight_min", *std::min_element(us[c].begin(), us[c].end())},
                              {"samples", res[c].samples},
                              {"steps_per_flight", st.steps},
                              {"rhs_evals_per_flight", st.rhs_evals},
                              {"error_test_fails_per_flight", st.error_test_fails},
                              {"cpu_ns_per_step", 1e3 * m / std::max(1L, st.steps)}};
        if (!res[c].message.empty()) per[cases[c].name]["message"] = res[c].message;
      }
      const double k = per["kang"]["cpu_us_per_flight"].get<double>();
      per_setting.push_back({{"integrator", s.name},
                             {"per_controller", per},
                             {"cost_ratio_lee_to_kang", per["lee"]["cpu_us_per_flight"].get<double>() / k},
                             {"cost_ratio_px4_to_kang", per["px4"]["cpu_us_per_flight"].get<double>() / k},
                             {"cost_ratio_px4_no_vel_i_to_kang", per["px4_no_vel_i"]["cpu_us_per_flight"].get<double>() / k}});
    }
    flight_rows.push_back({{"name", fname}, {"initial_state", state_json(x0)}, {"settings", per_setting}});
  }
  json totals = json::array();
  for (const auto& s : settings) {
    const auto& tot = total_us[s.name];
    totals.push_back({{"integrator", s.name},
                      {"cpu_us_all_flights", {{"kang", tot[0]}, {"lee", tot[1]}, {"px4", tot[2]}, {"px4_no_vel_i", tot[3]}}},
                      {"cost_ratio_lee_to_kang", tot[1] / tot[0]},
                      {"cost_ratio_px4_to_kang", tot[2] / tot[0]},
                      {"cost_ratio_px4_no_vel_i_to_kang", tot[3] / tot[0]}});
  }

  // The controller's own cost: each controller's recorded closed-loop states (its flight on the first
  // setting, every sample) replayed through its update() in a tight loop, the three (and Kang with the
  // flight's monitor, which a Kang flight also runs per sample) in rotation. No integrator in the loop.
  json update_rows = json::array();
  const std::vector<std::string> replay_names = {"kang", "lee", "px4", "kang_with_monitor"};
  for (const auto& [fname, x0] : flights) {
    std::vector<std::shared_ptr<const FlightModel>> models;
    std::vector<std::vector<quadsim::model::StateVector>> xs;
    for (std::size_t c = 0; c < 3; ++c) {  // kang, lee, px4 (the diagnostic's update() is PX4's)
      models.push_back(make_model(cases[c].config, settings.front().integrator));
      TrajectoryLog log;
      Simulator(models.back()).fly(x0, &log);
      xs.push_back(recorded_states(log));
    }
    xs.push_back(xs[0]);
    const auto once = [&](std::size_t i, quadsim::bench::AllocCounts& a) {
      const auto& v = models[i == 3 ? 0 : i]->flight().controller();
      switch (i) {
        case 0: return replay_once(std::get<quadsim::control::KangController>(v), xs[0], T, nullptr, a);
        case 1: return replay_once(std::get<quadsim::control::LeeController>(v), xs[1], T, nullptr, a);
        case 2: return replay_once(std::get<quadsim::control::Px4Controller>(v), xs[2], T, nullptr, a);
        default: return replay_once(std::get<quadsim::control::KangController>(v), xs[3], T, models[0]->monitor_setup(), a);
      }
    };
    const std::size_t nr = replay_names.size();
    std::vector<std::vector<double>> ns(nr);
    std::vector<quadsim::bench::AllocCounts> allocs(nr);
    for (std::size_t i = 0; i < nr; ++i) once(i, allocs[i]);  // warm-up (its allocations are not counted)
    allocs.assign(nr, quadsim::bench::AllocCounts{});
    for (int r = 0; r < std::max(update_repeats, 3); ++r)
      for (std::size_t j = 0; j < nr; ++j) {
        const std::size_t i = (static_cast<std::size_t>(r) + j) % nr;
        quadsim::bench::AllocCounts a;
        ns[i].push_back(1e9 * once(i, a) / static_cast<double>(xs[i].size()));
        allocs[i].operator_new = std::max(allocs[i].operator_new, a.operator_new);
        allocs[i].malloc = std::max(allocs[i].malloc, a.malloc);
      }
    json per = json::object();
    for (std::size_t i = 0; i < nr; ++i) {
      const double m = median(ns[i]);
      per[replay_names[i]] = {{"updates_per_replay", xs[i].size()},
                              {"cpu_ns_per_update", m},
                              {"cpu_ns_per_update_min", *std::min_element(ns[i].begin(), ns[i].end())},
                              {"cpu_us_per_flight_in_update", 1e-3 * m * static_cast<double>(xs[i].size())},
                              {"operator_new_per_replay", allocs[i].operator_new},
                              {"malloc_per_replay", allocs[i].malloc}};
    }
    update_rows.push_back({{"flight", fname}, {"per_controller", per}});
  }

  // Allocations per sample inside Simulator::fly, per controller and setting (bench_smoke asserts 0).
  json alloc_rows = json::array();
  std::vector<std::size_t> alloc_flights = {0};
  if (flights.size() > 1) alloc_flights.push_back(1);
  for (const std::size_t f : alloc_flights)
    for (const auto& c : cases)
      for (const auto& s : settings) {
        json a = bench_allocations(c.config, s, flights[f].second, trace);
        a["controller"] = c.name;
        a["flight"] = flights[f].first;
        alloc_rows.push_back(a);
      }
  return {{"config", base.source},
          {"controllers", described},
          {"timing", "thread CPU time; the controllers flown in rotation flight by flight (A B C D, B C D A, ...), "
                     "median over repeats; px4_no_vel_i is a diagnostic (PX4 with MPC_XY_VEL_I_ACC = MPC_Z_VEL_I_ACC = 0), "
                     "not a controller of the comparison"},
          {"update_timing", "each controller's own recorded closed-loop states (its flight on the first integrator) "
                            "replayed through update() in a tight loop, in rotation, median over repeats"},
          {"flights", flight_rows},
          {"totals", totals},
          {"update_cost", update_rows},
          {"allocations", alloc_rows}};
}

std::string sundials_library() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&CVode), &info) && info.dli_fname) return info.dli_fname;
  return "unknown";
}

double loadavg_1min() {
  std::ifstream f("/proc/loadavg");
  double l = -1;
  f >> l;
  return l;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"quadsim_bench: integrator cost/accuracy, Monte-Carlo throughput and allocations (JSON on stdout)"};
  bool quick = false, trace_alloc = false;
  int repeats = 7;
  std::size_t mc_flights = 200;
  std::uint64_t seed = 1;
  std::size_t accuracy_flights = 12;
  std::string filter, sections = "flights,accuracy,montecarlo,allocations,rotor_lag,controllers";
  std::size_t controller_random_flights = 3;
  int update_repeats = 0;
  std::string config_path = std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json";
  app.add_flag("--quick", quick, "few repeats and a small batch (CI smoke test)");
  app.add_option("--repeats", repeats, "timed flights per setting (median reported)")->check(CLI::PositiveNumber);
  app.add_option("--mc-flights", mc_flights, "runs of the default study in the CVODE throughput batch (5x as many with RK4)")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "sampler seed of the random-attitude flight (the Monte-Carlo section runs the default study)");
  app.add_option("--config", config_path, "flight configuration (its integrator section is overridden)");
  app.add_flag("--trace-alloc", trace_alloc, "print a backtrace of the first allocations inside a flight loop");
  app.add_option("--filter", filter, "only integrator settings whose name contains this text");
  app.add_option("--sections", sections,
                 "comma-separated subset of flights,accuracy,montecarlo,allocations,rotor_lag,controllers");
  app.add_option("--controller-random-flights", controller_random_flights,
                 "random-attitude starts (runs 0..N-1 of --seed) in the controllers section, besides the config's");
  app.add_option("--update-repeats", update_repeats,
                 "replays per controller in the controllers section's update() timing (default 5x --repeats)");
  app.add_option("--accuracy-flights", accuracy_flights,
                 "random-attitude flights (runs 0..N-1 of --seed) on which the defaults' accuracy is checked")
      ->check(CLI::PositiveNumber);
  std::vector<std::string> extra;
  app.add_option("--cvode", extra,
                 "extra tuning setting METHOD,RTOL,ATOL[,H0[,VECTOR[,ETA_ES[,NCC]]]] (METHOD adams|bdf, H0 in s or "
                 "'default' for the config's 1e-5*sqrt(rtol/1e-8), VECTOR fixed|serial, ETA_ES the early-step "
                 "growth limit, NCC the nonlinear convergence coefficient); repeatable");
  CLI11_PARSE(app, argc, argv);
  const auto want = [&](const char* section) { return sections.find(section) != std::string::npos; };
  if (quick) {
    repeats = std::min(repeats, 1);
    mc_flights = std::min<std::size_t>(mc_flights, 6);
    controller_random_flights = std::min<std::size_t>(controller_random_flights, 1);
  }

  try {
    const Config base = quadsim::io::load_config(config_path);
    const double T = 1.0 / base.controller.rate_hz;
    using M = CvodeSettings::Method;
    // The defaults come from the code (schema defaults, the embedded study), not from this file.
    const Setting general = default_setting();
    const Setting study = study_setting();
    const double gr = general.integrator.cvode.rtol, ga = general.integrator.cvode.atol;
    std::vector<Setting> settings = {general, study};
    // The grid: Adams and BDF at rtol 1e-6, 1e-8, 1e-10 (atol rtol/100), RK4 ×1, ×2, ×4.
    for (M m : {M::Adams, M::Bdf})
      for (double rtol : {1e-6, 1e-8, 1e-10}) settings.push_back(cvode(m, rtol, rtol / 100));
    for (int n : {1, 2, 4}) settings.push_back(rk4(n));

    // Tuning candidates: the early-step growth limit and the convergence coefficient (the study's
    // pair) on the grid; the balance of atol against rtol; and around the general default,
    // nvector_serial instead of the fixed-length ops (same results), CVODE's own h0 estimate at every
    // restart, other fixed initial steps (CVodeSetInitStep survives CVodeReInit) and a capped order.
    std::vector<Setting> tuning;
    if (!quick) {
      for (double rtol : {1e-6, 1e-8, 1e-10}) tuning.push_back(early_step_growth(cvode(M::Adams, rtol, rtol / 100), 4));
      tuning.push_back(early_step_growth(cvode(M::Bdf, 1e-8, 1e-10), 4));
      for (double rtol : {1e-8, 1e-10})
        tuning.push_back(convergence_coefficient(early_step_growth(cvode(M::Adams, rtol, rtol / 100), 4), 0.2));
      for (const auto& [r, a] : std::vector<std::pair<double, double>>{{1e-9, 1e-9}, {2e-9, 2e-9}, {3e-9, 3e-9},
                                                                       {1e-9, 3e-9}, {1e-8, 1e-9}, {1e-7, 1e-9}})
        tuning.push_back(cvode(M::Adams, r, a));
      tuning.push_back(convergence_coefficient(early_step_growth(cvode(M::Adams, 2e-9, 2e-9), 4), 0.2));
      tuning.push_back(serial_vector(cvode(M::Adams, gr, ga)));
      tuning.push_back(cvode(M::Adams, gr, ga, 0.0));
      tuning.push_back(serial_vector(cvode(M::Adams, gr, ga, 0.0)));
      for (double h0 : {1e-5, T / 64, T / 16}) tuning.push_back(cvode(M::Adams, gr, ga, h0));
      for (int q : {2, 3, 5}) tuning.push_back(cvode(M::Adams, gr, ga, kConfigH0, q));
      tuning.push_back(early_step_growth(cvode(M::Bdf, gr, ga), 4));
    }
    for (const std::string& e : extra) tuning.push_back(parse_setting(e));

    // The random-attitude flight: run 0 (of --seed) of a uniform-SO(3) sampler with a ±1 m position
    // box and 1 m/s, 1 rad/s velocity and body-rate balls (rates twice the default study's).
    quadsim::montecarlo::SamplerParams sp;
    sp.attitude = quadsim::montecarlo::AttitudeDistribution::UniformSO3;
    sp.position_min = Eigen::Vector3d::Constant(-1.0);
    sp.position_max = Eigen::Vector3d::Constant(1.0);
    sp.velocity_radius = 1.0;
    sp.body_rate_radius = 1.0;
    const auto x_random = to_initial_state(quadsim::montecarlo::sample_initial_condition(sp, seed, 0));

    json out;
    out["schema"] = "quadsim.bench/1";
    char ver[64] = {0};
    SUNDIALSGetVersion(ver, sizeof ver);
    out["machine"] = {{"hardware_threads", std::thread::hardware_concurrency()},
                      {"loadavg_1min_at_start", loadavg_1min()},
                      {"sundials_version", ver},
                      {"sundials_cvode_library", sundials_library()}};
    out["options"] = {{"quick", quick}, {"repeats", repeats}, {"timing", "thread CPU time, median over repeats"}};
    out["defaults"] = {{"general", general.name},
                       {"general_integrator", describe(general.integrator)},
                       {"study", study.name},
                       {"study_integrator", describe(study.integrator)}};

    const auto keep = [&](std::vector<Setting>& v) {
      v.erase(std::remove_if(v.begin(), v.end(), [&](const Setting& x) { return x.name.find(filter) == std::string::npos; }),
              v.end());
    };
    keep(settings);
    keep(tuning);

    json flights = json::array();
    if (want("flights") && !quick) {
      // Warm-up: the first setting measured in a fresh process ran ~30 % slow (clock ramp, page faults,
      // measured); fly the default for about a second of CPU before anything is timed.
      Simulator warm(make_model(base, general.integrator));
      for (const double c0 = thread_cpu_s(); thread_cpu_s() - c0 < 1.0;) warm.fly(base.initial_state);
    }
    if (want("flights")) {
      flights.push_back(bench_flight("tilt30_recovery", base, base.initial_state, settings, tuning, repeats));
      flights.push_back(bench_flight("random_attitude", base, x_random, settings, tuning, repeats));
    }
    out["flights"] = flights;

    if (want("accuracy")) {
      // The defaults against the previous ones (rtol 1e-8, atol rtol/100, with and without the
      // study's growth limit and convergence coefficient) and against looser balanced pairs.
      const auto study_like = [](Setting st) { return convergence_coefficient(early_step_growth(std::move(st), 4), 0.2); };
      std::vector<Setting> acc = {general,
                                  study,
                                  cvode(M::Adams, 1e-8, 1e-10),
                                  study_like(cvode(M::Adams, 1e-8, 1e-10)),
                                  cvode(M::Adams, 2e-9, 2e-9),
                                  study_like(cvode(M::Adams, 2e-9, 2e-9)),
                                  cvode(M::Adams, 3e-9, 3e-9),
                                  study_like(cvode(M::Adams, 3e-9, 3e-9))};
      keep(acc);
      out["accuracy"] = bench_accuracy(base, sp, seed, quick ? 1 : accuracy_flights, acc);
    }

    const std::vector<unsigned> threads = {1, 2};
    json mc = json::array();
    if (want("montecarlo")) {
      mc.push_back(bench_montecarlo(nullptr, mc_flights, threads));  // the study's own integrator (CVODE default)
      mc.push_back(bench_montecarlo({{"type", "rk4"}, {"substeps", 1}}, mc_flights * 5, threads));
    }
    out["montecarlo"] = {{"batches", mc}};

    json allocs = json::array();
    if (want("allocations"))
      for (const auto& s : {general, study, cvode(M::Bdf, gr, ga), rk4(1)})
        allocs.push_back(bench_allocations(base, s, x_random, trace_alloc));
    out["allocations"] = {{"malloc_interposed", quadsim::bench::malloc_counted()},
                          {"method", "(allocations of a full flight - those of a 1-sample flight) / sample difference"},
                          {"per_integrator", allocs}};
    if (want("rotor_lag")) {
      json lag_flights = json::array();
      // BDF twice: with the block LU that skips the rotor rows' zeros (the default) and with SUNDIALS'
      // dense LU (the same bits, src/sim/block_dense_solver.hpp), to measure what the block LU saves.
      Setting bdf_dense = cvode(M::Bdf, gr, ga);
      bdf_dense.name += "_dense_lu";
      bdf_dense.integrator.cvode.block_linear_solver = false;
      const std::vector<Setting> lag_settings = {general, study, cvode(M::Bdf, gr, ga), bdf_dense, rk4(1)};
      for (const auto& [name, x0] : {std::pair<const char*, quadsim::io::InitialStateConfig>{"tilt30_recovery", base.initial_state},
                                     std::pair<const char*, quadsim::io::InitialStateConfig>{"random_attitude", x_random}}) {
        json f = bench_rotor_lag(base, x0, lag_settings, repeats, trace_alloc);
        f["name"] = name;
        lag_flights.push_back(f);
      }
      out["rotor_lag"] = lag_flights;
    }
    if (want("controllers")) {
      std::vector<std::pair<std::string, quadsim::io::InitialStateConfig>> cf = {{"tilt30_recovery", base.initial_state}};
      for (std::size_t i = 0; i < controller_random_flights; ++i)
        cf.emplace_back("random_attitude_" + std::to_string(i),
                        to_initial_state(quadsim::montecarlo::sample_initial_condition(sp, seed, i)));
      if (!quick && !want("flights")) {
        // The warm-up of the flights section (clock ramp, page faults) when this section runs alone.
        Simulator warm(make_model(base, general.integrator));
        for (const double c0 = thread_cpu_s(); thread_cpu_s() - c0 < 1.0;) warm.fly(base.initial_state);
      }
      out["controllers"] = bench_controllers(base, cf, {study, rk4(1)}, repeats,
                                             update_repeats > 0 ? update_repeats : 5 * repeats, trace_alloc);
    }
    out["machine"]["loadavg_1min_at_end"] = loadavg_1min();
    std::cout << out.dump(2) << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "quadsim_bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
