// A mergeable quantile sketch with a relative-error guarantee, after DDSketch (Masson, Rim & Lee, VLDB
// 2019): a report's distributions without keeping every run.
//
// The mapping. With γ = (1 + α)/(1 − α), a value x > 0 goes to bucket k = ⌈log_γ x⌉, i.e. γ^(k−1) < x ≤ γ^k
// (x < 0 to bucket k of −x in a second store; 0 is counted apart, and so are the subnormals
// |x| < 2.2e-308, whose error is then absolute and below 2.2e-308: γ^k has no relative precision there). A bucket's representative
// x̂_k = 2γ^k/(γ + 1) is within α·x of every x in it: x̂_k/x ∈ [2/(γ + 1), 2γ/(γ + 1)] = [1 − α, 1 + α].
// (A value on a bucket edge that rounding puts one bucket up lands on that bucket's edge, where the
// error is exactly α: the bound still holds, up to the rounding of log.)
//
// Quantiles. quantile(q) returns x̂ of the bucket holding the element of rank r = ⌊q (n − 1)⌋ (0-based)
// of the sorted values, so |quantile(q) − x_(r)| ≤ α |x_(r)| for every q and every input of normal
// numbers (not only "on average"); min and max are kept exactly.
//
// Merging adds bucket counts: exact, commutative and associative, so any sharding of a study merges to
// the same sketch and the same bytes. Memory: one count per non-empty bucket; at most
// ln(max/min)/ln γ + 1 buckets per sign (≈ 2 100 for values in [1e-9, 1e9] at α = 1 %), whatever n.
// Non-finite values are counted (`nonfinite`) and left out of the quantiles.
//
// Written here (no Debian package provides DDSketch for C++): the mapping, the stores and the merge
// are ~100 lines, tested against exact quantiles and adversarial inputs (tests/montecarlo/test_quantile_sketch.cpp).
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>

namespace quadsim::montecarlo {

/// Values in, quantiles within relative accuracy α out (file comment); a value type, copied and merged freely.
class QuantileSketch {
 public:
  /// Precondition (std::invalid_argument otherwise): 0 < relative_accuracy < 1.
  explicit QuantileSketch(double relative_accuracy = 0.01);

  void add(double x);
  /// Adds other's counts. Precondition (std::invalid_argument): the same relative accuracy.
  void merge(const QuantileSketch& other);

  std::uint64_t count() const { return count_; }  ///< finite values added
  std::uint64_t nonfinite() const { return nonfinite_; }
  double relative_accuracy() const { return alpha_; }
  double min() const { return min_; }  ///< exact; +inf when empty
  double max() const { return max_; }  ///< exact; −inf when empty
  /// The q-quantile (0 ≤ q ≤ 1) within relative accuracy of x_(⌊q(n−1)⌋); NaN when empty. q = 0 and
  /// q = 1 give min and max exactly.
  double quantile(double q) const;

  /// {alpha, count, nonfinite, min, max, zero, positive: {k: count}, negative: {k: count}}: a canonical
  /// form (keys in order), so equal sketches write equal bytes.
  nlohmann::json to_json() const;
  /// The inverse of to_json; std::invalid_argument naming what is malformed.
  static QuantileSketch from_json(const nlohmann::json& j);

  bool operator==(const QuantileSketch& o) const;

 private:
  int bucket(double magnitude) const;
  double representative(int k) const;

  double alpha_, gamma_, log_gamma_;
  std::map<int, std::uint64_t> positive_, negative_;  ///< bucket index → count
  std::uint64_t zero_ = 0, count_ = 0, nonfinite_ = 0;
  double min_, max_;
};

}  // namespace quadsim::montecarlo
