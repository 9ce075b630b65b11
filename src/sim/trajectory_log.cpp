#include "quadsim/sim/trajectory_log.hpp"

#include <cmath>
#include <cstdio>

namespace quadsim::sim {

const std::array<const char*, TrajectoryLog::kColumns>& TrajectoryLog::columns() {
  static const std::array<const char*, kColumns> names = {
      "t",      "x",       "y",       "z",       "vx",      "vy",      "vz",     "qw",     "qx",     "qy",
      "qz",     "wx",      "wy",      "wz",      "rotor1",  "rotor2",  "rotor3", "rotor4", "xd",     "yd",
      "zd",     "vxd",     "vyd",     "vzd",     "ud_norm", "qtilde0", "qtilde1", "qtilde2", "qtilde3", "f_t",
      "tau_x",  "tau_y",   "tau_z",   "psid",    "wtr_x",   "wtr_y",   "wtr_z",  "tilt_deg", "V",     "qtilde_flip"};
  return names;
}

void TrajectoryLog::append(double t, const model::StateVector& x, const control::ControlOutput& out,
                           const control::Diagnostics& d, double V) {
  Row r;
  r[0] = t;
  for (int i = 0; i < model::kStateSize; ++i) r[1 + i] = x[i];
  for (int i = 0; i < 4; ++i) r[14 + i] = out.rotor_speed[i];
  for (int i = 0; i < 3; ++i) {
    r[18 + i] = d.x_d_W[i];
    r[21 + i] = d.v_d_W[i];
  }
  r[24] = d.has_law ? d.ud_norm : std::nan("");
  r[25] = d.q_tilde.w();
  r[26] = d.q_tilde.x();
  r[27] = d.q_tilde.y();
  r[28] = d.q_tilde.z();
  r[29] = out.plant.f_t;
  for (int i = 0; i < 3; ++i) r[30 + i] = out.plant.tau_B[i];
  r[33] = d.psi_d;
  for (int i = 0; i < 3; ++i) r[34 + i] = d.w_tilde_r_B[i];
  r[37] = math::tilt_angle(model::attitude_WB(x)) * 180.0 / math::kPi;
  r[38] = V;
  r[39] = d.sign_flipped ? 1.0 : 0.0;
  rows_.push_back(r);
}

void TrajectoryLog::write_csv(std::ostream& os) const {
  const auto& names = columns();
  for (int i = 0; i < kColumns; ++i) os << (i ? "," : "") << names[i];
  os << '\n';
  char buf[32];
  for (const Row& r : rows_) {
    for (int i = 0; i < kColumns; ++i) {
      std::snprintf(buf, sizeof(buf), "%.10g", r[i]);
      os << (i ? "," : "") << buf;
    }
    os << '\n';
  }
}

}  // namespace quadsim::sim
