// Validating reads from a JSON object with the JSON path in every error.
//
// Every accessor records the key it consumed; finish() then rejects any key nobody asked for, with a
// "did you mean" suggestion when a known key is close (a typo such as `lamda_u` must not be silently
// ignored). Errors are ConfigError("vehicle.inertia[2]: must be > 0 (got -0.036)").
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadsim/util/config_error.hpp"

namespace quadsim::io {

/// A configuration error (util/config_error.hpp): what() is "path: rule (got value)".
using util::ConfigError;

/// Levenshtein distance (for "did you mean").
std::size_t edit_distance(const std::string& a, const std::string& b);

/// Short rendering of a JSON value for error messages.
std::string describe(const nlohmann::json& value);

/// A number for an error message: 10 significant digits, no trailing zeros (e.g. "1e+06", "0.05").
std::string format_number(double x);

/// One JSON object of a config being read: typed, validated accessors that name the JSON path in every
/// error, and finish(), which rejects the keys no accessor read.
class JsonObject {
 public:
  /// Throws ConfigError if `value` is not an object.
  JsonObject(const nlohmann::json& value, std::string path);

  const std::string& path() const { return path_; }
  std::string child_path(const std::string& key) const;
  bool has(const std::string& key) const;
  /// Marks a key as known without reading it (for keys handled by someone else).
  void accept(const std::string& key) const;
  const nlohmann::json& raw(const std::string& key) const;

  // Numbers: finite always; the bounds are inclusive unless stated.
  double number(const std::string& key) const;
  double number(const std::string& key, double fallback) const;
  double positive(const std::string& key) const;
  double positive(const std::string& key, double fallback) const;
  double nonnegative(const std::string& key, double fallback) const;
  double nonnegative(const std::string& key) const;
  long integer(const std::string& key, long fallback, long min, long max) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string string(const std::string& key) const;
  std::string string(const std::string& key, const std::string& fallback) const;
  /// A string restricted to `allowed`.
  std::string choice(const std::string& key, const std::vector<std::string>& allowed,
                     const std::optional<std::string>& fallback = std::nullopt) const;

  /// Fixed-length numeric vectors. `positive` requires every entry > 0.
  Eigen::VectorXd vector(const std::string& key, int length, bool positive = false) const;
  Eigen::Vector3d vec3(const std::string& key) const;
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& fallback) const;
  Eigen::Vector3d positive_vec3(const std::string& key) const;
  Eigen::Vector3d positive_vec3(const std::string& key, const Eigen::Vector3d& fallback) const;
  /// A list of 3-vectors (at least `min_count`).
  std::vector<Eigen::Vector3d> vec3_list(const std::string& key, std::size_t min_count) const;
  std::vector<double> number_list(const std::string& key, std::size_t min_count) const;

  JsonObject object(const std::string& key) const;
  std::optional<JsonObject> optional_object(const std::string& key) const;

  /// Rejects keys that no accessor consumed. Call after reading everything.
  void finish() const;

  /// Throws ConfigError at this object's `key` with `message`.
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

 private:
  const nlohmann::json* value_;
  std::string path_;
  mutable std::set<std::string> used_;

  const nlohmann::json& required(const std::string& key) const;
  double as_number(const nlohmann::json& v, const std::string& path) const;
};

/// Parses text as JSON; a syntax error becomes ConfigError with line and column.
nlohmann::json parse_json_text(const std::string& text);

}  // namespace quadsim::io
