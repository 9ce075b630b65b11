// Plain-text tables for stdout: the readable side of `run` and `montecarlo` (`--json` gives the
// machine-readable side). Columns are padded to their widest cell; no colours, no terminal queries,
// so the output is the same in a pipe, a file or a terminal.
#pragma once

#include <nlohmann/json.hpp>

#include <ostream>
#include <string>
#include <vector>

namespace quadsim::cli {

/// Rows of cells, printed left-aligned with two spaces between columns; the first row is the header.
class TextTable {
 public:
  explicit TextTable(std::vector<std::string> header) { rows_.push_back(std::move(header)); }
  void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  void print(std::ostream& os, const std::string& indent = "  ") const;
  std::size_t rows() const { return rows_.size(); }  ///< the header included

 private:
  std::vector<std::vector<std::string>> rows_;
};

/// A number in 4 significant digits ("1.203e-07", "0.2795", "12.5"); "-" for null or a non-number.
std::string number_cell(const nlohmann::json& v);

/// The per-claim table of a run summary's `claims` object: claim, verdict, value, threshold, reason; with
/// `theorem2_claims` (an array of names) also a "Thm 2" column saying which claims are Theorem 2's.
void print_run_claims(std::ostream& os, const nlohmann::json& claims,
                      const nlohmann::json& theorem2_claims = nlohmann::json());

/// The per-claim table of a study report: holds / fails / not judged inside and outside the assumptions.
void print_study_claims(std::ostream& os, const nlohmann::json& report);

/// Under a study's claim table: runs by status, runs outside by failed assumption (when the report
/// has `runs.outside_by_assumption`), each failing claim's worst run with its replay command, and the
/// margins of the runs inside the assumptions (print_inside_margins).
void print_study_breakdown(std::ostream& os, const nlohmann::json& report);

/// min ‖u_d‖, min q̃0 and the decay rate over the runs inside the assumptions (from the per-run table):
/// min, its run, p1 (nearest rank), the `checks.*` threshold and min − threshold.
void print_inside_margins(std::ostream& os, const nlohmann::json& report);

/// A study's result: runs, how many inside the assumptions, the verdict in words, and the claim table.
void print_study(std::ostream& os, const nlohmann::json& report, const std::string& report_path);

}  // namespace quadsim::cli
