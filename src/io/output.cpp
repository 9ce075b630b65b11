#include "quadsim/io/output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "quadsim/io/json_reader.hpp"

namespace quadsim::io {
namespace {

constexpr int kMaxLinks = 40;  // as the kernel's own limit on a path's symlinks

std::string dir_of(const std::string& p) {
  const std::size_t slash = p.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : p.substr(0, slash);
}

std::string base_of(const std::string& p) {
  const std::size_t slash = p.find_last_of('/');
  return slash == std::string::npos ? p : p.substr(slash + 1);
}

/// realpath(3) of a directory, or "" when it cannot be resolved (e.g. it does not exist yet).
std::string real_dir(const std::string& dir) {
  char buf[PATH_MAX];
  return ::realpath(dir.c_str(), buf) ? std::string(buf) : std::string();
}

bool all_digits(const std::string& s) {
  return !s.empty() && s.size() < 10 && s.find_first_not_of("0123456789") == std::string::npos;
}

/// For a resolved directory /proc/PID/fd or /proc/PID/task/TID/fd: PID (> 0), else 0.
long fd_dir_pid(const std::string& dir) {
  const std::string pre = "/proc/";
  if (dir.compare(0, pre.size(), pre) != 0 || dir.size() < 3 || dir.compare(dir.size() - 3, 3, "/fd") != 0) return 0;
  const std::string mid = dir.substr(pre.size(), dir.size() - pre.size() - 3);  // PID or PID/task/TID
  const std::string pid = mid.substr(0, mid.find('/'));
  if (!all_digits(pid)) return 0;
  if (pid.size() != mid.size()) {
    const std::string rest = mid.substr(pid.size());
    if (rest.compare(0, 6, "/task/") != 0 || !all_digits(rest.substr(6))) return 0;
  }
  return std::strtol(pid.c_str(), nullptr, 10);
}

/// One step of the resolution: the target of `p` when it is a symlink ("" when it is not).
std::string link_target(const std::string& p, const std::string& dir) {
  std::string buf(PATH_MAX, '\0');
  const ssize_t n = ::readlink(p.c_str(), buf.data(), buf.size());
  if (n < 0) throw OutputError("cannot write " + p + ": cannot read the link: " + std::strerror(errno));
  buf.resize(static_cast<std::size_t>(n));
  return buf[0] == '/' ? buf : dir + "/" + buf;
}

/// A streambuf writing to a file descriptor (write(2), retried on EINTR and short writes).
class FdBuf : public std::streambuf {
 public:
  explicit FdBuf(int fd) : fd_(fd) { setp(buf_, buf_ + sizeof buf_); }
  int error() const { return err_; }

 protected:
  int_type overflow(int_type c) override {
    if (sync() != 0) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override {
    const char* p = pbase();
    while (p < pptr() && err_ == 0) {
      const ssize_t n = ::write(fd_, p, static_cast<std::size_t>(pptr() - p));
      if (n > 0) p += n;
      else if (n < 0 && errno != EINTR) err_ = errno;
    }
    setp(buf_, buf_ + sizeof buf_);
    return err_ == 0 ? 0 : -1;
  }

 private:
  int fd_;
  int err_ = 0;
  char buf_[1 << 16];
};

/// Writes straight through to descriptor `fd` (not closed here).
void write_to_fd(int fd, const std::string& name, const std::function<void(std::ostream&)>& writer) {
  FdBuf buf(fd);
  std::ostream os(&buf);
  writer(os);
  os.flush();
  if (!os || buf.error() != 0)
    throw OutputError("cannot write " + name + ": " + std::strerror(buf.error() != 0 ? buf.error() : EIO));
}

void write_replacing(const std::string& path, const OutputTarget& t, const std::function<void(std::ostream&)>& writer) {
  const std::string tmp = t.path + ".tmp." + std::to_string(::getpid());
  try {
    {
      std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
      if (!os) throw OutputError("cannot write " + path + ": " + std::strerror(errno));
      writer(os);
      os.flush();
      if (!os) throw OutputError("cannot write " + path + ": write failed");
    }
    if (std::rename(tmp.c_str(), t.path.c_str()) != 0)
      throw OutputError("cannot write " + path + ": rename failed: " + std::strerror(errno));
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
}

}  // namespace

bool is_stdout_path(const std::string& path) { return path == "-"; }

OutputTarget resolve_output_path(const std::string& path) {
  OutputTarget t;
  if (is_stdout_path(path)) {
    t.kind = OutputTarget::Kind::Descriptor;
    t.fd = STDOUT_FILENO;
    t.path = path;
    return t;
  }
  std::string p = path;
  for (int hop = 0; hop <= kMaxLinks; ++hop) {
    const std::string dir = real_dir(dir_of(p)), name = base_of(p);
    const std::string full = dir.empty() ? p : dir + "/" + name;
    if (const long pid = fd_dir_pid(dir); pid != 0 && all_digits(name)) {
      // A descriptor link: this process' own is written to the descriptor itself (its offset and mode,
      // e.g. a shell's >> append); another process' is opened and written through.
      t.kind = pid == static_cast<long>(::getpid()) ? OutputTarget::Kind::Descriptor : OutputTarget::Kind::Stream;
      t.fd = t.kind == OutputTarget::Kind::Descriptor ? std::atoi(name.c_str()) : -1;
      t.path = full;
      return t;
    }
    struct stat st {};
    if (::lstat(full.c_str(), &st) != 0) {  // nothing there (or unreachable: the open will say why)
      t.path = full;
      return t;
    }
    if (S_ISLNK(st.st_mode)) {
      p = link_target(full, dir.empty() ? dir_of(p) : dir);
      continue;
    }
    if (S_ISDIR(st.st_mode))
      throw OutputError(path + (full == path ? "" : " (-> " + full + ")") + " is a directory; give a file name");
    t.kind = S_ISREG(st.st_mode) ? OutputTarget::Kind::Replace : OutputTarget::Kind::Stream;
    t.exists = S_ISREG(st.st_mode);
    t.path = full;
    return t;
  }
  throw OutputError("cannot write " + path + ": too many levels of symbolic links");
}

bool writes_to_stdout(const std::string& path) {
  try {
    const OutputTarget t = resolve_output_path(path);
    return t.kind == OutputTarget::Kind::Descriptor && t.fd == STDOUT_FILENO;
  } catch (const OutputError&) {
    return false;
  }
}

bool replaces_existing_file(const std::string& path) {
  try {
    const OutputTarget t = resolve_output_path(path);
    return t.kind == OutputTarget::Kind::Replace && t.exists;
  } catch (const OutputError&) {
    return true;  // a directory is there: treat it as something not to replace
  }
}

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& writer) {
  const OutputTarget t = resolve_output_path(path);
  switch (t.kind) {
    case OutputTarget::Kind::Replace:
      write_replacing(path, t, writer);
      return;
    case OutputTarget::Kind::Descriptor:
      std::cout.flush();  // whatever was printed before comes first
      std::fflush(stdout);
      write_to_fd(t.fd, is_stdout_path(path) ? std::string("standard output") : path, writer);
      return;
    case OutputTarget::Kind::Stream: {
      const int fd = ::open(t.path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
      if (fd < 0) throw OutputError("cannot write " + path + ": " + std::strerror(errno));
      try {
        write_to_fd(fd, path, writer);
      } catch (...) {
        ::close(fd);
        throw;
      }
      if (::close(fd) != 0) throw OutputError("cannot write " + path + ": " + std::strerror(errno));
      return;
    }
  }
}

void write_json_atomic(const std::string& path, const nlohmann::json& value) {
  write_file_atomic(path, [&](std::ostream& os) { os << value.dump(2) << '\n'; });
}

void ensure_output_directory(const std::string& dir) {
  // A bad output path is a usage error (exit code 2), found before any flight runs: ConfigError.
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    fs::create_directories(dir, ec);
    if (ec) throw ConfigError("--output", "cannot create output directory " + dir + ": " + ec.message());
  }
  if (!fs::is_directory(dir, ec)) throw ConfigError("--output", "output path " + dir + " exists and is not a directory");
  if (::access(dir.c_str(), W_OK) != 0) throw ConfigError("--output", "output directory " + dir + " is not writable");
}

}  // namespace quadsim::io
