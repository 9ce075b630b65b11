// The error every configuration check throws, whichever module checks it: io's JSON reader, verify's
// certificate set-up, montecarlo's sampler ranges. The CLI maps it to exit code 2.
#pragma once

#include <stdexcept>
#include <string>

namespace quadsim::util {

/// A configuration error; what() is "path: rule (got value)". `path` is the JSON path alone.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string path, const std::string& rule)
      : std::runtime_error(path.empty() ? rule : path + ": " + rule), path_(std::move(path)), rule_(rule) {}
  /// The same error with the file name in front: "config.json: vehicle.mass: must be > 0 (got 0)".
  ConfigError with_source(const std::string& source) const {
    ConfigError e(*this);
    e.text_ = source + ": " + std::runtime_error::what();
    return e;
  }
  const char* what() const noexcept override { return text_.empty() ? std::runtime_error::what() : text_.c_str(); }
  const std::string& path() const { return path_; }  ///< the JSON path alone ("" for the document)
  const std::string& rule() const { return rule_; }  ///< the rule alone

 private:
  std::string path_;
  std::string rule_;
  std::string text_;
};

}  // namespace quadsim::util
