// Output paths (docs/outputs_paths.md): a regular file is replaced atomically, anything else at the
// path is never replaced. Symlinks are followed (also to a missing target), FIFOs and character devices
// are written straight through, "-" and /dev/stdout write the descriptor, a directory is refused.
//
// Character devices are tested on private twins of /dev/null and /dev/full made with mknod (as root):
// code that still replaced the device replaces only the twin, and the real /dev/null is written only
// after its twin survived (without mknod: only when not root, who could not replace it).
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "quadsim/io/output.hpp"

namespace fs = std::filesystem;
using quadsim::io::OutputError;
using quadsim::io::OutputTarget;
using quadsim::io::resolve_output_path;
using quadsim::io::write_file_atomic;
using quadsim::io::write_json_atomic;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    char t[] = "/tmp/quadsim_output_XXXXXX";
    path = ::mkdtemp(t);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const std::string& path, const std::string& text) {
  write_file_atomic(path, [&](std::ostream& os) { os << text; });
}

bool is_char_device(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISCHR(st.st_mode);
}

/// A private twin of the character device (major, minor), else "" (no mknod here).
std::string device_twin(const TempDir& d, const std::string& name, unsigned major, unsigned minor) {
  const std::string p = d / name;
  return ::mknod(p.c_str(), S_IFCHR | 0666, makedev(major, minor)) == 0 ? p : std::string();
}

/// Runs `f` with standard output redirected to `file` (opened with `flags`); returns what f threw, if anything.
std::string with_stdout_to(const std::string& file, int flags, const std::function<void()>& f) {
  std::cout.flush();
  std::fflush(stdout);
  const int saved = ::dup(STDOUT_FILENO);
  const int fd = ::open(file.c_str(), flags, 0644);
  REQUIRE(fd >= 0);
  ::dup2(fd, STDOUT_FILENO);
  ::close(fd);
  std::string error;
  try {
    f();
  } catch (const std::exception& e) {
    error = e.what();
  }
  std::cout.flush();
  std::fflush(stdout);
  ::dup2(saved, STDOUT_FILENO);
  ::close(saved);
  return error;
}

/// Reads a FIFO from a thread without ever blocking: opened non-blocking before the writer starts, read
/// until stop() once the writer is done. If the writer replaced the FIFO instead, the read is empty
/// (and the test fails) rather than hanging.
class FifoReader {
 public:
  explicit FifoReader(const std::string& path) : fd_(::open(path.c_str(), O_RDONLY | O_NONBLOCK)) {
    thread_ = std::thread([this] {
      char buf[4096];
      for (;;) {
        const ssize_t n = fd_ < 0 ? 0 : ::read(fd_, buf, sizeof buf);
        if (n > 0) {
          data_.append(buf, static_cast<std::size_t>(n));
        } else if (stop_) {
          if (n == 0 || fd_ < 0) break;  // no writer any more and nothing left
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
        } else {
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
      }
    });
  }
  ~FifoReader() { stop(); }
  /// Ends the reading (the writer has finished) and returns what was read.
  const std::string& stop() {
    if (thread_.joinable()) {
      stop_ = true;
      thread_.join();
      if (fd_ >= 0) ::close(fd_);
    }
    return data_;
  }

 private:
  int fd_;
  std::atomic<bool> stop_{false};
  std::string data_;
  std::thread thread_;
};

}  // namespace

TEST_CASE("output: a regular file is replaced atomically and no temporary is left", "[io][output]") {
  const TempDir d;
  write_text(d / "r.json", "one\n");
  write_text(d / "r.json", "two\n");
  CHECK(slurp(d / "r.json") == "two\n");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(d.path)) entries += e.path().filename() != "r.json";
  CHECK(entries == 0);
  // A writer that throws leaves the old file and no temporary.
  CHECK_THROWS(write_file_atomic(d / "r.json", [](std::ostream& os) {
    os << "half";
    throw std::runtime_error("render failed");
  }));
  CHECK(slurp(d / "r.json") == "two\n");
  CHECK(std::distance(fs::directory_iterator(d.path), fs::directory_iterator()) == 1);
}

TEST_CASE("output: a symlink is followed, its target written, the link kept", "[io][output]") {
  const TempDir d;
  write_text(d / "target.json", "old\n");
  fs::create_symlink("target.json", d / "link.json");  // relative, as users make them
  write_json_atomic(d / "link.json", {{"a", 1}});
  CHECK(fs::is_symlink(d / "link.json"));
  CHECK(slurp(d / "target.json") == "{\n  \"a\": 1\n}\n");
  // A chain of links: the last target is written, the temporary beside it (not beside the first link).
  fs::create_directories(d / "deep");
  write_text(d / "deep/final.json", "x");
  fs::create_symlink(d / "deep/final.json", d / "hop2");
  fs::create_symlink("hop2", d / "hop1");
  const OutputTarget t = resolve_output_path(d / "hop1");
  CHECK(t.kind == OutputTarget::Kind::Replace);
  CHECK(t.path == fs::canonical(d / "deep/final.json").string());
  CHECK(t.exists);
  write_text(d / "hop1", "chained\n");
  CHECK(fs::is_symlink(d / "hop1"));
  CHECK(fs::is_symlink(d / "hop2"));
  CHECK(slurp(d / "deep/final.json") == "chained\n");
}

TEST_CASE("output: a symlink to a missing target creates the target and keeps the link", "[io][output]") {
  const TempDir d;
  fs::create_symlink("made.json", d / "dangling.json");
  const OutputTarget t = resolve_output_path(d / "dangling.json");
  CHECK(t.kind == OutputTarget::Kind::Replace);
  CHECK_FALSE(t.exists);
  write_text(d / "dangling.json", "made\n");
  CHECK(fs::is_symlink(d / "dangling.json"));
  CHECK(fs::is_regular_file(fs::symlink_status(d / "made.json")));
  CHECK(slurp(d / "made.json") == "made\n");
}

TEST_CASE("output: a FIFO is written straight through and stays a FIFO", "[io][output]") {
  const TempDir d;
  const std::string fifo = d / "fifo";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK(resolve_output_path(fifo).kind == OutputTarget::Kind::Stream);
  FifoReader reader(fifo);
  const std::string big(200000, 'q');  // more than a pipe buffer: the writer must wait for the reader
  write_text(fifo, big);
  CHECK(reader.stop() == big);
  struct stat st {};
  REQUIRE(::lstat(fifo.c_str(), &st) == 0);
  CHECK(S_ISFIFO(st.st_mode));
}

TEST_CASE("output: a character device is written through and stays a device, /dev/full fails", "[io][output]") {
  const TempDir d;
  CHECK(resolve_output_path("/dev/null").kind == OutputTarget::Kind::Stream);
  const std::string null_dev = device_twin(d, "null_twin", 1, 3);
  if (null_dev.empty()) {
    // As root a broken write could replace the real /dev/null: only a user who cannot writes to it.
    if (::geteuid() == 0) {
      WARN("mknod not permitted: the character-device write is not tested (as root it could replace /dev/null)");
      return;
    }
    write_text("/dev/null", "x");
    CHECK(is_char_device("/dev/null"));
    return;
  }
  write_json_atomic(null_dev, {{"report", "gone"}});
  REQUIRE(is_char_device(null_dev));
  CHECK(resolve_output_path(null_dev).kind == OutputTarget::Kind::Stream);
  CHECK(std::distance(fs::directory_iterator(d.path), fs::directory_iterator()) == 1);
  // Once the twin survived, the real one (never replaced: it is a device).
  write_text("/dev/null", "x");
  CHECK(is_char_device("/dev/null"));
  const std::string full = device_twin(d, "full_twin", 1, 7);
  if (full.empty()) return;
  try {
    write_text(full, std::string(100000, 'x'));
    FAIL("writing to a /dev/full twin did not throw");
  } catch (const OutputError& e) {
    CHECK(std::string(e.what()).find("cannot write " + full) != std::string::npos);
    CHECK(std::string(e.what()).find("No space left on device") != std::string::npos);
  }
  CHECK(is_char_device(full));
}

TEST_CASE("output: - and /dev/stdout write standard output, and >> is honoured", "[io][output]") {
  const TempDir d;
  CHECK(quadsim::io::writes_to_stdout("-"));
  CHECK(quadsim::io::writes_to_stdout("/dev/stdout"));
  CHECK(quadsim::io::writes_to_stdout("/proc/self/fd/1"));
  fs::create_symlink("/proc/self/fd/1", d / "stdout_link");
  CHECK(quadsim::io::writes_to_stdout(d / "stdout_link"));
  CHECK_FALSE(quadsim::io::writes_to_stdout(d / "r.json"));
  CHECK_FALSE(quadsim::io::writes_to_stdout("/dev/stderr"));
  for (const std::string& p : std::vector<std::string>{"-", "/dev/stdout", "/dev/fd/1", "/proc/self/fd/1", d / "stdout_link"}) {
    INFO(p);
    const std::string out = d / "captured.txt";
    CHECK(with_stdout_to(out, O_WRONLY | O_CREAT | O_TRUNC, [&] { write_text(p, "to stdout\n"); }).empty());
    CHECK(slurp(out) == "to stdout\n");
  }
  CHECK_FALSE(fs::exists(d / "-"));
  CHECK(fs::is_symlink(d / "stdout_link"));
  // Standard output appended to a log (a shell's >>): the log keeps its lines, the report follows them.
  const std::string log = d / "log.txt";
  write_text(log, "earlier line\n");
  CHECK(with_stdout_to(log, O_WRONLY | O_APPEND, [&] { write_text("/dev/stdout", "report\n"); }).empty());
  CHECK(slurp(log) == "earlier line\nreport\n");
  CHECK(fs::is_regular_file(fs::symlink_status(log)));
}

TEST_CASE("output: a directory, a link to one, or a link loop is refused and nothing is written", "[io][output]") {
  const TempDir d;
  fs::create_directories(d / "folder");
  fs::create_directory_symlink("folder", d / "folder_link");
  fs::create_symlink("loop_b", d / "loop_a");
  fs::create_symlink("loop_a", d / "loop_b");
  for (const std::string& p : std::vector<std::string>{d / "folder", d / "folder_link", d / "loop_a"}) {
    INFO(p);
    CHECK_THROWS_AS(write_text(p, "x"), OutputError);
  }
  CHECK_THROWS_WITH(resolve_output_path(d / "folder"), Catch::Contains("is a directory"));
  CHECK_THROWS_WITH(resolve_output_path(d / "loop_a"), Catch::Contains("too many levels of symbolic links"));
  CHECK(fs::is_empty(d / "folder"));
  CHECK(fs::is_symlink(d / "folder_link"));
}
