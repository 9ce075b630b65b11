// Issue 7's accuracy target as a regression test: the default CVODE configurations (the general
// default, what {"type": "cvode"} gets, and the default Monte-Carlo study's) stay within 1e-6 m and
// 1e-6 rad of a tight reference over whole closed-loop flights. The flights are runs 0..11 of the
// bench's random-attitude sampler (uniform SO(3); the same 12 as quadsim_bench's accuracy section),
// not picked ones. With the earlier default tolerances (rtol 1e-8, atol 1e-10) one of them is
// 1.23e-6 m off and this test fails (docs/performance.md, item 9).
#include <catch2/catch.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim//io/config.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/sampler.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/sim/trajectory_log.hpp"

using namespace quadsim;
using nlohmann::json;

namespace {

// The configuration of `document` with its integrator section replaced, logging every sample.
io::Config with_integrator(json document, const json& integrator) {
  document["simulation"]["integrator"] = integrator;
  document["simulation"]["output_rate_hz"] = document["controller"]["rate_hz"];
  return io::parse_config(document, "<test>");
}

sim::TrajectoryLog fly(const io::Config& c, const io::InitialStateConfig& x0) {
  sim::Simulator s(std::make_shared<const sim::FlightModel>(c));
  sim::TrajectoryLog log;
  const sim::FlightResult r = s.fly(x0, &log);
  REQUIRE(r.status == sim::FlightStatus::Ok);
  return log;
}

struct MaxError {
  double position_m = 0, attitude_rad = 0;
};

// Columns (TrajectoryLog contract): t, x,y,z (1..3), vx,vy,vz (4..6), qw,qx,qy,qz (7..10).
MaxError max_error(const sim::TrajectoryLog& a, const sim::TrajectoryLog& ref) {
  REQUIRE(a.rows().size() == ref.rows().size());
  MaxError e;
  for (std::size_t k = 0; k < a.rows().size(); ++k) {
    const auto& x = a.rows()[k];
    const auto& y = ref.rows()[k];
    e.position_m = std::max(e.position_m, std::hypot(x[1] - y[1], x[2] - y[2], x[3] - y[3]));
    // Rotation angle of q_ref* ⊗ q, the same for q and −q. From the product's vector part (not
    // from 1 − ⟨q, q_ref⟩², which cancels to ~1e-8 rad resolution at small angles).
    const Eigen::Quaterniond qa(x[7], x[8], x[9], x[10]), qr(y[7], y[8], y[9], y[10]);  // (w, x, y, z)
    const Eigen::Quaterniond d = qr.conjugate() * qa;
    e.attitude_rad = std::max(e.attitude_rad, 2.0 * std::atan2(d.vec().norm(), std::abs(d.w())));
  }
  return e;
}

}  // namespace

SCENARIO("The default CVODE configurations stay within 1e-6 of a tight reference over closed-loop flights",
         "[sim][accuracy]") {
  // The embedded default study supplies vehicle, controller and reference; its own integrator is the
  // study's default.
  const json study = json::parse(io::default_config_text());
  const io::Config general_cfg = with_integrator(study, {{"type", "cvode"}});
  const io::Config study_cfg = with_integrator(study, study["simulation"]["integrator"]);
  const io::Config ref_cfg =
      with_integrator(study, {{"type", "cvode"}, {"rtol", 1e-12}, {"atol", 1e-14}, {"initial_step", 0.0}});
  REQUIRE(general_cfg.simulation.integrator.cvode.rtol == sim::CvodeSettings{}.rtol);
  REQUIRE(study_cfg.simulation.integrator.cvode.eta_max_early_step == 4.0);

  // The bench's random-attitude sampler (quadsim_bench: ±1 m box, 1 m/s and 1 rad/s balls), seed 1.
  montecarlo::SamplerParams sp;
  sp.attitude = montecarlo::AttitudeDistribution::UniformSO3;
  sp.position_min = Eigen::Vector3d::Constant(-1.0);
  sp.position_max = Eigen::Vector3d::Constant(1.0);
  sp.velocity_radius = 1.0;
  sp.body_rate_radius = 1.0;
  for (std::uint64_t run = 0; run < 12; ++run) {
    const montecarlo::InitialCondition ic = montecarlo::sample_initial_condition(sp, 1, run);
    io::InitialStateConfig x0;
    x0.position_W = ic.position_W;
    x0.velocity_W = ic.velocity_W;
    x0.body_rate_B = ic.body_rate_B;
    x0.attitude_WB = ic.attitude_WB;
    GIVEN("random-attitude flight " + std::to_string(run) + " (10 s at 400 Hz) and its rtol 1e-12 reference") {
      const sim::TrajectoryLog ref = fly(ref_cfg, x0);
      WHEN("it is flown at the general default and at the study's setting") {
        const MaxError g = max_error(fly(general_cfg, x0), ref);
        const MaxError s = max_error(fly(study_cfg, x0), ref);
        THEN("every sample is within 1e-6 m and 1e-6 rad of the reference") {
          CHECK(g.position_m <= 1e-6);
          CHECK(g.attitude_rad <= 1e-6);
          CHECK(s.position_m <= 1e-6);
          CHECK(s.attitude_rad <= 1e-6);
          // Not trivially so: the flights are integration-limited, not exact.
          CHECK(g.position_m > 1e-9);
        }
      }
    }
  }
}
