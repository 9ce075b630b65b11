// The relative-error quantile sketch (quantile_sketch.hpp).
#include "quadsim/montecarlo/quantile_sketch.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace quadsim::montecarlo {

QuantileSketch::QuantileSketch(double relative_accuracy)
    : alpha_(relative_accuracy),
      gamma_((1.0 + relative_accuracy) / (1.0 - relative_accuracy)),
      log_gamma_(std::log(gamma_)),
      min_(std::numeric_limits<double>::infinity()),
      max_(-std::numeric_limits<double>::infinity()) {
  if (!(relative_accuracy > 0.0 && relative_accuracy < 1.0))
    throw std::invalid_argument("QuantileSketch: relative accuracy must be in (0, 1)");
}

int QuantileSketch::bucket(double magnitude) const {
  return static_cast<int>(std::ceil(std::log(magnitude) / log_gamma_));
}

double QuantileSketch::representative(int k) const { return 2.0 * std::exp(k * log_gamma_) / (gamma_ + 1.0); }

void QuantileSketch::add(double x) {
  if (!std::isfinite(x)) {
    ++nonfinite_;
    return;
  }
  ++count_;
  min_ = std::min(min_, x);
  max_ = std::max(max_, x);
  if (x >= std::numeric_limits<double>::min()) ++positive_[bucket(x)];
  else if (x <= -std::numeric_limits<double>::min()) ++negative_[bucket(-x)];
  else ++zero_;  // 0 and the subnormals (header comment)
}

void QuantileSketch::merge(const QuantileSketch& o) {
  if (o.alpha_ != alpha_) throw std::invalid_argument("QuantileSketch::merge: different relative accuracies");
  for (const auto& [k, c] : o.positive_) positive_[k] += c;
  for (const auto& [k, c] : o.negative_) negative_[k] += c;
  zero_ += o.zero_;
  count_ += o.count_;
  nonfinite_ += o.nonfinite_;
  min_ = std::min(min_, o.min_);
  max_ = std::max(max_, o.max_);
}

double QuantileSketch::quantile(double q) const {
  if (count_ == 0 || !(q >= 0.0 && q <= 1.0)) return std::nan("");
  if (q == 0.0) return min_;
  if (q == 1.0) return max_;
  const auto rank = static_cast<std::uint64_t>(std::floor(q * static_cast<double>(count_ - 1)));
  std::uint64_t seen = 0;
  double x = max_;
  bool found = false;
  // Ascending order: the negatives from the largest magnitude down, then 0, then the positives up.
  for (auto it = negative_.rbegin(); it != negative_.rend() && !found; ++it)
    if ((seen += it->second) > rank) x = -representative(it->first), found = true;
  if (!found && (seen += zero_) > rank) x = 0.0, found = true;
  for (auto it = positive_.begin(); it != positive_.end() && !found; ++it)
    if ((seen += it->second) > rank) x = representative(it->first), found = true;
  return std::clamp(x, min_, max_);  // only ever closer to x_(rank), which lies in [min, max]
}

namespace {
nlohmann::json store_json(const std::map<int, std::uint64_t>& s) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& [k, c] : s) a.push_back({k, c});
  return a;
}
}  // namespace

nlohmann::json QuantileSketch::to_json() const {
  return {{"alpha", alpha_},
          {"count", count_},
          {"nonfinite", nonfinite_},
          {"min", count_ ? nlohmann::json(min_) : nlohmann::json()},
          {"max", count_ ? nlohmann::json(max_) : nlohmann::json()},
          {"zero", zero_},
          {"positive", store_json(positive_)},
          {"negative", store_json(negative_)}};
}

QuantileSketch QuantileSketch::from_json(const nlohmann::json& j) {
  try {
    QuantileSketch s(j.at("alpha").get<double>());
    s.count_ = j.at("count").get<std::uint64_t>();
    s.nonfinite_ = j.at("nonfinite").get<std::uint64_t>();
    s.zero_ = j.at("zero").get<std::uint64_t>();
    if (s.count_) {
      s.min_ = j.at("min").get<double>();
      s.max_ = j.at("max").get<double>();
    }
    std::uint64_t total = s.zero_;
    for (const char* sign : {"positive", "negative"})
      for (const auto& e : j.at(sign)) {
        const std::uint64_t c = e.at(1).get<std::uint64_t>();
        (sign[0] == 'p' ? s.positive_ : s.negative_)[e.at(0).get<int>()] += c;
        total += c;
      }
    if (total != s.count_) throw std::invalid_argument("the buckets' counts do not add up to count");
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("QuantileSketch::from_json: ") + e.what());
  }
}

bool QuantileSketch::operator==(const QuantileSketch& o) const { return to_json() == o.to_json(); }

}  // namespace quadsim::montecarlo
