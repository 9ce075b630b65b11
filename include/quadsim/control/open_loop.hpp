// Open-loop controller: holds constant rotor speeds (plant validation, issue "foundation").
#pragma once

#include "quadsim/control/controller_io.hpp"
#include "quadsim/model/plant.hpp"

namespace quadsim::control {

class OpenLoopController {
 public:
  struct State {};

  /// `rotor_speed` Ω_i [rad/s], each ≥ 0.
  OpenLoopController(const model::QuadrotorPlant& plant, const Eigen::Vector4d& rotor_speed);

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
