// Internal to the importance sampler (importance.cpp, importance_proposal.cpp, importance_study.cpp):
// the helpers they share. Not a public header: importance.hpp is the contract.
#pragma once

#include <limits>
#include <sstream>
#include <string>

namespace quadsim::montecarlo::importance::internal {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// A number in a message: 6 significant digits.
inline std::string num(double x) {
  std::ostringstream os;
  os.precision(6);
  os << x;
  return os.str();
}

}  // namespace quadsim::montecarlo::importance::internal
