// montecarlo/compare: the first sample's thrust in the per-run records (runs.initial_thrust, what the
// plant receives; lee_runs.f0, the law's f(0) before the actuator) against an independent computation of
// Lee's f = A · R e_z with A = −k_x e_x − k_v e_v + m g e_z (hover reference), written out here from the
// config's numbers: the hover start (f = m g exactly), a start above the reference where k_x asks for more
// than 1 g down (f < 0), and a handful of sampled starts of the study's distribution.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "quadsim/io/config.hpp"
#include "quadsim/montecarlo/compare.hpp"
#include "quadsim/montecarlo/batch.hpp"

using namespace quadsim;
using nlohmann::json;

namespace {

const std::string kSource = QUADSIM_SOURCE_DIR;

/// A shipped Lee comparison config with short RK4 flights and the given actuator.
json lee_doc(const std::string& file, const std::string& actuator) {
  json doc = io::load_config_document(kSource + "/configs/compare/" + file);
  doc["simulation"]["duration"] = 0.05;
  doc["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
  doc["controller"]["actuator"] = actuator;
  return doc;
}

montecarlo::CompareEntry entry(const json& doc, const std::string& name) {
  montecarlo::CompareEntry e;
  e.name = name;
  const io::Config cfg = io::parse_config(doc, name);
  e.model = std::make_shared<const sim::FlightModel>(cfg);
  e.resolved = io::to_json(cfg);
  return e;
}

/// Every run from position p, at rest, level (q = identity).
montecarlo::CompareSettings fixed_start(const Eigen::Vector3d& p, std::uint64_t n) {
  montecarlo::CompareSettings s;
  s.sampling.n = n;
  s.sampling.seed = 5;
  s.sampling.sampler.attitude = montecarlo::AttitudeDistribution::Fixed;
  s.sampling.sampler.fixed_attitude = math::Quat::Identity();
  s.sampling.sampler.position_min = p;
  s.sampling.sampler.position_max = p;
  s.sampling.sampler.velocity_radius = 0.0;
  s.sampling.sampler.body_rate_radius = 0.0;
  return s;
}

/// Lee's f(0) = A · R e_z for the hover reference at x_r with gains k_x, k_v, mass m, gravity g, written
/// out: R e_z is the third column of R(q) for q = (w, x, y, z).
double lee_f0(const sim::InitialStateConfig& c, const Eigen::Vector3d& x_r, double k_x, double k_v, double m,
              double g) {
  const Eigen::Vector3d A = -k_x * (c.position_W - x_r) - k_v * c.velocity_W + Eigen::Vector3d(0, 0, m * g);
  const double w = c.attitude_WB.w(), x = c.attitude_WB.x(), y = c.attitude_WB.y(), z = c.attitude_WB.z();
  const double s = 1.0 / (w * w + x * x + y * y + z * z);  // the law normalises q
  const Eigen::Vector3d b3(2 * (x * z + w * y) * s, 2 * (y * z - w * x) * s, 1 - 2 * (x * x + y * y) * s);
  return A.dot(b3);
}

json run(const json& doc, const montecarlo::CompareSettings& s) {
  const std::vector<montecarlo::CompareEntry> entries = {entry(doc, "lee")};
  return montecarlo::compare_report(entries, s, montecarlo::run_compare(entries, s, 1, false, nullptr))["configurations"][0];
}

}  // namespace

SCENARIO("the first sample's thrust per run is Lee's f = A . R e_z", "[compare][lee]") {
  const json vehicle = io::load_config_document(kSource + "/configs/vehicles/paper_simulation.json");
  const double m = vehicle["mass"], g = vehicle["gravity"];
  GIVEN("the hover start under the paper-scaled gains") {
    const montecarlo::CompareSettings s = fixed_start(Eigen::Vector3d::Zero(), 2);
    for (const char* actuator : {"ideal", "saturated"}) {
      const json c = run(lee_doc("lee.json", actuator), s);
      THEN(std::string("f(0) = m g, and the plant receives m g on every rotor (") + actuator + ")") {
        for (int i = 0; i < 2; ++i) {
          CHECK(c["lee_runs"]["f0"][i].get<double>() == m * g);  // exact: e_x = e_v = 0, b3 = e_z
          CHECK(c["runs"]["initial_thrust"][i].get<double>() == Approx(m * g).epsilon(1e-14));
          CHECK(c["runs"]["initial_rotors_at_zero"][i] == 0);
          CHECK(c["lee_runs"]["rotors_clipped0"][i] == 0);
        }
      }
    }
  }
  GIVEN("a level start at rest 1 m above the reference: k_x (24 N/m) asks for more than m g down") {
    const json ideal = lee_doc("lee.json", "ideal");
    const double k_x = 16.0 * m;  // the paper-scaled gain (configs/compare/lee.json gives none)
    const double expected = -k_x * 1.0 + m * g;
    const montecarlo::CompareSettings s = fixed_start(Eigen::Vector3d(0, 0, 1), 1);
    const json a = run(ideal, s), b = run(lee_doc("lee.json", "saturated"), s);
    THEN("f(0) < 0: the ideal actuator delivers it, the saturated one clips every rotor to zero") {
      REQUIRE(expected < 0);
      CHECK(a["lee_runs"]["f0"][0].get<double>() == Approx(expected).epsilon(1e-14));
      CHECK(a["runs"]["initial_thrust"][0].get<double>() == Approx(expected).epsilon(1e-14));
      CHECK(b["lee_runs"]["f0"][0].get<double>() == Approx(expected).epsilon(1e-14));
      // Level, b3_d = −e_z: the attitude error is the half turn, e_R = 0, and no torque lifts a rotor.
      CHECK(b["lee_runs"]["rotors_clipped0"][0] == 4);
      CHECK(b["lee_runs"]["rotors_clipped0_without_yaw"][0] == 4);
      CHECK(b["runs"]["initial_rotors_at_zero"][0] == 4);
      CHECK(b["runs"]["initial_thrust"][0].get<double>() == 0.0);
    }
  }
  GIVEN("a level start at the reference, at rest, 90° off in heading, under the RotorPy-tuned gains") {
    const json doc = lee_doc("lee_rotorpy.json", "saturated");
    const double k_R = doc["controller"]["k_R"], b = vehicle["thrust_coefficient"], kappa = vehicle["torque_coefficient"];
    montecarlo::CompareSettings s = fixed_start(Eigen::Vector3d::Zero(), 1);
    s.sampling.sampler.fixed_attitude = math::Quat(std::sqrt(0.5), 0, 0, std::sqrt(0.5));  // yaw +90°
    const json c = run(doc, s);
    // f = m g; e_R = sin 90° e_z, e_Ω = 0 and Ω_d = 0 (A is constant at rest), so M = (0, 0, −k_R) and
    // Ω_i² = f/(4b) + s_i M_z/(4κ) with s = (+1, −1, +1, −1): rotors 1 and 3 go negative iff k_R/(4κ) > f/(4b).
    THEN("the yaw torque alone clips two rotors; without it none is clipped") {
      REQUIRE(k_R / (4 * kappa) > m * g / (4 * b));  // the branch: the yaw demand exceeds the hover share
      CHECK(c["lee_runs"]["f0"][0].get<double>() == Approx(m * g).epsilon(1e-14));
      CHECK(c["lee_runs"]["rotors_clipped0"][0] == 2);
      CHECK(c["lee_runs"]["rotors_clipped0_without_yaw"][0] == 0);
      CHECK(c["runs"]["initial_rotors_at_zero"][0] == 2);
      // The saturated actuator delivers rotors 2 and 4 at Ω² = f/(4b) + k_R/(4κ), capped at Ω_max².
      const double w_max = vehicle["max_rotor_speed"];
      CHECK(c["runs"]["initial_thrust"][0].get<double>() ==
            Approx(2 * b * std::min(m * g / (4 * b) + k_R / (4 * kappa), w_max * w_max)).epsilon(1e-9));
    }
  }
  GIVEN("six starts of the study's distribution under the RotorPy-tuned config") {
    const json doc = lee_doc("lee_rotorpy.json", "ideal");
    const double k_x = doc["controller"]["k_x"], k_v = doc["controller"]["k_v"];
    montecarlo::CompareSettings s;
    s.sampling.n = 6;
    s.sampling.seed = 1;  // the study's sampler (montecarlo::default_study_sampler)
    const json c = run(doc, s), sat = run(lee_doc("lee_rotorpy.json", "saturated"), s);
    THEN("lee_runs.f0 and (ideal actuator) runs.initial_thrust equal the formula; signs of both kinds occur") {
      int negative = 0, positive = 0;
      for (std::size_t i = 0; i < 6; ++i) {
        const double f = lee_f0(montecarlo::initial_state_of(s.sampling, i), Eigen::Vector3d::Zero(), k_x, k_v, m, g);
        (f < 0 ? negative : positive) += 1;
        CHECK(c["lee_runs"]["f0"][i].get<double>() == Approx(f).epsilon(1e-12).margin(1e-12));
        CHECK(c["runs"]["initial_thrust"][i].get<double>() == Approx(f).epsilon(1e-12).margin(1e-12));
        CHECK(sat["lee_runs"]["f0"][i].get<double>() == Approx(f).epsilon(1e-12).margin(1e-12));
        // The flight's saturated actuator and the report's replay of the mixer clip the same rotors.
        CHECK(sat["runs"]["initial_rotors_at_zero"][i] == sat["lee_runs"]["rotors_clipped0"][i]);
        CHECK(sat["runs"]["initial_thrust"][i].get<double>() >= 0.0);
      }
      CHECK(negative > 0);  // the branch f(0) < 0 is among the sampled starts
      CHECK(positive > 0);
    }
  }
}

SCENARIO("each comparison configuration reports its recovery with the exact 95 % interval", "[compare]") {
  const json doc = lee_doc("lee.json", "saturated");
  const montecarlo::CompareSettings s = fixed_start(Eigen::Vector3d::Zero(), 3);
  const json c = run(doc, s);
  THEN("3 of 3 hover starts recover (0.05 s flights at the reference): [(0.025)^(1/3), 1]") {
    REQUIRE(c["recovered"] == 3);
    CHECK(c["recovered_interval_95"][0].get<double>() == Approx(std::pow(0.025, 1.0 / 3.0)).epsilon(1e-9));
    CHECK(c["recovered_interval_95"][1].get<double>() == 1.0);
  }
}
