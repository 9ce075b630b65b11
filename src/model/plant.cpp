// SPEC.md §2: the continuous plant.
#include "quadsim/model/plant.hpp"

namespace quadsim::model {

QuadrotorPlant::QuadrotorPlant(const VehicleParams& vehicle)
    : vehicle_(vehicle), mixer_(vehicle), inertia_inv_(vehicle.inertia.cwiseInverse()) {}

void QuadrotorPlant::derivatives(const double* xp, const PlantInput& u, double* xdotp) const {
  Eigen::Map<const StateVector> x(xp);
  Eigen::Map<StateVector> xdot(xdotp);

  const math::Quat q = attitude_WB(x);
  const Eigen::Vector3d w = body_rate_B(x);

  position_W(xdot) = velocity_W(x);                                               // (6)
  velocity_W(xdot) = (u.f_t / vehicle_.mass) * math::body_z(q);                   // (7) [D1]
  xdot[StateIndex::kVelocity + 2] -= vehicle_.gravity;

  // (8): q̇ = ½ q ⊗ [0; ω]  ⇒  q̇0 = −½ qv·ω,  q̇v = ½ (q0 ω + qv × ω).
  const Eigen::Vector3d qv = q.vec();
  constexpr int iq = StateIndex::kQuaternion;
  xdot[iq] = -0.5 * qv.dot(w);
  xdot.segment<3>(iq + 1) = 0.5 * (q.w() * w + qv.cross(w));

  // (9),(10) [D2][D3]: I ω̇ = τ − ω × Iω − ω × h_r e_z.
  const Eigen::Vector3d Iw = vehicle_.inertia.cwiseProduct(w);
  const Eigen::Vector3d G_a(w.y() * u.h_r, -w.x() * u.h_r, 0.0);  // ω × (h_r e_z), written out
  body_rate_B(xdot) = inertia_inv_.cwiseProduct(u.tau_B - w.cross(Iw) - G_a);
}

PlantInput QuadrotorPlant::input_from_rotor_speeds(const Eigen::Vector4d& rotor_speed) const {
  const Eigen::Vector4d mu = mixer_.wrench(rotor_speed.cwiseAbs2());
  PlantInput u;
  u.tau_B = mu.head<3>();
  u.f_t = mu[3];
  u.h_r = rotor_momentum(vehicle_, rotor_speed);
  return u;
}

}  // namespace quadsim::model
