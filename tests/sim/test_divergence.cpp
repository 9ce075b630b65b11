// sim::divergence_reason: the per-sample admissibility check (its one-pass fast path must not let a
// non-finite or out-of-bounds state through, and the slow path must name the reason).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>

#include "quadsim/sim/simulation.hpp"

using namespace quadsim;
using Eigen::Vector3d;

namespace {
model::StateVector state(const Vector3d& x, const Vector3d& v, const Vector3d& w) {
  return model::make_state(x, v, math::Quat(Eigen::AngleAxisd(0.4, Vector3d(1, -1, 2).normalized())), w);
}
std::string reason(const model::StateVector& s, const sim::DivergenceLimits& lim) {
  const char* r = sim::divergence_reason(s, lim);
  return r ? r : "";
}
}  // namespace

SCENARIO("divergence_reason accepts admissible states and names the first violated bound", "[sim][divergence]") {
  sim::DivergenceLimits lim;
  lim.max_position = 10.0;
  lim.max_velocity = 5.0;
  lim.max_body_rate = 20.0;
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");

  GIVEN("states inside the bounds, and exactly on them (bounds are inclusive)") {
    CHECK(reason(state(Vector3d(1, 2, 3), Vector3d(0.1, 0, -1), Vector3d(3, 2, 1)), lim).empty());
    CHECK(reason(state(Vector3d(0, 6, 8), Vector3d(3, 4, 0), Vector3d(0, 0, -20)), lim).empty());
  }
  GIVEN("a state just outside each bound") {
    CHECK(reason(state(Vector3d(0, 6, 8.0001), Vector3d::Zero(), Vector3d::Zero()), lim) ==
          "|x| exceeds simulation.divergence.max_position");
    CHECK(reason(state(Vector3d::Zero(), Vector3d(-3, 4.0001, 0), Vector3d::Zero()), lim) ==
          "|v| exceeds simulation.divergence.max_velocity");
    CHECK(reason(state(Vector3d::Zero(), Vector3d::Zero(), Vector3d(12, -16.0001, 0)), lim) ==
          "|w| exceeds simulation.divergence.max_body_rate");
  }
  GIVEN("a NaN or an infinity in any of the 13 components") {
    for (int i = 0; i < model::kStateSize; ++i) {
      for (double bad : {nan, inf, -inf}) {
        model::StateVector s = state(Vector3d(1, 2, 3), Vector3d(0.1, 0, -1), Vector3d(3, 2, 1));
        s[i] = bad;
        INFO("component " << i << " = " << bad);
        CHECK(reason(s, lim) == "state is not finite");
      }
    }
  }
  GIVEN("limits so large that their squares overflow") {
    sim::DivergenceLimits huge;
    huge.max_position = huge.max_velocity = huge.max_body_rate = 1e200;
    model::StateVector s = state(Vector3d(1e150, 0, 0), Vector3d::Zero(), Vector3d::Zero());
    THEN("a finite state passes and an infinite one is still caught") {
      CHECK(reason(s, huge).empty());
      s[1] = inf;
      CHECK(reason(s, huge) == "state is not finite");
    }
  }
}
