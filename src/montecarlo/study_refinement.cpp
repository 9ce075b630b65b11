// Rate refinement of a study's violations (study_refinement.hpp).
#include "quadsim/montecarlo/study_refinement.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "quadsim/montecarlo/thread_pool.hpp"

namespace quadsim::montecarlo {

std::vector<std::pair<std::uint64_t, int>> violations_to_refine(const std::vector<RunRecord>& records,
                                                                std::size_t max_runs) {
  std::vector<std::pair<std::uint64_t, int>> out;
  for (const RunRecord& r : records) {
    if (out.size() >= max_runs) break;
    if (!r.done || !r.fails_inside()) continue;
    for (int c = 0; c < r.claim_count; ++c)
      if ((r.theorem_mask >> c & 1u) && r.claim[c] == verify::Outcome::Fails &&
          r.claim_assumptions[c] == verify::Tristate::True) {
        out.emplace_back(r.index, c);
        break;
      }
  }
  return out;
}

std::vector<RefinedRun> refine_violations(const verify::CheckedModel& model, const sim::FlightSettings& flight,
                                          const verify::ChecksConfig& checks, const MonteCarloConfig& mc,
                                          const std::vector<RunRecord>& records, int levels, std::size_t max_runs,
                                          unsigned threads, const std::atomic<bool>* stop, bool& complete) {
  const auto todo = violations_to_refine(records, max_runs);
  std::vector<RefinedRun> out(todo.size());
  std::vector<char> done;
  parallel_for(
      todo.size(), threads,
      [&](std::size_t i, unsigned) {
        out[i].index = todo[i].first;
        out[i].claim = model.own_claim_name(todo[i].second);
        out[i].refinement = refine_rate(flight, checks, initial_state_of(mc, todo[i].first), out[i].claim, levels, 1, stop);
      },
      stop, {}, 1.0, &done);
  complete = true;
  std::vector<RefinedRun> kept;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (done[i] && out[i].refinement.complete) kept.push_back(std::move(out[i]));
    else complete = false;
  }
  return kept;
}

nlohmann::json refined_run_json(const RefinedRun& r) {
  return {{"index", r.index},
          {"claim", r.claim},
          {"kind", to_string(r.refinement.result.kind)},
          {"pattern", verdict_pattern(r.refinement.flights)},
          {"reason", r.refinement.result.reason}};
}

namespace {

std::string hz(double rate) {
  char b[32];
  std::snprintf(b, sizeof b, "%g Hz", rate);
  return b;
}

std::string reading_text(const std::string& reading, std::uint64_t violations, std::size_t refined, std::size_t sampled,
                         std::size_t persists, double base, double top) {
  const std::string n = std::to_string(violations), at = " at " + hz(base);
  if (reading == "holds")
    return "every one of the " + n + " runs inside that fails a claim" + at + " holds by " + hz(top) +
           ": effects of the hold (sampled_data), no counterexample to the continuous-time Theorem 2 among them";
  if (reading == "fails")
    return std::to_string(persists) + " of the " + std::to_string(refined) + " refined violations" + at +
           " persist up to " + hz(top) + ": candidate counterexamples to the continuous-time claim";
  return std::to_string(refined) + " of the " + n + " violations" + at + " refined (the first by index): " +
         std::to_string(sampled) + " sampled_data, the rest inconclusive; no persisting violation";
}

}  // namespace

nlohmann::json refinement_section(nlohmann::json runs, std::uint64_t violations, int levels, std::size_t max_runs,
                                  double base_rate_hz, bool complete) {
  std::vector<nlohmann::json> list(runs.begin(), runs.end());
  std::sort(list.begin(), list.end(), [](const auto& a, const auto& b) { return a["index"] < b["index"]; });
  if (list.size() > max_runs) list.resize(max_runs);
  std::size_t sampled = 0, persists = 0, inconclusive = 0;
  for (const auto& r : list) {
    const std::string k = r["kind"];
    sampled += k == "sampled_data";
    persists += k == "persists";
    inconclusive += k == "inconclusive";
  }
  const std::string reading = persists > 0                                                    ? "fails"
                              : complete && sampled == list.size() && list.size() == violations ? "holds"
                                                                                                : "inconclusive";
  nlohmann::json rates = nlohmann::json::array();
  for (int k = 0; k <= levels; ++k) rates.push_back(std::ldexp(base_rate_hz, k));
  const double top = std::ldexp(base_rate_hz, levels);
  return {{"levels", levels},
          {"max_runs", max_runs},
          {"rates_hz", rates},
          {"violations_inside", violations},
          {"refined", list.size()},
          {"counts", {{"sampled_data", sampled}, {"persists", persists}, {"inconclusive", inconclusive}}},
          {"continuous_time", reading},
          {"text", reading_text(reading, violations, list.size(), sampled, persists, base_rate_hz, top)},
          {"complete", complete},
          {"runs", list},
          {"definition",
           "each run inside the assumptions that fails a claim of the theorem's statement (the first max_runs by "
           "index) flown again from its start at controller.rate_hz x 2^k, k = 0..levels, everything else unchanged, "
           "for the first claim it fails: sampled_data = the violation vanishes as the period shrinks (the hold's "
           "effect), persists = it does not (a candidate counterexample of the continuous-time claim), inconclusive "
           "= anything else (docs/verdicts.md)"}};
}

void add_rate_refinement(nlohmann::json& rep, const verify::CheckedModel& model, const sim::FlightSettings& flight,
                         const verify::ChecksConfig& checks, const MonteCarloConfig& mc,
                         const std::vector<RunRecord>& records, int levels, std::size_t max_runs, unsigned threads,
                         const std::atomic<bool>* stop,
                         const std::function<void(std::size_t, std::uint64_t, int)>& on_start) {
  const std::uint64_t violations = rep["verdict"].value("runs_inside_with_a_failed_claim", std::uint64_t{0});
  if (levels == 0 || violations == 0) return;
  const double base = flight.controller.rate_hz;
  if (std::string(model.claim_set_name()) != "kang") {
    rep["rate_refinement"] = {{"skipped", "rate refinement flies the kang claim set only"}};
    return;
  }
  while (levels > 0 && std::ldexp(base, levels) > sim::kMaxControllerRateHz) --levels;
  if (levels == 0) {
    rep["rate_refinement"] = {{"skipped", "controller.rate_hz x 2 is above the highest controller rate"}};
    return;
  }
  if (on_start) on_start(max_runs, violations, levels);
  bool complete = true;
  const auto refined = refine_violations(model, flight, checks, mc, records, levels, max_runs, threads, stop, complete);
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& r : refined) runs.push_back(refined_run_json(r));
  rep["rate_refinement"] = refinement_section(runs, violations, levels, max_runs, base, complete);
  rep["verdict"]["rate_refinement"] = rep["rate_refinement"]["text"];
}

void merge_rate_refinements(nlohmann::json& merged, const std::vector<nlohmann::json>& shards) {
  nlohmann::json runs = nlohmann::json::array();
  const nlohmann::json* first = nullptr;
  bool complete = merged.value("complete", false);
  for (const auto& s : shards) {
    if (!s.contains("rate_refinement")) continue;
    const nlohmann::json& r = s["rate_refinement"];
    if (r.contains("skipped")) {
      merged["rate_refinement"] = r;
      return;
    }
    if (!first) first = &r;
    complete = complete && r.value("complete", false);
    for (const auto& run : r["runs"]) runs.push_back(run);
  }
  if (!first) return;
  const std::uint64_t violations = merged["verdict"].value("runs_inside_with_a_failed_claim", std::uint64_t{0});
  merged["rate_refinement"] = refinement_section(runs, violations, (*first)["levels"].get<int>(),
                                                 (*first)["max_runs"].get<std::size_t>(),
                                                 (*first)["rates_hz"][0].get<double>(), complete);
  merged["verdict"]["rate_refinement"] = merged["rate_refinement"]["text"];
}

}  // namespace quadsim::montecarlo
