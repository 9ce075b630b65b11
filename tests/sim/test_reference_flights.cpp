// quadsim against four independent reference flights (tests/data/reference/, see its README.md): the
// numbers in reference.csv were computed by a separate Python implementation of SPEC.md, not by quadsim,
// so they can catch an error that quadsim's own goldens would reproduce consistently (a factor on a gain,
// a wrong λ). Each flight runs through the real binary (`quadsim run CONFIG -o DIR`) and every column of
// reference.csv other than t is compared with the same-named column of trajectory.csv:
//   error = max_rows |a − b| / max(1, max_rows |b|)  ≤ 1e-6  (a = quadsim, b = reference).
// When the references were made the two agreed to 2e-8; do not loosen the bound, find out who is wrong.
// A second scenario perturbs one gain by 1 % and checks that the same comparison then fails.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kTolerance = 1e-6;  // per column, relative to max(1, column scale)
constexpr double kTimeTolerance = 1e-9;

fs::path reference_dir(const std::string& flight) {
  return fs::path(QUADSIM_SOURCE_DIR) / "tests" / "data" / "reference" / flight;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---------------------------------------------------------------------------------------------------
// A minimal CSV reader: one header line of column names, then rows of numbers ("nan", "-nan", "inf"
// are accepted: strtod parses them).

struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  int column(const std::string& name) const {
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? -1 : static_cast<int>(it - names.begin());
  }
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// Reads `path`; throws std::runtime_error naming the file, line and cell on anything malformed.
Csv read_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  Csv csv;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path.string() + ": empty file");
  csv.names = split(line);
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    const std::vector<std::string> cells = split(line);
    if (cells.size() != csv.names.size())
      throw std::runtime_error(path.string() + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                               " cells, header has " + std::to_string(csv.names.size()));
    std::vector<double> row(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const char* s = cells[i].c_str();
      char* end = nullptr;
      errno = 0;
      row[i] = std::strtod(s, &end);
      if (cells[i].empty() || end == s || *end != '\0')
        throw std::runtime_error(path.string() + ":" + std::to_string(line_no) + ": column " + csv.names[i] +
                                 ": not a number: \"" + cells[i] + "\"");
    }
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

// ---------------------------------------------------------------------------------------------------
// The comparison, shared by the reference scenarios and the sensitivity scenario.

struct ColumnError {
  std::string name;
  double error = 0;     ///< max |a − b| / max(1, max |b|); +inf when a NaN appears on one side only
  double max_diff = 0;  ///< max |a − b|
  double scale = 0;     ///< max(1, max |b|)
  double t_worst = 0;   ///< time of the row with the largest |a − b|
};

struct Comparison {
  std::size_t rows_a = 0, rows_b = 0;
  bool rows_match = false;              ///< same row count
  double max_dt = 0;                    ///< max |t_a − t_b|
  std::vector<std::string> missing;     ///< reference columns absent from trajectory.csv
  std::vector<ColumnError> columns;     ///< one per reference column other than t
  ColumnError worst;                    ///< the column with the largest error

  std::string report() const {
    std::ostringstream os;
    os.precision(3);
    os << std::scientific;
    os << "rows: trajectory " << rows_a << ", reference " << rows_b << "; max |dt| " << max_dt << '\n';
    for (const auto& m : missing) os << "column " << m << " missing from trajectory.csv\n";
    for (const auto& c : columns)
      os << "  " << c.name << ": error " << c.error << " (max |a-b| " << c.max_diff << " at t = " << std::defaultfloat
         << c.t_worst << std::scientific << ", scale " << c.scale << ")\n";
    os << "worst column: " << worst.name << " error " << worst.error;
    return os.str();
  }
};

/// Compares quadsim's trajectory `a` with reference `b`, row by row (rows are matched by index and their
/// times checked), every column of `b` except t against the same-named column of `a`.
Comparison compare(const Csv& a, const Csv& b) {
  Comparison c;
  c.rows_a = a.rows.size();
  c.rows_b = b.rows.size();
  c.rows_match = c.rows_a == c.rows_b && c.rows_a > 0;
  c.worst.error = -1;
  const int ta = a.column("t"), tb = b.column("t");
  if (ta < 0) c.missing.push_back("t");
  if (tb < 0) throw std::runtime_error("reference.csv has no column t");
  const std::size_t n = std::min(c.rows_a, c.rows_b);
  if (ta >= 0)
    for (std::size_t r = 0; r < n; ++r) {
      const double dt = std::abs(a.rows[r][ta] - b.rows[r][tb]);
      c.max_dt = std::max(c.max_dt, std::isnan(dt) ? std::numeric_limits<double>::infinity() : dt);
    }
  for (std::size_t jb = 0; jb < b.names.size(); ++jb) {
    const std::string& name = b.names[jb];
    if (name == "t") continue;
    const int ja = a.column(name);
    if (ja < 0) {
      c.missing.push_back(name);
      continue;
    }
    ColumnError e;
    e.name = name;
    double max_b = 0;
    for (std::size_t r = 0; r < n; ++r) {
      const double va = a.rows[r][ja], vb = b.rows[r][jb];
      double d;
      if (std::isnan(va) || std::isnan(vb)) d = (std::isnan(va) && std::isnan(vb)) ? 0.0 : std::numeric_limits<double>::infinity();
      else d = std::abs(va - vb);
      if (std::isfinite(vb)) max_b = std::max(max_b, std::abs(vb));
      if (r == 0 || d > e.max_diff) {
        e.max_diff = d;
        e.t_worst = b.rows[r][tb];
      }
    }
    e.scale = std::max(1.0, max_b);
    e.error = e.max_diff / e.scale;
    if (e.error > c.worst.error) c.worst = e;
    c.columns.push_back(e);
  }
  return c;
}

// ---------------------------------------------------------------------------------------------------
// Running the binary in a private temporary directory.

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    static int counter = 0;
    dir_ = fs::temp_directory_path() /
           ("quadsim_reference_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return dir_; }

 private:
  fs::path dir_;
};

struct RunResult {
  int exit_code = -1;
  std::string out, err;
};

/// `QUADSIM_BINARY run CONFIG -o OUT`, stdout and stderr captured in files next to OUT.
RunResult run_quadsim(const fs::path& config, const fs::path& out, const fs::path& scratch) {
  const fs::path so = scratch / "stdout.txt", se = scratch / "stderr.txt";
  const std::string cmd = std::string("'") + QUADSIM_BINARY + "' run '" + config.string() + "' -o '" + out.string() +
                          "' >'" + so.string() + "' 2>'" + se.string() + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  r.out = slurp(so);
  r.err = slurp(se);
  return r;
}

/// Flies `config` with the binary and compares its trajectory.csv with `reference_csv`.
Comparison fly_and_compare(const fs::path& config, const fs::path& reference_csv, const TempDir& tmp) {
  const fs::path out = tmp.path() / "out";
  const RunResult r = run_quadsim(config, out, tmp.path());
  INFO("quadsim run " << config << " -o " << out << "\nstdout:\n" << r.out << "stderr:\n" << r.err);
  REQUIRE(r.exit_code == 0);
  REQUIRE(fs::exists(out / "trajectory.csv"));
  return compare(read_csv(out / "trajectory.csv"), read_csv(reference_csv));
}

void check_reference_flight(const std::string& flight) {
  GIVEN("the independent reference flight " + flight) {
    const fs::path dir = reference_dir(flight);
    REQUIRE(fs::exists(dir / "config.json"));
    REQUIRE(fs::exists(dir / "reference.csv"));
    WHEN("quadsim flies its config.json") {
      const TempDir tmp(flight);
      const Comparison c = fly_and_compare(dir / "config.json", dir / "reference.csv", tmp);
      WARN(flight << ": worst column " << c.worst.name << ", error " << c.worst.error << " (max |a-b| "
                  << c.worst.max_diff << " at t = " << c.worst.t_worst << ")");
      INFO(c.report());
      THEN("the rows line up in time and every reference column agrees to 1e-6 of its scale") {
        CHECK(c.missing.empty());
        REQUIRE(c.rows_match);
        REQUIRE(c.max_dt < kTimeTolerance);
        CHECK(c.columns.size() >= 20);  // t,x,...,V: every column of the README's contract was compared
        for (const auto& col : c.columns) {
          INFO("column " << col.name << ": error " << col.error << ", max |a-b| " << col.max_diff << " at t = "
                         << col.t_worst << ", scale " << col.scale);
          CHECK(col.error <= kTolerance);
        }
      }
    }
  }
}

}  // namespace

SCENARIO("quadsim matches the independent reference flight tilt30_explicit", "[sim][reference]") {
  check_reference_flight("tilt30_explicit");
}

SCENARIO("quadsim matches the independent reference flight random_v1_nodt_explicit", "[sim][reference]") {
  check_reference_flight("random_v1_nodt_explicit");
}

SCENARIO("quadsim matches the independent reference flight random_w_dt_match", "[sim][reference]") {
  check_reference_flight("random_w_dt_match");
}

SCENARIO("quadsim matches the independent reference flight pos_setpoint_ki_dt", "[sim][reference]") {
  check_reference_flight("pos_setpoint_ki_dt");
}

SCENARIO("The reference comparison detects a 1 % change of one gain", "[sim][reference]") {
  GIVEN("tilt30_explicit with K_x multiplied by 1.01") {
    const fs::path dir = reference_dir("tilt30_explicit");
    json doc = json::parse(slurp(dir / "config.json"));
    for (auto& k : doc["controller"]["K_x"]) k = k.get<double>() * 1.01;
    const TempDir tmp("sensitivity");
    const fs::path config = tmp.path() / "config.json";
    std::ofstream(config) << doc.dump(1);
    WHEN("quadsim flies it and the trajectory is compared with the unperturbed reference") {
      const Comparison c = fly_and_compare(config, dir / "reference.csv", tmp);
      WARN("tilt30_explicit with K_x x 1.01: worst column " << c.worst.name << ", error " << c.worst.error
                                                             << " (max |a-b| " << c.worst.max_diff << " at t = "
                                                             << c.worst.t_worst << ")");
      INFO(c.report());
      THEN("the rows still line up, but at least one column differs by more than 1e-6") {
        REQUIRE(c.missing.empty());
        REQUIRE(c.rows_match);
        REQUIRE(c.max_dt < kTimeTolerance);
        CHECK(c.worst.error > kTolerance);
      }
    }
  }
}
