// What a controller sample produces — SPEC.md §4 (outputs of steps 3, 7, 9, 10, 11).
#pragma once

#include <Eigen/Dense>
#include <limits>

#include "quadsim/math/quaternion.hpp"
#include "quadsim/model/plant.hpp"

namespace quadsim::control {

/// The command held by the zero-order hold for one period.
struct ControlOutput {
  model::PlantInput plant;                                    ///< (f_t, τ_B, h_r) the plant receives
  Eigen::Vector4d rotor_speed = Eigen::Vector4d::Zero();      ///< Ω_i = sqrt(max(Ω_i², 0)) [rad/s]
  Eigen::Vector4d rotor_speed_sq = Eigen::Vector4d::Zero();   ///< commanded Ω_i² [rad²/s²] (may be < 0, ideal actuator)
};

/// Why a controller's update() returned false (the flight then ends with status controller_failure).
enum class ControllerFailure : unsigned char {
  None,              ///< update() succeeded
  ThrustBelowFloor,  ///< the desired thrust vector's norm (ud_norm) is below the law's floor: no direction
  HeadingUndefined,  ///< the desired body z axis is parallel to the heading direction: no desired yaw axis
};

/// The generic diagnostics of a sample, which every controller fills and the controller-independent
/// monitors and logs read (not used by the plant). A controller's own quantities (Kang's q̃, ω̃_r, e)
/// live in a type derived from this one beside that controller (its `DiagnosticsType`), reached through
/// a DetailRef by the observer that knows the controller.
struct Diagnostics {
  /// The tracking fields are set (x_d_W .. psi_d, u_d_W, ud_norm, w_tilde_B, attitude_error,
  /// rate_error): every closed-loop controller (Kang, Lee, PX4); false for the open loop.
  bool has_tracking = false;
  Eigen::Vector3d x_d_W = Eigen::Vector3d::Zero();   ///< desired position [m]
  Eigen::Vector3d v_d_W = Eigen::Vector3d::Zero();   ///< desired velocity [m/s]
  Eigen::Vector3d a_d_W = Eigen::Vector3d::Zero();   ///< desired acceleration [m/s²]
  Eigen::Vector3d j_d_W = Eigen::Vector3d::Zero();   ///< desired jerk x_d⁽³⁾ [m/s³]
  double psi_d = 0.0;                                ///< desired heading [rad]
  Eigen::Vector3d u_d_W = Eigen::Vector3d::Zero();   ///< desired thrust vector per unit mass (24)/(38) [m/s²]
  double ud_norm = 0.0;                              ///< ν = ‖u_d‖ [m/s²]
  Eigen::Vector3d w_tilde_B = Eigen::Vector3d::Zero();    ///< ω̃ = ω − ω_d [rad/s]
  /// The full attitude error against the desired attitude (n, ψ_d) as a rotation (NaN where undefined),
  /// its angle computed on demand: the per-sample monitor compares it without an atan2. Each controller's
  /// header says which desired attitude it is measured against.
  math::Quat attitude_error = math::Quat::Identity();
  /// Rotation angle of attitude_error [deg], NaN where undefined.
  double attitude_error_deg() const { return math::rotation_angle(attitude_error) * 180.0 / math::kPi; }
  double rate_error = 0.0;  ///< |ω − ω_d| against the same desired attitude [rad/s]
  /// Set by update() when it returns false: what stopped the law (None otherwise).
  ControllerFailure failure = ControllerFailure::None;
  /// The quantity that fell below its floor (ud_norm, or ‖b3_d × b1c‖ for HeadingUndefined) and the floor.
  double failure_value = 0.0, failure_floor = 0.0;
};

/// The controller-specific columns of trajectory.csv (qtilde0..3, wtr_x..z, qtilde_flip): an attitude
/// error quaternion in the law's own sign convention, the body-rate error against the law's reference
/// rate, and whether the law's sign rule flipped at the sample. NaN for a controller without such a law;
/// a controller's diagnostics type provides its own `law_columns()` (Kang: q̃ (12), ω̃_r, the flip).
struct LawColumns {
  Eigen::Vector4d attitude_error_wxyz = Eigen::Vector4d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d rate_error_B = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  ///< [rad/s]
  double sign_flipped = std::numeric_limits<double>::quiet_NaN();  ///< 1 flipped, 0 not, NaN no sign rule
};
/// The law columns of a controller without its own: all NaN. (Found by overload resolution on the
/// static type, so the sampled loop, compiled per controller, calls the controller's own overload.)
inline LawColumns law_columns(const Diagnostics&) { return {}; }

/// A typed, non-owning reference to a sample's diagnostics object, so that sim and the generic observers
/// pass a controller's own diagnostics along without knowing their type: get<T>() is the object if it is
/// a T (its static type where the reference was made), else nullptr. One pointer comparison, no RTTI.
class DetailRef {
 public:
  DetailRef() = default;
  template <class T>
  explicit DetailRef(const T& d) : ptr_(&d), tag_(&kTag<T>) {}
  template <class T>
  const T* get() const {
    return tag_ == &kTag<T> ? static_cast<const T*>(ptr_) : nullptr;
  }

 private:
  template <class T>
  static constexpr char kTag = 0;  // one object, so one address, per type
  const void* ptr_ = nullptr;
  const char* tag_ = nullptr;
};

}  // namespace quadsim::control
