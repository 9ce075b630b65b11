// Numbers and vectors as JSON values, shared by every module that writes a report (sim summaries,
// verify's verdicts, montecarlo's reports, io's resolved configs). At the bottom of the module order
// (util ← math ← …) so that writing JSON never pulls in io.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <nlohmann/json.hpp>

namespace quadsim::util {

/// A numeric vector as a JSON array.
inline nlohmann::json json_array(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

/// A number, or null when it is not finite (JSON has no NaN/Inf).
inline nlohmann::json finite_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

}  // namespace quadsim::util
