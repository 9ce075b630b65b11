// The sampled loop's contract with its observers (sim/observer.hpp) and FlightModel's copy safety
// (issue 16): every sample reaches every observer in order, a controller failure and the flight's end
// are reported once, and a copy of a model flies exactly like the original after the original is gone.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <sstream>
#include <vector>

#include "../support/checked_flight.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/sim/simulation.hpp"

using namespace quadsim;
using nlohmann::json;

namespace {

/// Records what the loop told it.
struct Recorder final : sim::FlightObserver {
  std::vector<double> t;
  std::vector<bool> applied;
  int failures = 0, finishes = 0, order_violations = 0;
  double t_failure = NAN;
  sim::FlightStatus status = sim::FlightStatus::Ok;
  std::vector<const Recorder*>* calls = nullptr;  ///< shared call log: who was called, in order
  void on_sample(const sim::Sample& s) override {
    if (!t.empty() && !(s.t > t.back())) ++order_violations;
    t.push_back(s.t);
    applied.push_back(s.applied);
    if (calls) calls->push_back(this);
  }
  void on_controller_failure(double time, const control::Diagnostics&) override {
    ++failures;
    t_failure = time;
  }
  void on_finish(const sim::FlightResult& r) override {
    ++finishes;
    status = r.status;
  }
};

io::Config shipped(const std::string& name) {
  return io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/" + name);
}

}  // namespace

SCENARIO("Every observer sees every sample in order, the final one unapplied, and the end once", "[sim][observer]") {
  GIVEN("the 30° recovery shortened to 0.5 s (200 samples at 400 Hz) and two observers") {
    io::Config c = shipped("tilt30_recovery.json");
    c.simulation.duration = 0.5;
    const long N = c.samples();
    REQUIRE(N == 200);
    sim::Simulator s(std::make_shared<const sim::FlightModel>(c));
    std::vector<const Recorder*> calls;
    Recorder a, b;
    a.calls = b.calls = &calls;
    WHEN("it is flown") {
      const sim::FlightResult r = s.fly(c.initial_state, nullptr, {&a, &b});
      THEN("each saw samples k T for k = 0..N, strictly increasing, only the last unapplied") {
        REQUIRE(r.status == sim::FlightStatus::Ok);
        REQUIRE(a.t.size() == static_cast<std::size_t>(N + 1));
        CHECK(a.order_violations == 0);
        for (long k = 0; k <= N; ++k) CHECK(a.t[k] == k * (1.0 / c.controller.rate_hz));  // t_k = k T, as the loop computes it
        for (long k = 0; k < N; ++k) CHECK(a.applied[k]);
        CHECK_FALSE(a.applied[N]);
        CHECK(b.t == a.t);
        CHECK(a.finishes == 1);
        CHECK(b.finishes == 1);
        CHECK(a.failures == 0);
      }
      THEN("they are called in the order given, a before b at every sample") {
        REQUIRE(calls.size() == 2 * a.t.size());
        bool alternates = true;
        for (std::size_t i = 0; i < calls.size(); ++i) alternates = alternates && calls[i] == (i % 2 ? &b : &a);
        CHECK(alternates);
      }
    }
  }
}

SCENARIO("A controller failure is reported to the observers instead of a sample, then the end", "[sim][observer]") {
  GIVEN("a Kang flight whose desired thrust vanishes at once: hover reference with gravity cancelled by a downward "
        "reference acceleration is not expressible, so use a zero-gravity vehicle at rest on its reference") {
    io::Config c = shipped("tilt30_recovery.json");
    c.simulation.duration = 0.5;
    c.vehicle.gravity = 0.0;                             // u_d = ẍ_d + g e_z − K e = 0 at the reference
    c.initial_state.attitude_WB = math::Quat::Identity();
    c.initial_state.position_W.setZero();
    c.initial_state.velocity_W.setZero();
    c.initial_state.body_rate_B.setZero();
    c.dt_shaping.enabled = false;
    c.reference = control::Reference{control::HoverReference{Eigen::Vector3d::Zero()}};
    sim::Simulator s(std::make_shared<const sim::FlightModel>(c));
    Recorder a;
    const sim::FlightResult r = s.fly(c.initial_state, nullptr, {&a});
    THEN("the flight ends controller_failure at t = 0, with no sample and one failure reported") {
      REQUIRE(r.status == sim::FlightStatus::ControllerFailure);
      CHECK(a.failures == 1);
      CHECK(a.t_failure == 0.0);
      CHECK(a.t.empty());
      CHECK(a.finishes == 1);
      CHECK(a.status == sim::FlightStatus::ControllerFailure);
    }
  }
}

SCENARIO("A copy of a FlightModel flies bit-identically after the original is destroyed", "[sim][model]") {
  GIVEN("a Kang model (its controller points to the rigid-body plant) and an open-loop model") {
    for (const char* name : {"tilt30_recovery.json", "open_loop_tumble.json"}) {
      io::Config c = shipped(name);
      c.simulation.duration = 1.0;
      auto original = std::make_unique<sim::FlightModel>(c);
      sim::TrajectoryLog log_original;
      sim::Simulator(std::make_shared<const sim::FlightModel>(*original)).fly(c.initial_state, &log_original);
      auto copy = std::make_shared<const sim::FlightModel>(*original);
      CHECK(&copy->plant() == &original->plant());  // shared, not copied: what the controllers point to stays
      original.reset();  // a controller pointing into the original's plant would now dangle
      sim::TrajectoryLog log_copy;
      sim::Simulator(copy).fly(c.initial_state, &log_copy);
      std::ostringstream a, b;
      log_original.write_csv(a);
      log_copy.write_csv(b);
      INFO(name);
      REQUIRE(log_copy.rows().size() == static_cast<std::size_t>(c.samples() / c.output_every() + 1));
      CHECK(a.str() == b.str());
    }
  }
}

SCENARIO("The claims monitor is an observer: its V fills the log's V column, and plain sim logs none",
         "[sim][observer][verify]") {
  io::Config c = shipped("tilt30_recovery.json");
  c.simulation.duration = 0.5;
  sim::TrajectoryLog checked_log, plain_log;
  const verify::CheckedFlight f = test::fly_checked(c, &checked_log);
  sim::Simulator(std::make_shared<const sim::FlightModel>(c)).fly(c.initial_state, &plain_log);
  REQUIRE(f.monitor);
  const int V = sim::TrajectoryLog::kColumns - 2;  // the "V" column
  REQUIRE(std::string(sim::TrajectoryLog::columns()[V]) == "V");
  REQUIRE(checked_log.rows().size() == plain_log.rows().size());
  // V(0) from the monitor's own result, and every logged V finite and positive; without a monitor NaN.
  CHECK(checked_log.rows().front()[V] == f.monitor->V0);
  bool all_finite = true, all_nan = true;
  for (std::size_t i = 0; i < checked_log.rows().size(); ++i) {
    all_finite = all_finite && std::isfinite(checked_log.rows()[i][V]) && checked_log.rows()[i][V] > 0;
    all_nan = all_nan && std::isnan(plain_log.rows()[i][V]);
  }
  CHECK(all_finite);
  CHECK(all_nan);
}
