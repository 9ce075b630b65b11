// One Monte-Carlo flight from an explicit initial state (importance sampling, counterexample replay).
//
// fly_run (batch.hpp) flies run `index` of a study, whose initial state the sampler draws from
// (both defined in runner.cpp: fly_run is fly_state from initial_state_of)
// (config, seed, index). The importance sampler and the counterexample corpus fly initial states of
// their own choosing; fly_state records such a flight exactly as fly_run records a sampled one, so
// that fly_state(sim, initial_state_of(mc, i), i) == fly_run(sim, mc, i), field for field (tested).
#pragma once

#include <cstdint>

#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/sampler.hpp"

namespace quadsim::montecarlo {

/// The flight's initial state of a sampled initial condition (position [m], velocity [m/s], body rate
/// [rad/s], attitude q_WB copied as they are).
sim::InitialStateConfig to_initial_state(const InitialCondition& ic);

/// Flies from `x0` with `sim` and records the flight as fly_run does (status, claim outcomes, min ‖u_d‖,
/// min q̃0, assumptions, ...); `index` is only stored in the record. Never throws for a flight failure:
/// an exception of the flight is recorded as status "controller_failure" with its message, as in fly_run.
RunRecord fly_state(verify::CheckedSimulator& sim, const sim::InitialStateConfig& x0, std::uint64_t index = 0);

}  // namespace quadsim::montecarlo
