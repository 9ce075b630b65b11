// Atomic output files: write to a temporary file beside the target, flush, then rename(2) over it,
// so a reader never sees a half-written report under the final name.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>
#include <string>

namespace quadsim::io {

/// An output file could not be written (open, write or rename failed); what() names the path.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes `path` atomically from `writer`. On any failure the temporary is removed, the target is
/// left as it was, and OutputError names the path.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& writer);

/// Pretty-printed JSON (2-space indent, trailing newline), atomically.
void write_json_atomic(const std::string& path, const nlohmann::json& value);

/// Creates `dir` (and parents) if needed and checks it is a writable directory; if not, throws
/// ConfigError (a usage error: the CLI exits with code 2 before any flight runs).
void ensure_output_directory(const std::string& dir);

}  // namespace quadsim::io
