// Fixed-width rows of a flight's time series (trajectory.csv). Rows are reserved before the flight,
// so appending inside the sample loop does not allocate.
#pragma once

#include <array>
#include <ostream>
#include <vector>

#include "quadsim/control/controller_io.hpp"
#include "quadsim/model/state.hpp"

namespace quadsim::sim {

class TrajectoryLog {
 public:
  static constexpr int kColumns = 40;
  using Row = std::array<double, kColumns>;

  /// Column names, in order (the CSV header). Contract: t,x,y,z,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz,
  /// rotor1..rotor4, xd,yd,zd,vxd,vyd,vzd, ud_norm, qtilde0..qtilde3, f_t, tau_x,tau_y,tau_z, ...
  /// For a controller without the paper's law (Diagnostics::has_law false, e.g. open loop) the
  /// reference and controller-internal columns (xd..vzd, ud_norm, qtilde0..3, psid, wtr_*, qtilde_flip)
  /// are NaN, written "nan" by write_csv; V is NaN when not monitored.
  static const std::array<const char*, kColumns>& columns();
  /// The unit of each column, in the order of columns() (SI; "1" for dimensionless).
  static const std::array<const char*, kColumns>& units();

  void reserve(std::size_t rows) { rows_.reserve(rows); }
  void clear() { rows_.clear(); }

  /// Appends one row. `V` is the Lyapunov function value (NaN when not monitored).
  void append(double t, const model::StateVector& x, const control::ControlOutput& out,
              const control::Diagnostics& diag, double V);

  const std::vector<Row>& rows() const { return rows_; }
  void write_csv(std::ostream& os) const;

 private:
  std::vector<Row> rows_;
};

}  // namespace quadsim::sim
