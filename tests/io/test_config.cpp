// Issue 8 (library level): the resolved config round-trips through to_json, every field is compared
// on the structs (not on to_json's own output), edit_distance, and the exact error path format.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <string>
#include <variant>

#include "../support/test_configs.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/model/vehicle_limits.hpp"

namespace fs = std::filesystem;
using namespace quadsim;
using nlohmann::json;

namespace {

std::vector<fs::path> shipped_configs() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(fs::path(QUADSIM_SOURCE_DIR) / "configs"))
    if (e.is_regular_file() && e.path().extension() == ".json") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

#define SAME(field) CHECK(a.field == b.field)
#define SAME_VEC(field) CHECK((a.field - b.field).norm() == 0.0)

void check_same_reference(const control::Reference& ra, const control::Reference& rb) {
  REQUIRE(ra.position().index() == rb.position().index());
  CHECK(ra.heading().psi0 == rb.heading().psi0);
  CHECK(ra.heading().rate == rb.heading().rate);
  std::visit(
      [&](const auto& a) {
        using G = std::decay_t<decltype(a)>;
        const G& b = std::get<G>(rb.position());
        if constexpr (std::is_same_v<G, control::HoverReference>) {
          SAME_VEC(position);
        } else if constexpr (std::is_same_v<G, control::VelocityStepsReference>) {
          SAME_VEC(x0);
          REQUIRE(a.levels.size() == b.levels.size());
          for (std::size_t i = 0; i < a.levels.size(); ++i) CHECK((a.levels[i] - b.levels[i]).norm() == 0.0);
          SAME(switch_times);
          SAME(rise_time);
        } else if constexpr (std::is_same_v<G, control::SineVelocityReference>) {
          SAME_VEC(x0);
          SAME_VEC(amplitude);
          SAME(frequency_hz);
          SAME(phase_rad);
        } else {
          SAME_VEC(x0);
          SAME(radius);
          SAME(angular_rate);
        }
      },
      ra.position());
}

/// Field-by-field equality of two resolved configs (the quaternion to 1 ulp-ish: it is renormalised).
void check_same(const io::Config& a, const io::Config& b) {
  SAME(vehicle.mass);
  SAME_VEC(vehicle.inertia);
  SAME(vehicle.gravity);
  SAME(vehicle.arm_length);
  SAME(vehicle.thrust_coefficient);
  SAME(vehicle.torque_coefficient);
  SAME(vehicle.rotor_inertia);
  SAME(vehicle.max_rotor_speed);
  SAME_VEC(initial_state.position_W);
  SAME_VEC(initial_state.velocity_W);
  SAME_VEC(initial_state.body_rate_B);
  CHECK((math::to_wxyz(a.initial_state.attitude_WB) - math::to_wxyz(b.initial_state.attitude_WB)).norm() < 1e-15);
  SAME(simulation.duration);
  SAME(simulation.output_rate_hz);
  SAME(simulation.integrator.type);
  if (a.simulation.integrator.type == io::IntegratorConfig::Type::Cvode) {
    SAME(simulation.integrator.cvode.method);
    SAME(simulation.integrator.cvode.rtol);
    SAME(simulation.integrator.cvode.atol);
    SAME(simulation.integrator.cvode.max_steps_per_period);
    SAME(simulation.integrator.cvode.initial_step);
    SAME(simulation.integrator.cvode.max_order);
    SAME(simulation.integrator.cvode.fixed_length_vector);
    SAME(simulation.integrator.cvode.nonlinear_conv_coef);
    SAME(simulation.integrator.cvode.eta_max_early_step);
    SAME(simulation.integrator.cvode.analytic_jacobian);
  } else {
    SAME(simulation.integrator.rk4_substeps);
  }
  SAME(simulation.divergence.max_position);
  SAME(simulation.divergence.max_velocity);
  SAME(simulation.divergence.max_body_rate);
  SAME(simulation.max_total_steps);
  SAME(controller.type);
  SAME(controller.rate_hz);
  if (a.controller.type == io::ControllerConfig::Type::OpenLoop) {
    SAME_VEC(controller.open_loop.rotor_speeds);
  } else {
    SAME(controller.kang.attitude_mode);
    SAME_VEC(controller.kang.K_v);
    SAME_VEC(controller.kang.K_x);
    SAME_VEC(controller.kang.K_i);
    SAME(controller.kang.k_q);
    SAME_VEC(controller.kang.K_omega);
    SAME(controller.kang.lambda_q);
    SAME(controller.kang.lambda_u);
    SAME(controller.kang.k_psi);
    SAME(controller.kang.actuator);
    SAME(dt_shaping.enabled);
    SAME(dt_shaping.a);
    SAME(dt_shaping.s0);
    SAME(dt_shaping.rate_matched);
  }
  check_same_reference(a.reference, b.reference);
  SAME(samples());
  SAME(output_every());
}

/// Both the in-memory document and its text must reproduce the config.
void check_round_trip(const io::Config& c) {
  const json j = io::to_json(c);
  check_same(c, io::parse_config(j, "round-trip"));
  check_same(c, io::parse_config(io::parse_json_text(j.dump(2)), "round-trip text"));
  CHECK(io::parse_config(j).notes.empty());
}

/// A document setting every key the parser knows to a non-default value (so a key that to_json drops
/// or parse_config ignores shows up in the field comparison).
json every_key_doc(const json& reference, const json& integrator) {
  json vehicle = testing::impl_vehicle_json();
  vehicle["gravity"] = 9.81;
  vehicle["description"] = "all keys";
  return {{"$schema", "schema/quadsim.config.schema.json"},
          {"description", "every key"},
          {"vehicle", vehicle},
          {"initial_state",
           {{"position", {1, 2, 3}},
            {"velocity", {0.1, -0.2, 0.3}},
            {"body_rate", {0.01, 0.02, -0.03}},
            {"attitude", {{"axis_angle", {{"axis", {1, 2, 3}}, {"angle_deg", 40}}}}}}},
          {"simulation",
           {{"duration", 2.5},
            {"output_rate_hz", 50},
            {"integrator", integrator},
            {"divergence", {{"max_position", 500}, {"max_velocity", 60}, {"max_body_rate", 700}}},
            {"max_total_steps", 123456}}},
          {"controller",
           {{"type", "kang"},
            {"rate_hz", 200},
            {"attitude_mode", "explicit"},
            {"K_v", {2.0, 2.1, 2.2}},
            {"K_x", {3.0, 3.1, 3.2}},
            {"K_i", {1.0, 1.1, 1.2}},
            {"k_q", 1.5},
            {"K_omega", {0.2, 0.21, 0.22}},
            {"lambda_q", 0.1},
            {"lambda_u", 0.3},
            {"k_psi", 1.5},
            {"actuator", "saturated"}}},
          {"reference", reference}};
}

json heading_dt() { return {{"psi0", 0.3}, {"rate", 0.1}}; }
json dt_json() { return {{"enabled", false}, {"a", 3.0}, {"s0", 9.0}, {"rate_matched", true}}; }

}  // namespace

TEST_CASE("every shipped config round-trips through to_json", "[io]") {
  const auto files = shipped_configs();
  REQUIRE(files.size() >= 5);
  for (const auto& f : files) {
    DYNAMIC_SECTION(f.filename().string()) {
      const io::Config c = io::load_config(f.string());
      CHECK(c.notes.empty());
      check_round_trip(c);
    }
  }
}

TEST_CASE("a config with every key set round-trips and each key reaches its field", "[io]") {
  const json cvode = {{"type", "cvode"}, {"method", "bdf"},          {"rtol", 1e-7},      {"atol", 1e-9},
                      {"max_steps_per_period", 777}, {"initial_step", 1e-5}, {"max_order", 4}, {"vector", "serial"}, {"nonlinear_conv_coef", 0.25}, {"eta_max_early_step", 6}, {"jacobian", "difference_quotient"}};
  const json rk4 = {{"type", "rk4"}, {"substeps", 7}};
  SECTION("velocity steps with cvode") {
    const json ref = {{"type", "velocity_steps"}, {"start_position", {1, 1, 1}},
                      {"levels", {{0, 0, 0}, {1, 0, 0}, {1, 0, 0.5}}}, {"switch_times", {0.5, 1.5}},
                      {"rise_time", 0.2}, {"heading", heading_dt()}, {"dt_shaping", dt_json()}};
    const io::Config c = io::parse_config(every_key_doc(ref, cvode));
    CHECK(c.vehicle.gravity == 9.81);
    CHECK(c.vehicle.rotor_inertia == 6e-5);
    CHECK(c.vehicle.max_rotor_speed == 1250.0);
    CHECK(c.initial_state.position_W == Eigen::Vector3d(1, 2, 3));
    CHECK(c.initial_state.velocity_W == Eigen::Vector3d(0.1, -0.2, 0.3));
    CHECK(c.initial_state.body_rate_B == Eigen::Vector3d(0.01, 0.02, -0.03));
    CHECK(c.simulation.duration == 2.5);
    CHECK(c.simulation.output_rate_hz == 50);
    CHECK(c.simulation.integrator.cvode.method == sim::CvodeSettings::Method::Bdf);
    CHECK(c.simulation.integrator.cvode.rtol == 1e-7);
    CHECK(c.simulation.integrator.cvode.atol == 1e-9);
    CHECK(c.simulation.integrator.cvode.max_steps_per_period == 777);
    CHECK(c.simulation.integrator.cvode.initial_step == 1e-5);
    CHECK(c.simulation.integrator.cvode.max_order == 4);
    CHECK_FALSE(c.simulation.integrator.cvode.fixed_length_vector);
    CHECK(c.simulation.integrator.cvode.nonlinear_conv_coef == 0.25);
    CHECK(c.simulation.integrator.cvode.eta_max_early_step == 6);
    CHECK_FALSE(c.simulation.integrator.cvode.analytic_jacobian);
    CHECK(c.simulation.divergence.max_position == 500);
    CHECK(c.simulation.divergence.max_velocity == 60);
    CHECK(c.simulation.divergence.max_body_rate == 700);
    CHECK(c.simulation.max_total_steps == 123456);
    CHECK(c.controller.rate_hz == 200);
    CHECK(c.controller.kang.attitude_mode == control::AttitudeMode::Explicit);
    CHECK(c.controller.kang.K_i == Eigen::Vector3d(1.0, 1.1, 1.2));
    CHECK(c.controller.kang.k_psi == 1.5);
    CHECK(c.controller.kang.actuator == control::Actuator::Saturated);
    CHECK(c.reference.heading().psi0 == 0.3);
    CHECK(c.reference.heading().rate == 0.1);
    CHECK_FALSE(c.dt_shaping.enabled);
    CHECK(c.dt_shaping.a == 3.0);
    CHECK(c.dt_shaping.s0 == 9.0);
    CHECK(c.dt_shaping.rate_matched);
    const auto& r = std::get<control::VelocityStepsReference>(c.reference.position());
    CHECK(r.x0 == Eigen::Vector3d(1, 1, 1));
    CHECK(r.rise_time == 0.2);
    CHECK(r.switch_times == std::vector<double>{0.5, 1.5});
    CHECK(c.samples() == 500);
    CHECK(c.output_every() == 4);
    check_round_trip(c);
  }
  SECTION("sine with rk4") {
    const json ref = {{"type", "sine_velocity"}, {"start_position", {0, 1, 0}}, {"amplitude", {1, 0.5, 0.1}},
                      {"frequency_hz", 0.3}, {"phase_rad", 0.7}, {"heading", heading_dt()}};
    const io::Config c = io::parse_config(every_key_doc(ref, rk4));
    CHECK(c.simulation.integrator.type == io::IntegratorConfig::Type::Rk4);
    CHECK(c.simulation.integrator.rk4_substeps == 7);
    const auto& r = std::get<control::SineVelocityReference>(c.reference.position());
    CHECK(r.phase_rad == 0.7);
    CHECK(r.frequency_hz == 0.3);
    CHECK(c.dt_shaping.s0 == 9.81);  // default: the vehicle's gravity
    check_round_trip(c);
  }
  SECTION("circle and hover") {
    const json circle = {{"type", "circle"}, {"start_position", {0, 0, 2}}, {"radius", 1.5}, {"angular_rate", -0.4}};
    const io::Config c = io::parse_config(every_key_doc(circle, cvode));
    CHECK(std::get<control::CircleReference>(c.reference.position()).angular_rate == -0.4);
    check_round_trip(c);
    const json hover = {{"type", "hover"}, {"position", {4, 5, 6}}};
    const io::Config h = io::parse_config(every_key_doc(hover, cvode));
    CHECK(std::get<control::HoverReference>(h.reference.position()).position == Eigen::Vector3d(4, 5, 6));
    check_round_trip(h);
  }
  SECTION("hover defaults to the initial position") {
    json doc = every_key_doc({{"type", "hover"}}, cvode);
    const io::Config h = io::parse_config(doc);
    CHECK(std::get<control::HoverReference>(h.reference.position()).position == Eigen::Vector3d(1, 2, 3));
    doc.erase("reference");
    const io::Config d = io::parse_config(doc);
    CHECK(std::get<control::HoverReference>(d.reference.position()).position == Eigen::Vector3d(1, 2, 3));
    check_round_trip(d);
  }
}

TEST_CASE("edit_distance is the Levenshtein distance", "[io]") {
  CHECK(io::edit_distance("", "") == 0);
  CHECK(io::edit_distance("abc", "") == 3);
  CHECK(io::edit_distance("", "abcd") == 4);
  CHECK(io::edit_distance("lambda_u", "lambda_u") == 0);
  CHECK(io::edit_distance("lamda_u", "lambda_u") == 1);
  CHECK(io::edit_distance("lambda_u", "lamda_u") == 1);
  CHECK(io::edit_distance("kitten", "sitting") == 3);
  CHECK(io::edit_distance("flaw", "lawn") == 2);
  CHECK(io::edit_distance("ab", "ba") == 2);  // a transposition is two edits (not Damerau)
  CHECK(io::edit_distance("K_v", "K_x") == 1);
  CHECK(io::edit_distance("intertia", "inertia") == 1);
}

TEST_CASE("ConfigError carries the path and the rule separately", "[io]") {
  const io::ConfigError e("vehicle.inertia[2]", "must be > 0 (got -0.036)");
  CHECK(std::string(e.what()) == "vehicle.inertia[2]: must be > 0 (got -0.036)");
  CHECK(e.path() == "vehicle.inertia[2]");
  CHECK(e.rule() == "must be > 0 (got -0.036)");
  const io::ConfigError s = e.with_source("config.json");
  CHECK(std::string(s.what()) == "config.json: vehicle.inertia[2]: must be > 0 (got -0.036)");
  CHECK(s.path() == "vehicle.inertia[2]");
  CHECK(std::string(io::ConfigError("", "malformed").what()) == "malformed");
}

namespace {
json good() {
  return testing::open_loop_json(testing::sim_vehicle_json(), {600, 600, 600, 600},
                                 {{"attitude", {{"quaternion", {1, 0, 0, 0}}}}}, 1.0, testing::cvode_json(1e-8, 1e-10));
}
/// The error of parsing `doc`, as (path, rule).
std::pair<std::string, std::string> error_of(const json& doc) {
  try {
    io::parse_config(doc, "t.json");
  } catch (const io::ConfigError& e) {
    return {e.path(), e.rule()};
  }
  FAIL("no ConfigError for " << doc.dump());
  return {};
}
}  // namespace

TEST_CASE("parse_config errors name the exact JSON path", "[io]") {
  REQUIRE_NOTHROW(io::parse_config(good()));
  json d = good();
  d["vehicle"]["inertia"][2] = -0.036;
  CHECK(error_of(d) == std::make_pair(std::string("vehicle.inertia[2]"), std::string("must be > 0 (got -0.036)")));

  d = good();
  d["bogus"] = 1;
  CHECK(error_of(d).first == "bogus");  // no leading dot at the top level

  d = good();
  d["initial_state"]["attitude"] = {{"axis_angle", {{"axis", {0, 0, 0}}, {"angle_deg", 1}}}};
  CHECK(error_of(d).first == "initial_state.attitude.axis_angle.axis");

  d = good();
  d["initial_state"]["attitude"] = json::object();
  CHECK(error_of(d).first == "initial_state.attitude");  // the object itself: no trailing dot

  d = good();
  d["reference"] = {{"type", "hover"}};
  CHECK(error_of(d).first == "reference");

  d = good();
  d["controller"] = {{"type", "kang"}, {"K_v", {1, 1, 1}}};
  d["reference"] = {{"type", "velocity_steps"}, {"levels", {{0, 0, 0}, {1, 0, "x"}}}, {"switch_times", {1}}};
  CHECK(error_of(d).first == "reference.levels[1][2]");

  d = good();
  d["controller"]["lamda_u"] = 1;
  const auto typo = error_of(d);
  CHECK(typo.first == "controller.lamda_u");
  CHECK(typo.second.find("unknown key") != std::string::npos);
  CHECK(typo.second.find("(known keys here: rate_hz, rotor_speeds, type)") != std::string::npos);

  CHECK(error_of(json::array()).first == "(top level)");
}

TEST_CASE("parse_json_text reports syntax errors with line and column and overflow with a path", "[io]") {
  auto message = [](const std::string& text) -> std::pair<std::string, std::string> {
    try {
      io::parse_json_text(text);
    } catch (const io::ConfigError& e) {
      return {e.path(), e.rule()};
    }
    return {"<no error>", ""};
  };
  const auto syntax = message("{\n  \"a\": 1\n  \"b\": 2\n}");
  CHECK(syntax.first.empty());
  CHECK(syntax.second.rfind("malformed JSON at line 3, column", 0) == 0);
  const auto ov = message("{\"vehicle\": {\"inertia\": [1, 2, 1e999]}}");
  CHECK(ov.first == "vehicle.inertia[2]");
  CHECK(ov.second.find("must be a finite number (got 1e999") != std::string::npos);
  CHECK(ov.second.find("line 1, column") != std::string::npos);
  CHECK(message("[[1], [2, -1e400]]").first == "[1][1]");
  CHECK(message("{\"a\": [{\"b\": 1}, {\"c\": 1E+999}]}").first == "a[1].c");
  CHECK(message("1e999").first == "(top level)");
  CHECK(message("{\"a\": {\"b\": 1, \"b\": 2}}").first == "a.b");
  CHECK(message("{\"a\": {\"b\": 1}, \"c\": {\"b\": 2}}").first == "<no error>");  // same key, other objects
  CHECK(message("[{\"b\": 1}, {\"b\": 2}]").first == "<no error>");
  CHECK(message("1e-999").first == "<no error>");  // underflow to 0 is a number
}

TEST_CASE("describe stays short for huge and deeply nested values", "[io]") {
  CHECK(io::describe(json(1.5)) == "1.5");
  CHECK(io::describe(json("abc")) == "\"abc\"");
  json deep = json::array();
  for (int i = 0; i < 200000; ++i) deep = json::array({std::move(deep)});
  const std::string d = io::describe(deep);
  CHECK(d.size() <= 60);
  CHECK(d.rfind("[[[[", 0) == 0);
  json d2 = good();
  d2["vehicle"]["mass"] = std::move(deep);
  CHECK(error_of(d2).first == "vehicle.mass");
  json big = json::array();
  for (int i = 0; i < 100000; ++i) big.push_back(i);
  CHECK(io::describe(big).size() <= 60);
  // A multi-byte character is never cut in half.
  std::string s;
  for (int i = 0; i < 40; ++i) s += "\xC3\xA9";  // é
  const std::string ds = io::describe(json(s));
  CHECK(ds.size() <= 60);
  CHECK_NOTHROW(json(ds).dump());  // valid UTF-8
}

TEST_CASE("CVODE defaults: tolerances, h0 by the sqrt(rtol) rule, fixed-length vector, convergence coefficient, CVODE's early-step growth", "[io]") {
  const json st = {{"attitude", {{"quaternion", {1, 0, 0, 0}}}}};
  const io::Config adams = io::parse_config(
      testing::open_loop_json(testing::sim_vehicle_json(), {500, 500, 500, 500}, st, 1.0, {{"type", "cvode"}}));
  const io::Config bdf = io::parse_config(testing::open_loop_json(
      testing::sim_vehicle_json(), {500, 500, 500, 500}, st, 1.0, {{"type", "cvode"}, {"method", "bdf"}, {"rtol", 1e-10}}));
  CHECK(adams.simulation.integrator.cvode.nonlinear_conv_coef == 0.1);
  CHECK(bdf.simulation.integrator.cvode.nonlinear_conv_coef == 0.1);
  CHECK(adams.simulation.integrator.cvode.eta_max_early_step == 10.0);
  CHECK(bdf.simulation.integrator.cvode.eta_max_early_step == 10.0);
  CHECK(bdf.simulation.integrator.cvode.analytic_jacobian);
  // Tolerances balanced for an O(1) state (docs/performance.md): rtol 1e-9, atol 2e-9.
  CHECK(adams.simulation.integrator.cvode.rtol == 1e-9);
  CHECK(adams.simulation.integrator.cvode.atol == 2e-9);
  CHECK(adams.simulation.integrator.cvode.initial_step == Approx(1e-5 * std::sqrt(1e-9 / 1e-8)));
  CHECK(bdf.simulation.integrator.cvode.initial_step == Approx(1e-6));
  CHECK(adams.simulation.integrator.cvode.fixed_length_vector);
}

TEST_CASE("A vehicle the rotors cannot lift, or with an inertia no rigid body has, is refused", "[io]") {
  json d = good();
  REQUIRE_NOTHROW(io::parse_config(d));  // the Table I vehicle: I_z = I_x + I_y exactly (a flat frame) is a rigid body's
  SECTION("max_rotor_speed 100 rad/s against a hover speed of 597 rad/s: thrust-to-weight 0.028") {
    d["vehicle"]["max_rotor_speed"] = 100.0;
    const auto [path, rule] = error_of(d);
    CHECK(path == "vehicle.max_rotor_speed");
    CHECK_THAT(rule, Catch::Contains("vehicle.mass") && Catch::Contains("thrust-to-weight") && Catch::Contains("<= 1"));
  }
  SECTION("a mass of 1e300 kg") {
    d["vehicle"]["mass"] = 1e300;
    CHECK(error_of(d).first == "vehicle.max_rotor_speed");
  }
  SECTION("thrust-to-weight exactly 1 (max_rotor_speed = the hover speed) cannot climb: refused; just above passes") {
    const double hover = std::sqrt(1.5 * 9.806 / (4 * 1.031e-5));
    d["vehicle"]["max_rotor_speed"] = hover * (1 - 1e-12);
    CHECK(error_of(d).first == "vehicle.max_rotor_speed");
    d["vehicle"]["max_rotor_speed"] = hover * 1.001;
    CHECK_NOTHROW(io::parse_config(d));
  }
  SECTION("no max_rotor_speed: nothing to check against (the ideal actuator needs none)") {
    d["vehicle"].erase("max_rotor_speed");
    CHECK_NOTHROW(io::parse_config(d));
  }
  SECTION("inertia [0.01, 0.01, 0.055]: I_x + I_y < I_z") {
    d["vehicle"]["inertia"] = {0.01, 0.01, 0.055};
    const auto [path, rule] = error_of(d);
    CHECK(path == "vehicle.inertia");
    CHECK_THAT(rule, Catch::Contains("triangle inequality"));
  }
  SECTION("inertia [0.05, 0.01, 0.03]: I_y + I_z < I_x, the other two orderings too") {
    d["vehicle"]["inertia"] = {0.05, 0.01, 0.03};
    CHECK(error_of(d).first == "vehicle.inertia");
    d["vehicle"]["inertia"] = {0.01, 0.05, 0.03};
    CHECK(error_of(d).first == "vehicle.inertia");
    d["vehicle"]["inertia"] = {0.03, 0.03, 0.055};  // the heavier user vehicle: a rigid body's
    CHECK_NOTHROW(io::parse_config(d));
  }
}

TEST_CASE("thrust_to_weight and the hover speed agree with their closed forms", "[io]") {
  model::VehicleParams v = testing::sim_vehicle();
  const double hover = std::sqrt(1.5 * 9.806 / (4 * 1.031e-5));  // 597.2 rad/s
  CHECK(v.hover_rotor_speed() == Approx(hover).epsilon(1e-14));
  CHECK(hover == Approx(597.2).margin(0.1));
  // 4 b W^2 / (m g) = (W / W_hover)^2
  CHECK(model::thrust_to_weight(v) == Approx((1250.0 / hover) * (1250.0 / hover)).epsilon(1e-14));
  CHECK(model::thrust_to_weight(v) == Approx(4.381).margin(0.001));
  v.mass = 3.0;  // twice the weight: half the ratio
  CHECK(model::thrust_to_weight(v) == Approx(4.381 / 2).margin(0.001));
  CHECK(model::inertia_is_rigid_body(Eigen::Vector3d(0.0181, 0.0181, 0.0362)));
  CHECK_FALSE(model::inertia_is_rigid_body(Eigen::Vector3d(0.01, 0.01, 0.055)));
}
