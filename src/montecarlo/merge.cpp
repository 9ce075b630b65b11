// Merging shard reports of one study (quadsim merge): the runs of every shard into one report.
#include "quadsim/montecarlo/batch.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

namespace quadsim::montecarlo {

using nlohmann::json;

void check_mergeable(const std::vector<json>& shards) {
  if (shards.empty()) throw std::runtime_error("merge: no reports given");
  const json& first = shards.front();
  for (const json& s : shards) {
    if (s.value("schema", "") != "quadsim.montecarlo/2") throw std::runtime_error("merge: not a quadsim.montecarlo/2 report");
    // Seed and n first: they are part of the config too, and a seed mismatch is the common mistake.
    if (s.at("seed") != first.at("seed"))
      throw std::runtime_error("merge: reports have different seeds (" + s.at("seed").dump() + " vs " +
                               first.at("seed").dump() + ")");
    if (s.at("n") != first.at("n"))
      throw std::runtime_error("merge: reports have different run counts n (" + s.at("n").dump() + " vs " +
                               first.at("n").dump() + ")");
    if (s.at("config_hash") != first.at("config_hash"))
      throw std::runtime_error("merge: reports come from different configurations (config_hash " +
                               s.at("config_hash").get<std::string>() + " vs " + first.at("config_hash").get<std::string>() + ")");
    if (s.at("shard").at("count") != first.at("shard").at("count"))
      throw std::runtime_error("merge: reports were split into different shard counts");
  }
}

json merge_checked_reports(const std::vector<json>& shards, const verify::CheckedModel& model, const MonteCarloConfig& mc) {
  check_mergeable(shards);
  const json& first = shards.front();
  const json& resolved = first.at("config");
  const std::uint64_t m = first["shard"]["count"].get<std::uint64_t>();
  std::set<std::uint64_t> seen;
  std::vector<RunRecord> all(mc.n);
  bool complete = true;
  double wall = 0, cpu = 0;
  for (const json& s : shards) {
    const std::uint64_t k = s["shard"]["index"].get<std::uint64_t>();
    if (!seen.insert(k).second) throw std::runtime_error("merge: shard " + std::to_string(k) + " given twice");
    complete = complete && s.at("complete").get<bool>();
    for (RunRecord& r : records_from_report(s)) all.at(r.index) = r;
    if (s.contains("timing") && s["timing"].is_object()) {
      wall = std::max(wall, s["timing"].value("wall_s", 0.0));
      cpu += s["timing"].value("cpu_s", 0.0);
    }
  }
  json missing = json::array();
  for (std::uint64_t k = 1; k <= m; ++k)
    if (!seen.count(k)) missing.push_back(k);
  if (!missing.empty()) complete = false;  // missing shards: the merged report says so, and names them
  for (std::uint64_t i = 0; i < mc.n; ++i) all[i].index = i;
  json rep = build_report(model, resolved, mc, all, complete, 0, 1,
                          {{"wall_s", wall}, {"cpu_s", cpu}, {"merged_from", shards.size()}});
  if (!missing.empty()) rep["missing_shards"] = {{"of", m}, {"indices", missing}};
  // The study's notes (e.g. an ignored initial_state) are its config's, the same in every shard.
  if (shards.front().contains("notes")) rep["notes"] = shards.front()["notes"];
  return rep;
}

}  // namespace quadsim::montecarlo
