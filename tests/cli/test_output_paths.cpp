// Output paths of every command (docs/outputs_paths.md): `-` is standard output (the table then on
// stderr), symlinks are followed, FIFOs and character devices are written straight through and never
// replaced, a directory is refused naming the option. Character devices are private mknod twins of
// /dev/null and /dev/full (as root), so a command that still replaced one replaces only the twin (as
// root without mknod the device cases are skipped: the real /dev/null could be replaced).
#include <catch2/catch.hpp>
#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "sandbox.hpp"

using namespace quadsim_test_cli;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

bool is_char_device(const fs::path& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISCHR(st.st_mode);
}

/// A twin of the character device (major, minor) in the sandbox, or "" without mknod.
std::string device_twin(const Sandbox& box, const std::string& name, unsigned major, unsigned minor) {
  return ::mknod(box.path(name).c_str(), S_IFCHR | 0666, makedev(major, minor)) == 0 ? name : std::string();
}

json parse_or_null(const std::string& text) {
  try {
    return json::parse(text);
  } catch (const json::exception&) {
    return nullptr;
  }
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

TEST_CASE("montecarlo -o - writes the report on stdout and the table on stderr", "[cli][outputs]") {
  const Sandbox box;
  const Result r = box.quadsim("montecarlo -c small.json -o -");
  CHECK(r.code == 0);
  const json rep = parse_or_null(r.out);
  REQUIRE(rep.is_object());  // stdout is exactly one JSON document
  CHECK(rep["schema"] == "quadsim.montecarlo/2");
  CHECK(rep["finished"] == 6);
  CHECK(contains(r.err, "verdict: Theorem 2 holds"));  // the table, on stderr
  CHECK_FALSE(box.exists("-"));
  // --json with -o -: the report once.
  const Result j = box.quadsim("montecarlo -c small.json -o - --json");
  CHECK(j.code == 0);
  const json jr = parse_or_null(j.out);
  REQUIRE(jr.is_object());
  CHECK(jr["schema"] == "quadsim.montecarlo/2");
  CHECK_FALSE(contains(j.err, "verdict: Theorem 2 holds"));
  // --help says so, for each command that prints a table.
  for (const char* cmd : {"montecarlo", "compare", "merge", "falsify"}) {
    INFO(cmd);
    const Result h = box.quadsim(std::string(cmd) + " --help");
    CHECK(contains(h.out, "- = stdout"));
    CHECK(contains(h.out, "on stderr"));
  }
}

TEST_CASE("export --csv -, certify -o - and merge -o - write stdout, no file named -", "[cli][outputs]") {
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json -o r.json").code == 0);
  const Result e = box.quadsim("export r.json --csv -");
  CHECK(e.code == 0);
  CHECK(e.out.rfind("index,x0,y0,z0,", 0) == 0);
  CHECK(std::count(e.out.begin(), e.out.end(), '\n') == 7);  // header + 6 runs
  CHECK(contains(e.err, "wrote standard output (6 runs"));
  const Result c = box.quadsim("certify " + quote(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json") + " -o -");
  CHECK(c.code == 0);
  CHECK(parse_or_null(c.out).value("schema", "") == "quadsim.certificate/1");
  const Result m = box.quadsim("merge r.json -o -");
  CHECK(m.code == 0);
  CHECK(parse_or_null(m.out).value("schema", "") == "quadsim.montecarlo/2");
  CHECK(contains(m.err, "verdict: Theorem 2 holds"));
  CHECK_FALSE(box.exists("-"));
}

TEST_CASE("compare and falsify -o - write the report on stdout, the table on stderr", "[cli][outputs]") {
  const Sandbox box;
  const std::string dir = std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/";
  const Result c = box.quadsim("compare " + quote(dir + "kang_dt.json") + " " + quote(dir + "px4.json") +
                               " -n 2 -j 1 --set simulation.duration=1 -o -");
  CHECK(c.code == 0);
  CHECK(parse_or_null(c.out).value("schema", "") == "quadsim.compare/1");
  CHECK(contains(c.err, "kang_dt"));
  const Result f = box.quadsim("falsify small.json --claim converged --budget 4 -j 1 -o -");
  CHECK((f.code == 0 || f.code == 3));
  CHECK(parse_or_null(f.out).value("schema", "") == "quadsim.falsify/1");
  CHECK(contains(f.err, "claim converged, method"));
  CHECK_FALSE(box.exists("-"));
}

TEST_CASE("run -o - is refused: run writes a directory", "[cli][outputs]") {
  const Sandbox box;
  const Result r = box.quadsim("run " + quote(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json") + " -o -");
  CHECK(r.code == 2);
  CHECK(contains(r.err, "--output: "));
  CHECK(contains(r.err, "does not apply"));
  CHECK_FALSE(box.exists("-"));
}

TEST_CASE("montecarlo and export follow a symlink: the target is written, the link kept", "[cli][outputs]") {
  const Sandbox box;
  std::ofstream(box.path("target.json")) << "{}";
  fs::create_symlink("target.json", box.path("link.json"));
  fs::create_symlink("sub/made.csv", box.path("dangling.csv"));
  REQUIRE(box.quadsim("montecarlo -q -c small.json -o link.json").code == 0);
  CHECK(fs::is_symlink(box.path("link.json")));
  CHECK(box.load("target.json")["schema"] == "quadsim.montecarlo/2");
  const Result e = box.quadsim("export link.json --csv dangling.csv");
  CHECK(e.code == 0);
  CHECK(fs::is_symlink(box.path("dangling.csv")));
  CHECK(slurp(box.path("sub/made.csv")).rfind("index,", 0) == 0);  // the missing target (and folder) created
}

TEST_CASE("montecarlo -o FIFO writes through the FIFO, which stays one", "[cli][outputs]") {
  const Sandbox box;
  REQUIRE(::mkfifo(box.path("fifo").c_str(), 0600) == 0);
  FifoReader reader(box.path("fifo"));
  const Result r = box.quadsim("montecarlo -q -c small.json -o fifo");
  const std::string got = reader.stop();
  CHECK(r.code == 0);
  CHECK(parse_or_null(got).value("schema", "") == "quadsim.montecarlo/2");
  struct stat st {};
  REQUIRE(::lstat(box.path("fifo").c_str(), &st) == 0);
  CHECK(S_ISFIFO(st.st_mode));
}

TEST_CASE("a character device is never replaced: null takes the report, full fails with exit 1", "[cli][outputs]") {
  const Sandbox box;
  std::string null_dev = device_twin(box, "null_twin", 1, 3);
  if (null_dev.empty()) {
    if (::geteuid() == 0) {  // a broken command could replace the real /dev/null as root
      WARN("mknod not permitted: character devices not tested (as root the real /dev/null could be replaced)");
      return;
    }
    null_dev = "/dev/null";
  }
  CHECK(box.quadsim("montecarlo -q -c small.json -o " + null_dev).code == 0);
  CHECK(is_char_device(box.path(null_dev)));
  REQUIRE(box.quadsim("montecarlo -q -c small.json -o r.json").code == 0);
  CHECK(box.quadsim("export r.json --csv " + null_dev).code == 0);
  CHECK(is_char_device(box.path(null_dev)));
  const std::string full = device_twin(box, "full_twin", 1, 7);
  if (full.empty()) return;
  const Result f = box.quadsim("montecarlo -q -c small.json -o " + full);
  CHECK(f.code == 1);
  CHECK(contains(f.err, "cannot write full_twin: No space left on device"));
  CHECK(is_char_device(box.path(full)));
  const Result e = box.quadsim("export r.json --csv " + full);
  CHECK(e.code == 1);
  CHECK(is_char_device(box.path(full)));
}

TEST_CASE("a directory at an output path is a usage error naming the option", "[cli][outputs]") {
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json -o r.json").code == 0);
  fs::create_directories(box.path("folder"));
  fs::create_directory_symlink("folder", box.path("folder_link"));
  const Result e = box.quadsim("export r.json --csv folder");
  CHECK(e.code == 2);
  CHECK(contains(e.err, "--csv: "));
  const Result m = box.quadsim("montecarlo -q -c small.json -o folder_link");
  CHECK(m.code == 2);
  CHECK(contains(m.err, "--output: "));
  CHECK(fs::is_empty(box.path("folder")));
}
