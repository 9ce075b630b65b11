// What every controller is (LAYOUT "control/controller.hpp"): the interface the sampled loop flies.
//
// A controller C is an immutable parameter object; everything that changes during a flight lives in its
// per-run C::State, so one object serves every thread. The sampled loop (sim/simulation.cpp) is compiled
// once per controller (a std::variant, no virtual call per sample) and needs:
//   using Params = ...;            the config block it is built from (io parses and writes it)
//   using DiagnosticsType = ...;   control::Diagnostics or a type derived from it with the law's own
//                                  quantities (Kang: q̃, ω̃_r, e); law_columns(d) gives its trajectory columns
//   C(const ControllerContext&, const Params&);
//   State initial_state(const model::StateVector& x0, double t0) const;
//   bool update(double t, const model::StateVector& x, State&, ControlOutput&, DiagnosticsType&) const;
//       false: no command (the flight ends as a controller failure), `State` unchanged.
// Adding one: its files, one line in sim/controllers.hpp, its parse and write in io/controllers.hpp.
#pragma once

#include "quadsim/control/controller_io.hpp"
#include "quadsim/control/dt_shaping.hpp"
#include "quadsim/control/reference.hpp"
#include "quadsim/model/plant.hpp"

namespace quadsim::control {

/// What a flight gives every controller besides its own parameters. `plant` is the flight's shared,
/// immutable rigid-body plant (it outlives every controller built from it); the vehicle is plant.vehicle().
struct ControllerContext {
  const model::QuadrotorPlant& plant;
  const Reference& reference;     ///< what to track (section `reference`)
  const DtShapingParams& dt_shaping;  ///< reference.dt_shaping (the Kang controller's DT blend, SPEC §3)
  double period;                  ///< controller sample period T = 1/rate [s]
};

}  // namespace quadsim::control
