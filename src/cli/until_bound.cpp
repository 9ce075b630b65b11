// `quadsim montecarlo --until-bound P` (until_bound.hpp): the fixed doubling schedule of looks and the
// alpha-spending sequence of one-sided Clopper-Pearson bounds (verify::sequential_upper, spent_alpha).
#include "until_bound.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "quadsim/io/json_reader.hpp"
#include "quadsim/verify/statistics.hpp"

namespace quadsim::cli {
namespace {

/// --until-bound's schedule: look j (1-based) is taken after min(kFirstBlock·2^(j−1), cap) runs. Fixed
/// in advance (it depends on nothing flown), so each look's count is Binomial(n_j, p) and the
/// alpha-spending bounds of verify::sequential_upper hold at every look at once; doubling keeps the
/// number of looks, and so the error spent per look, logarithmic in the runs (27 looks for 10^8).
constexpr std::uint64_t kFirstBlock = 100;
std::uint64_t look_runs(std::uint64_t look, std::uint64_t cap) {
  std::uint64_t n = kFirstBlock;
  for (std::uint64_t j = 1; j < look && n < cap; ++j) n *= 2;
  return std::min(n, cap);
}

}  // namespace

double probability_option(const std::string& option, const std::string& text) {
  const char* b = text.c_str();
  char* e = nullptr;
  errno = 0;
  const double x = std::strtod(b, &e);
  const bool digits_only_start = !text.empty() && (std::isdigit(static_cast<unsigned char>(text[0])) || text[0] == '.');
  if (!digits_only_start || e != b + text.size() || errno != 0 || !std::isfinite(x) || !(x > 0.0 && x < 1.0))
    throw io::ConfigError(option, "must be a number strictly between 0 and 1, e.g. 1e-3 or 0.95 (got \"" + text + "\")");
  return x;
}

UntilBound stored_until_bound(const nlohmann::json& until, const std::string& source) {
  const auto bad = [&](const std::string& why) {
    return io::ConfigError("--resume", source + ": its until_bound section " + why);
  };
  if (!until.is_object()) throw bad("is not an object");
  const auto number = [&](const char* key) {
    const auto it = until.find(key);
    if (it == until.end() || !it->is_number()) throw bad(std::string("has no number \"") + key + "\"");
    return it->get<double>();
  };
  const double target = number("target"), confidence = number("confidence");
  if (!(target > 0.0 && target < 1.0)) throw bad("has a target outside (0, 1)");
  if (!(confidence > 0.0 && confidence < 1.0)) throw bad("has a confidence outside (0, 1)");
  const auto cap = until.find("cap");
  if (cap == until.end() || !cap->is_number_unsigned() || cap->get<std::uint64_t>() == 0)
    throw bad("has no positive integer \"cap\"");
  if (until.value("first_block", kFirstBlock) != kFirstBlock)
    throw bad("was flown on another schedule (first_block " + until["first_block"].dump() + ")");
  return UntilBound{target, confidence, cap->get<std::uint64_t>()};
}

montecarlo::BatchResult run_until_bound(const std::shared_ptr<const verify::CheckedModel>& model, montecarlo::MonteCarloConfig& mc,
                                        montecarlo::BatchOptions opt, const UntilBound& bound, nlohmann::json& until) {
  montecarlo::BatchResult b;
  // Blocks of runs 0..n_j−1 in index order: each look extends the records of the previous ones (run_batch
  // flies only the indices it lacks), so the result depends only on config, seed, P, C and the cap. A
  // resumed study's runs (opt.prior) may reach past the early looks: they are kept until a look uses them.
  std::vector<montecarlo::RunRecord> flown_so_far = opt.prior ? *opt.prior : std::vector<montecarlo::RunRecord>{};
  nlohmann::json looks = nlohmann::json::array();
  std::string stopped;
  double upper = 1.0, wall = 0, cpu = 0;
  std::uint64_t k = 0, n_in = 0, look = 0;
  for (look = 1;; ++look) {
    montecarlo::MonteCarloConfig block = mc;
    block.n = look_runs(look, bound.cap);
    opt.prior = &flown_so_far;
    b = montecarlo::run_batch(model, block, opt);
    wall += b.wall_s;
    cpu += b.cpu_s;
    std::vector<montecarlo::RunRecord> known = b.records;
    for (const auto& r : flown_so_far)
      if (r.done && r.index >= block.n) known.push_back(r);
    flown_so_far = std::move(known);
    mc.n = block.n;
    if (!b.complete) {
      stopped = "interrupted";
      break;
    }
    k = n_in = 0;
    for (const auto& r : b.records) {
      n_in += r.inside();
      k += r.inside() && r.theorem2_fails();
    }
    upper = verify::sequential_upper(k, n_in, look, bound.confidence);
    looks.push_back({{"look", look},
                     {"runs", block.n},
                     {"inside", n_in},
                     {"failed_inside", k},
                     {"alpha_spent", verify::spent_alpha(look, bound.confidence)},
                     {"upper", upper},
                     {"below_target", upper < bound.target}});
    if (k > 0) stopped = "failure";
    else if (upper < bound.target) stopped = "bound";
    else if (block.n >= bound.cap) stopped = "cap";
    if (!stopped.empty()) break;
  }
  b.wall_s = wall;
  b.cpu_s = cpu;
  const std::uint64_t reported_look = stopped == "interrupted" ? look - 1 : look;
  until = {{"target", bound.target},
           {"confidence", bound.confidence},
           {"cap", bound.cap},
           {"first_block", kFirstBlock},
           {"schedule", "look j after min(" + std::to_string(kFirstBlock) + " * 2^(j-1), cap) runs, indices 0..n_j-1 in order"},
           {"rule", "alpha-spending sequence of one-sided Clopper-Pearson bounds: look j bounds the probability that a "
                    "run inside the assumptions fails a Theorem 2 claim at level 1 - alpha_j, alpha_j = alpha * 6 / "
                    "(pi^2 j^2), alpha = 1 - confidence; sum_j alpha_j = alpha, so by the union bound every look's "
                    "bound holds at once with probability >= confidence, and the bound at the look where the study "
                    "stops is valid whatever the stopping rule"},
           {"stop_when", "the bound is below target, a run inside fails a claim, or the cap is reached"},
           {"looks", looks},
           {"stopped", stopped},
           {"stopped_at_look", reported_look},
           {"bound_reached", stopped == "bound"},
           {"upper", reported_look ? nlohmann::json(upper) : nlohmann::json(nullptr)}};
  if (reported_look)
    until["text"] = verify::bound_text("failure probability inside the assumptions", k, n_in, upper, bound.confidence,
                                       "sequential bound, look " + std::to_string(reported_look) + ", --until-bound");
  return b;
}

void add_until_bound(nlohmann::json& rep, const nlohmann::json& until, double confidence) {
  rep["until_bound"] = until;
  // The verdict's bound in words is the sequential one: the fixed-n upper_95 beside it assumes n was
  // fixed in advance, which a study that stopped on its own results did not do.
  if (until.contains("text")) {
    auto& fp = rep["verdict"]["failure_probability_inside"];
    fp["upper"] = until["upper"];
    fp["confidence"] = confidence;
    fp["rule"] = "until-bound alpha-spending (until_bound.rule)";
    fp["text"] = until["text"];
  }
}

}  // namespace quadsim::cli
