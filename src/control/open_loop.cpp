#include "quadsim/control/open_loop.hpp"

namespace quadsim::control {

OpenLoopController::OpenLoopController(const model::QuadrotorPlant& plant, const Eigen::Vector4d& rotor_speed) {
  output_.rotor_speed = rotor_speed;
  output_.rotor_speed_sq = rotor_speed.cwiseAbs2();
  output_.plant = plant.input_from_rotor_speeds(rotor_speed);
}

}  // namespace quadsim::control
