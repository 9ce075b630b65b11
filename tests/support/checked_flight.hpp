// One flight with the claims monitor of its configuration, as `quadsim run` flies it (for tests that
// read the verdicts of single flights).
#pragma once

#include <memory>

#include "quadsim/io/config.hpp"
#include "quadsim/verify/checked_flight.hpp"

namespace quadsim::test {

/// The configuration's model with its claims monitor (ConfigError as `quadsim run` reports it).
inline std::shared_ptr<const verify::CheckedModel> checked_model(const io::Config& c) {
  return std::make_shared<const verify::CheckedModel>(c, c.checks);
}

/// Flies c.initial_state with the claims monitor attached; `log` (optional) receives trajectory.csv's rows.
inline verify::CheckedFlight fly_checked(const io::Config& c, sim::TrajectoryLog* log = nullptr) {
  verify::CheckedSimulator s(checked_model(c));
  return s.fly(c.initial_state, log);
}

}  // namespace quadsim::test
