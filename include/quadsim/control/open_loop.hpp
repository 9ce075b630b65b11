// Open-loop controller: holds constant rotor speeds (plant validation, issue "foundation").
#pragma once

#include "quadsim/control/controller.hpp"
#include "quadsim/model/plant.hpp"

namespace quadsim::control {

/// Section `controller` with type "open_loop".
struct OpenLoopParams {
  Eigen::Vector4d rotor_speeds = Eigen::Vector4d::Zero();  ///< held Ω_i [rad/s], each ≥ 0
};

/// Holds constant rotor speeds, whatever the state: the plant checks fly it (no reference, no tracking).
class OpenLoopController {
 public:
  using Params = OpenLoopParams;
  using DiagnosticsType = Diagnostics;  ///< the generic diagnostics only (has_tracking false)
  /// No per-flight memory: the rotor speeds are held.
  struct State {};

  /// `rotor_speed` Ω_i [rad/s], each ≥ 0.
  OpenLoopController(const model::QuadrotorPlant& plant, const Eigen::Vector4d& rotor_speed);
  /// From a flight's context (control/controller.hpp): the plant; the reference is not used.
  OpenLoopController(const ControllerContext& ctx, const OpenLoopParams& params)
      : OpenLoopController(ctx.plant, params.rotor_speeds) {}

  State initial_state(const model::StateVector& /*x0*/, double /*t0*/) const { return {}; }

  /// Always succeeds; the command does not depend on the state.
  bool update(double /*t*/, const model::StateVector& /*x*/, State& /*state*/, ControlOutput& out,
              Diagnostics& diag) const {
    out = output_;
    diag = Diagnostics{};
    return true;
  }

 private:
  ControlOutput output_;
};

}  // namespace quadsim::control
