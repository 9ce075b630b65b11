// One flight with the claims monitor of its configuration, as `quadsim run` flies it (for tests that
// read the verdicts of single flights).
#pragma once

#include <memory>

#include "quadsim/io/config.hpp"
#include "quadsim/verify/checked_flight.hpp"

namespace quadsim::test {

using io::checked_model;  ///< the configuration's model with its claims monitor (io/config.hpp)

/// Flies c.initial_state with the claims monitor attached; `log` (optional) receives trajectory.csv's rows.
inline verify::CheckedFlight fly_checked(const io::Config& c, sim::TrajectoryLog* log = nullptr) {
  verify::CheckedSimulator s(checked_model(c));
  return s.fly(c.initial_state, log);
}

}  // namespace quadsim::test
