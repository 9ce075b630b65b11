// Output files. A regular file (or a path with nothing at it yet) is written atomically: a temporary
// beside the file, flushed, then rename(2) over it, so a reader never sees a half-written report
// under the final name. Anything else at the path is never replaced: symlinks are followed (the
// rename happens beside the target), character devices, FIFOs and other special files are written
// straight through, and "-" (or /dev/stdout, /dev/fd/N, /proc/self/fd/N) writes to that descriptor.
// The rules are in docs/outputs_paths.md.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>
#include <string>

namespace quadsim::io {

/// An output file could not be written (open, write or rename failed), or the path cannot take a file
/// (a directory, a symlink loop); what() names the path.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where an output path leads once its symlinks are followed, and how it is written (resolve_output_path).
struct OutputTarget {
  /// How the target is written.
  enum class Kind {
    Replace,  ///< a regular file or nothing yet: temporary beside `path`, then rename(2) over it
    Stream,   ///< a character device, FIFO or other special file: opened at `path` and written through
    Descriptor,  ///< an open descriptor of this process ("-", /dev/stdout, /dev/fd/N): written to `fd`
  };
  Kind kind = Kind::Replace;
  std::string path;  ///< Replace: the final file, links resolved (may not exist); Stream: the file to open
  int fd = -1;       ///< Descriptor only: the descriptor number (1 for "-")
  bool exists = false;  ///< Replace only: a regular file is there now
};

/// True for "-", which means standard output wherever quadsim writes a file.
bool is_stdout_path(const std::string& path);

/// Follows `path`'s symlinks (at most 40; a link to a missing file resolves to that file, to be
/// created) and says how it is written. Throws OutputError naming `path` when it is, or leads to, a
/// directory, or the links loop.
OutputTarget resolve_output_path(const std::string& path);

/// True when a file written to `path` ends on this process' standard output ("-", /dev/stdout,
/// /proc/self/fd/1, a link to one of them). Never throws (an unresolvable path is not stdout).
bool writes_to_stdout(const std::string& path);

/// True when `path` leads to a regular file that exists now (the file a write would replace).
bool replaces_existing_file(const std::string& path);

/// Writes `path` from `writer` as resolve_output_path says. Replace: atomically; on any failure the
/// temporary is removed, the file is left as it was. Stream and Descriptor: the bytes go straight
/// through (a FIFO blocks until a reader opens it). Any failure throws OutputError naming `path`.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& writer);

/// Pretty-printed JSON (2-space indent, trailing newline), by write_file_atomic.
void write_json_atomic(const std::string& path, const nlohmann::json& value);

/// Creates `dir` (and parents) if needed and checks it is a writable directory; if not, throws
/// ConfigError (a usage error: the CLI exits with code 2 before any flight runs).
void ensure_output_directory(const std::string& dir);

}  // namespace quadsim::io
