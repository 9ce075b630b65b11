// The comparison study (compare.hpp).
#include "quadsim/montecarlo/compare.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "quadsim/util/json.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"
#include "quadsim/verify/lee_conditions.hpp"
#include "quadsim/verify/statistics.hpp"

namespace quadsim::montecarlo {

using nlohmann::json;

namespace {

/// Rotors whose commanded Ω_i² = (M⁻¹[τ; f])_i is ≤ 0: those a saturated actuator clips to zero.
int clipped_rotors(const model::Mixer& mixer, const Eigen::Vector3d& tau_B, double f_t) {
  return static_cast<int>((mixer.rotor_speed_sq(tau_B, f_t).array() <= 0.0).count());
}

/// Lee's Proposition 1 at the start of a flight (verify/lee_conditions.hpp): the errors of the law at
/// t = 0, the conditions, and the ideal actuator the theory assumes.
void judge_lee_start(const sim::FlightModel& m, const sim::InitialStateConfig& x0, CompareRecord& rec) {
  const auto* lee = std::get_if<control::LeeController>(&m.controller());
  if (!lee) return;
  model::StateVector x = model::make_state(x0.position_W, x0.velocity_W, x0.attitude_WB, x0.body_rate_B);
  model::normalize_attitude(x);
  control::LeeTerms terms;
  if (!lee->law(0.0, x, lee->initial_state(x, 0.0), terms)) return;  // b3_d undefined at t = 0: unknown
  verify::LeeInitialErrors e;
  e.e_x = terms.e_x_W.norm();
  e.e_v = terms.e_v_W.norm();
  e.Psi = terms.Psi;
  e.e_Omega = terms.e_Omega_B.norm();
  verify::LeeConditionOptions opt;
  opt.B = lee->vehicle().mass * lee->vehicle().gravity;
  const verify::LeeConditions c = verify::lee_conditions(lee->params(), lee->vehicle(), e, opt);
  rec.lee_psi0 = e.Psi;
  rec.lee_f0 = terms.f;
  rec.lee_rotors_clipped0 = clipped_rotors(lee->mixer(), terms.M_B, terms.f);
  rec.lee_rotors_clipped0_without_yaw =
      clipped_rotors(lee->mixer(), Eigen::Vector3d(terms.M_B.x(), terms.M_B.y(), 0.0), terms.f);
  rec.lee_prop1 = c.prop1 && lee->params().actuator == control::Actuator::Ideal ? verify::Tristate::True
                                                                                 : verify::Tristate::False;
}

}  // namespace

CompareResult run_compare(const std::vector<CompareEntry>& entries, const CompareSettings& settings, unsigned threads,
                          bool progress, const std::atomic<bool>* stop) {
  const std::size_t C = entries.size(), n = settings.sampling.n;
  CompareResult res;
  res.records.assign(C, std::vector<CompareRecord>(n));
  res.threads = threads ? threads : default_thread_count();
  res.threads = static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(res.threads, C * n)));
  // One simulator per (worker, configuration), built by its worker (see run_batch on false sharing).
  std::vector<std::vector<std::unique_ptr<sim::Simulator>>> sims(res.threads);
  for (auto& s : sims) s.resize(C);
  std::function<void(const BatchProgress&)> report_progress;
  if (progress)
    report_progress = [](const BatchProgress& p) {
      std::fprintf(stderr, "\r[compare] %zu/%zu flights  %.1f s   %s", p.done, p.total, p.elapsed_s,
                   p.done == p.total ? "\n" : "");
      std::fflush(stderr);
    };
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<char> completed;
  // Index j = i C + c: run i of every configuration is flown before run i + 1, so an interrupted study
  // has comparable prefixes.
  parallel_for(
      C * n, res.threads,
      [&](std::size_t j, unsigned worker) {
        const std::size_t i = j / C, c = j % C;
        auto& sim = sims[worker][c];
        if (!sim) sim = std::make_unique<sim::Simulator>(entries[c].model);
        const sim::FlightSettings& cfg = entries[c].model->config();
        verify::FlightMetricsObserver obs(cfg.reference, settings.criteria, cfg.vehicle.max_rotor_speed,
                                          1.0 / cfg.controller.rate_hz);
        if (entries[c].world) obs.set_tracking(entries[c].tracking.settling_time);
        std::optional<verify::LeeClaimsObserver> lee;
        if (entries[c].lee_monitor) lee.emplace(*entries[c].lee_monitor);
        const sim::FlightResult r =
            // Run i's world (wind, sensor noise, model error) is the same for every configuration: common
            // random numbers.
            lee ? sim->fly(initial_state_of(settings.sampling, i), nullptr, {&obs, &*lee}, i)
                : sim->fly(initial_state_of(settings.sampling, i), nullptr, {&obs}, i);
        CompareRecord& rec = res.records[c][i];
        if (lee) {  // its on_finish ran inside fly()
          for (int k = 0; k < verify::kLeeClaimCount; ++k) {
            rec.lee_outcome[k] = lee->result().claims[k].outcome;
            rec.lee_assumptions[k] = lee->result().assumptions[k];
          }
        }
        rec.status = sim::to_string(r.status);
        rec.metrics = obs.finish();
        rec.metrics.recovered = rec.metrics.recovered && r.status == sim::FlightStatus::Ok;
        if (!rec.metrics.recovered) rec.metrics.recovery_time = std::nan("");
        judge_lee_start(*entries[c].model, initial_state_of(settings.sampling, i), rec);
        rec.done = true;
      },
      stop, report_progress, 0.5, &completed);
  for (std::size_t j = 0; j < C * n; ++j)
    if (!completed[j]) {
      res.records[j % C][j / C] = CompareRecord{};
      res.complete = false;
    }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

namespace {

json finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

/// [lo, hi]: the exact two-sided 95 % Clopper–Pearson interval of the recovery probability behind k of n
/// runs (verify/statistics.hpp); null when n = 0, like the fraction.
json recovered_interval_95(std::size_t k, std::size_t n) {
  if (!n) return json(nullptr);
  const verify::Interval i = verify::clopper_pearson(k, n, 0.95);
  return json::array({i.lo, i.hi});
}

/// The generic claim tracking_error_bounded over a configuration's runs: after the settling time every
/// ‖x − x_r‖ ≤ position and ‖v − v_r‖ ≤ velocity, in flights that ended ok (verify/generic_claims.hpp's rule:
/// a divergence fails it, a solver failure or a flight shorter than the settling time is not judged).
json tracking_json(const std::vector<CompareRecord>& recs, const verify::TrackingThresholds& k) {
  std::size_t holds = 0, judged = 0;
  std::vector<double> max_v, rms_v, max_x, rms_x;
  json t_v = json::array(), t_x = json::array(), t_verdict = json::array();
  for (const CompareRecord& r : recs) {
    if (!r.done) continue;
    const verify::FlightMetrics& m = r.metrics;
    const bool ok = r.status == "ok";
    const char* verdict = "not_judged";
    if (r.status != "solver_failure" && (!ok || m.tracking_samples > 0)) {
      ++judged;
      const bool in = ok && m.max_position_error <= k.position && m.max_velocity_error <= k.velocity;
      holds += in;
      verdict = in ? "holds" : "fails";
    }
    t_verdict.push_back(verdict);
    t_v.push_back(finite(m.max_velocity_error));
    t_x.push_back(finite(m.max_position_error));
    if (ok && m.tracking_samples > 0) {
      max_v.push_back(m.max_velocity_error);
      rms_v.push_back(m.rms_velocity_error);
      max_x.push_back(m.max_position_error);
      rms_x.push_back(m.rms_position_error);
    }
  }
  return {{"settling_time", k.settling_time}, {"position", k.position}, {"velocity", k.velocity},
          {"holds", holds}, {"judged", judged},
          {"fraction", judged ? json(double(holds) / judged) : json(nullptr)},
          {"interval_95", recovered_interval_95(holds, judged)},
          {"distributions", {{"max_velocity_error", distribution(max_v)}, {"rms_velocity_error", distribution(rms_v)},
                             {"max_position_error", distribution(max_x)}, {"rms_position_error", distribution(rms_x)}}},
          {"runs", {{"verdict", t_verdict}, {"max_velocity_error", t_v}, {"max_position_error", t_x}}}};
}

}  // namespace

json compare_report(const std::vector<CompareEntry>& entries, const CompareSettings& s, const CompareResult& res) {
  json rep;
  rep["schema"] = "quadsim.compare/1";
  rep["complete"] = res.complete;
  rep["n"] = s.sampling.n;
  rep["seed"] = s.sampling.seed;
  rep["sampling"] = to_json(s.sampling);
  rep["criteria"] = {{"position", s.criteria.position},
                     {"velocity", s.criteria.velocity},
                     {"tilt_deg", s.criteria.tilt_deg},
                     {"body_rate", s.criteria.body_rate},
                     {"rule", "recovered: status ok and, at the last sample, |x - x_r|, |v - v_r|, the tilt and |w| "
                              "within these bounds; recovery_time: the first sample after which they hold to the end"}};
  rep["tilt_bins_deg"] = s.tilt_bins_deg;
  json list = json::array();
  for (std::size_t c = 0; c < entries.size(); ++c) {
    const auto& recs = res.records[c];
    const std::size_t bins = s.tilt_bins_deg.size() - 1;
    std::vector<std::size_t> in_bin(bins, 0), rec_bin(bins, 0);
    std::size_t done = 0, recovered = 0;
    json status = json::object();
    std::vector<double> ud, t_rec, alt, peak, at_limit, torque, impulse;
    json t_index = json::array(), t_tilt = json::array(), t_status = json::array(), t_recovered = json::array(),
         t_time = json::array(), t_ud = json::array(), t_alt = json::array(), t_peak = json::array(),
         t_limit = json::array(), t_torque = json::array(), t_f0 = json::array(), t_zero0 = json::array();
    for (std::size_t i = 0; i < recs.size(); ++i) {
      const CompareRecord& r = recs[i];
      if (!r.done) continue;
      ++done;
      const verify::FlightMetrics& m = r.metrics;
      status[r.status] = status.value(r.status, 0) + 1;
      recovered += m.recovered;
      for (std::size_t b = 0; b < bins; ++b)
        if (m.tilt0_deg >= s.tilt_bins_deg[b] && (m.tilt0_deg < s.tilt_bins_deg[b + 1] || b + 1 == bins)) {
          ++in_bin[b];
          rec_bin[b] += m.recovered;
          break;
        }
      ud.push_back(m.min_ud_norm);
      t_rec.push_back(m.recovery_time);
      alt.push_back(m.altitude_lost);
      peak.push_back(m.peak_rotor_speed);
      at_limit.push_back(m.time_at_rotor_limit);
      torque.push_back(m.torque_effort);
      impulse.push_back(m.thrust_impulse);
      t_index.push_back(i);
      t_tilt.push_back(m.tilt0_deg);
      t_status.push_back(r.status);
      t_recovered.push_back(m.recovered);
      t_time.push_back(finite(m.recovery_time));
      t_ud.push_back(finite(m.min_ud_norm));
      t_alt.push_back(m.altitude_lost);
      t_peak.push_back(m.peak_rotor_speed);
      t_limit.push_back(m.time_at_rotor_limit);
      t_torque.push_back(m.torque_effort);
      t_f0.push_back(finite(m.initial_thrust));
      t_zero0.push_back(m.initial_rotors_at_zero);
    }
    json by_tilt = json::array();
    for (std::size_t b = 0; b < bins; ++b)
      by_tilt.push_back({{"tilt_deg", {s.tilt_bins_deg[b], s.tilt_bins_deg[b + 1]}},
                         {"runs", in_bin[b]},
                         {"recovered", rec_bin[b]},
                         {"fraction", in_bin[b] ? json(double(rec_bin[b]) / in_bin[b]) : json(nullptr)},
                         {"interval_95", recovered_interval_95(rec_bin[b], in_bin[b])}});
    json e;
    e["name"] = entries[c].name;
    e["source"] = entries[c].source;
    e["controller"] = entries[c].resolved["controller"]["type"];
    e["finished"] = done;
    e["status"] = status;
    e["recovered"] = recovered;
    e["recovered_fraction"] = done ? json(double(recovered) / done) : json(nullptr);
    e["recovered_interval_95"] = recovered_interval_95(recovered, done);
    e["recovered_by_tilt"] = by_tilt;
    e["distributions"] = {{"min_ud_norm", distribution(ud)},
                          {"recovery_time", distribution(t_rec)},
                          {"altitude_lost", distribution(alt)},
                          {"peak_rotor_speed", distribution(peak)},
                          {"time_at_rotor_limit", distribution(at_limit)},
                          {"torque_effort", distribution(torque)},
                          {"thrust_impulse", distribution(impulse)}};
    // Lee's claim (Prop. 1): the flight recovers from every start inside its assumptions. Three-valued
    // like Kang's claims: a solver failure is not judged, and only the runs inside count for the verdict.
    if (e["controller"] == "lee") {
      std::size_t in = 0, holds_in = 0, fails_in = 0, nj_in = 0, out = 0, holds_out = 0, fails_out = 0, nj_out = 0;
      json t_inside = json::array(), t_psi = json::array(), t_f0 = json::array(), t_clip = json::array(),
           t_clip_no_yaw = json::array();
      for (const CompareRecord& r : recs) {
        if (!r.done) continue;
        const bool inside = r.lee_prop1 == verify::Tristate::True;
        const bool judged = r.status != "solver_failure";
        (inside ? in : out) += 1;
        if (!judged) (inside ? nj_in : nj_out) += 1;
        else if (r.metrics.recovered) (inside ? holds_in : holds_out) += 1;
        else (inside ? fails_in : fails_out) += 1;
        t_inside.push_back(verify::assumptions_name(r.lee_prop1));
        t_psi.push_back(r.lee_psi0);
        t_f0.push_back(finite(r.lee_f0));
        t_clip.push_back(r.lee_rotors_clipped0 < 0 ? json(nullptr) : json(r.lee_rotors_clipped0));
        t_clip_no_yaw.push_back(r.lee_rotors_clipped0_without_yaw < 0 ? json(nullptr)
                                                                      : json(r.lee_rotors_clipped0_without_yaw));
      }
      e["lee_claims"] = {
          {"claim", "almost-global attractiveness (Lee, Leok & McClamroch 2010, Prop. 1/3): a start with Psi(0) < 2 "
                    "and |e_Omega(0)|^2 < (2/lambda_M(J)) k_R (2 - Psi(0)) recovers; the theory assumes an ideal "
                    "actuator, so with a saturated one every run is outside"},
          {"inside", in}, {"holds_inside", holds_in}, {"fails_inside", fails_in}, {"not_judged_inside", nj_in},
          {"outside", out}, {"holds_outside", holds_out}, {"fails_outside", fails_out}, {"not_judged_outside", nj_out},
          {"status_inside", fails_in ? "fails" : holds_in ? "holds" : "inconclusive"}};
      e["lee_runs"] = {{"assumptions", t_inside},
                       {"psi0", t_psi},
                       {"f0", t_f0},
                       {"rotors_clipped0", t_clip},
                       {"rotors_clipped0_without_yaw", t_clip_no_yaw}};
    }
    // Lee's claims monitor (verify/lee_monitor.hpp): each proposition's claim per run, three-valued, and
    // its tally. Only the runs inside a claim's own proposition count for its status.
    if (entries[c].lee_monitor) {
      json per_claim = json::object(), per_run = json::object();
      for (int k = 0; k < verify::kLeeClaimCount; ++k) {
        std::size_t in = 0, holds_in = 0, fails_in = 0, nj_in = 0, out = 0, unknown = 0;
        json t_a = json::array(), t_v = json::array();
        for (const CompareRecord& r : recs) {
          if (!r.done) continue;
          const verify::Tristate a = r.lee_assumptions[k];
          const verify::Outcome o = r.lee_outcome[k];
          if (a == verify::Tristate::True) {
            ++in;
            (o == verify::Outcome::Holds ? holds_in : o == verify::Outcome::Fails ? fails_in : nj_in) += 1;
          } else {
            (a == verify::Tristate::False ? out : unknown) += 1;
          }
          t_a.push_back(verify::assumptions_name(a));
          t_v.push_back(verify::to_string(o));
        }
        per_claim[verify::kLeeClaimNames[k]] = {
            {"proposition", verify::kLeeClaimSource[k]}, {"inside", in},         {"holds_inside", holds_in},
            {"fails_inside", fails_in},                  {"not_judged_inside", nj_in}, {"outside", out},
            {"unknown", unknown},
            {"status_inside", fails_in ? "fails" : holds_in ? "holds" : "inconclusive"}};
        per_run[verify::kLeeClaimNames[k]] = {{"assumptions", t_a}, {"verdict", t_v}};
      }
      e["lee_monitor"] = {{"claims", per_claim},
                          {"runs", per_run},
                          {"note", "Lee's Propositions 1-3 judged along each flight (verify/lee_monitor.hpp; the "
                                   "run summary's lee_claims): a claim's status counts only the runs inside its own "
                                   "proposition's conditions. lee_claims above judges recovery under Prop. 1's "
                                   "attitude conditions alone, a weaker premise than Prop. 3 states"}};
    }
    e["runs"] = {{"index", t_index},          {"tilt0_deg", t_tilt},      {"status", t_status},
                 {"recovered", t_recovered},  {"recovery_time", t_time},  {"min_ud_norm", t_ud},
                 {"altitude_lost", t_alt},    {"peak_rotor_speed", t_peak}, {"time_at_rotor_limit", t_limit},
                 {"torque_effort", t_torque}, {"initial_thrust", t_f0},  {"initial_rotors_at_zero", t_zero0}};
    if (entries[c].world) e["tracking_error_bounded"] = tracking_json(recs, entries[c].tracking);
    e["config"] = entries[c].resolved;
    list.push_back(e);
  }
  rep["configurations"] = list;
  return rep;
}

}  // namespace quadsim::montecarlo
