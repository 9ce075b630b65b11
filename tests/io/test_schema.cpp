// Issue 8: configs/schema/quadsim.config.schema.json and the validator in src/io/config.cpp agree.
// Every shipped config passes both; documents using every key pass both and together exercise every
// property the schema declares; bad documents are rejected by both (negative controls); the rules
// the schema cannot express are listed and checked to be the parser's alone. The schema is assembled
// from one fragment per controller (tools/build_schema.py); the registry decides which fragments exist.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "../support/test_configs.hpp"
#include "json_schema.hpp"
#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim//montecarlo/batch.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/sim/controllers.hpp"

namespace fs = std::filesystem;
using namespace quadsim;
using nlohmann::json;
using P = json::json_pointer;

namespace {

const fs::path kSource = QUADSIM_SOURCE_DIR;

json read_json(const fs::path& p) { return io::parse_json_text(io::read_text_file(p.string())); }

testing::SchemaValidator& schema() {
  static testing::SchemaValidator v(read_json(kSource / "configs/schema/quadsim.config.schema.json"));
  return v;
}

std::string joined(const std::vector<std::string>& errors) {
  std::string s;
  for (const auto& e : errors) s += e + "\n";
  return s;
}

std::vector<fs::path> json_files(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".json") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

/// A valid Kang document (inline vehicle) to mutate.
json base() {
  return {{"vehicle", testing::sim_vehicle_json()},
          {"initial_state", {{"attitude", {{"quaternion", {1, 0, 0, 0}}}}}},
          {"simulation", {{"duration", 1.0}, {"output_rate_hz", 100}, {"integrator", testing::cvode_json(1e-8, 1e-10)}}},
          {"controller", {{"type", "kang"}, {"rate_hz", 400}}},
          {"reference", {{"type", "hover"}}}};
}
json with(json j, const std::string& at, const json& value) {
  j[P(at)] = value;
  return j;
}
json without(json j, const std::string& at) {
  const P p(at);
  j[p.parent_pointer()].erase(p.back());
  return j;
}

bool parser_accepts(const json& doc, std::string* why = nullptr) {
  try {
    io::parse_config(doc, "doc");
    io::parse_montecarlo(doc, io::parse_config(doc, "t").simulation.divergence);  // the `montecarlo` section is validated by the Monte-Carlo layer
    return true;
  } catch (const io::ConfigError& e) {
    if (why) *why = e.what();
    return false;
  }
}

/// Documents that between them set every key the parser reads (beyond what the shipped configs use).
std::vector<json> every_key_docs() {
  const json heading = {{"psi0", 0.2}, {"rate", 0.1}};
  const json dt = {{"enabled", true}, {"a", 2.5}, {"s0", 9.0}, {"rate_matched", true}};
  json full = base();
  full["$schema"] = "schema/quadsim.config.schema.json";
  full["description"] = "every key";
  full["vehicle"] = testing::impl_vehicle_json();
  full["vehicle"]["description"] = "impl";
  full["vehicle"]["rotor_dynamics"] = {{"enabled", true}, {"time_constant_up", 0.02}, {"time_constant_down", 0.03}};
  full["initial_state"] = {{"position", {1, 2, 3}},
                           {"velocity", {0, 0, 0}},
                           {"body_rate", {0, 0, 0}},
                           {"attitude", {{"axis_angle", {{"axis", {0, 1, 0}}, {"angle_deg", 20}}}}}};
  full["simulation"] = {{"duration", 1.0},
                        {"output_rate_hz", 100},
                        {"integrator",
                         {{"type", "cvode"}, {"method", "adams"}, {"rtol", 1e-8}, {"atol", 1e-10},
                          {"max_steps_per_period", 1000}, {"initial_step", 1e-4}, {"max_order", 10}, {"vector", "serial"}, {"nonlinear_conv_coef", 0.3}, {"eta_max_early_step", 5}, {"rotor_speed_tolerance_factor", 3}}},
                        {"divergence", {{"max_position", 1e3}, {"max_velocity", 1e2}, {"max_body_rate", 1e3}}},
                        {"max_total_steps", 100000}};
  full["controller"] = {{"type", "kang"},         {"rate_hz", 400},          {"attitude_mode", "paper"},
                        {"K_v", {2.5, 2.5, 2.5}}, {"K_x", {4, 4, 4}},        {"K_i", {1, 1, 1}},
                        {"k_q", 1.9},             {"K_omega", {0.2, 0.2, 0.2}}, {"lambda_q", 0.1},
                        {"lambda_u", 0.3},        {"k_psi", 2.0},            {"actuator", "saturated"}};
  full["checks"] = {{"lyapunov_Q", 0.5},          {"min_ud_norm", 0.2},         {"min_qtilde0", 0.1},
                    {"min_decay_rate", 0.1},       {"min_fit_r_squared", 0.5},   {"decay_envelope_factor", 5},
                    {"lyapunov_floor", 1e-7},      {"lyapunov_rise_tolerance", 0.02}, {"envelope_tolerance", 1e-5},
                    {"converged_position", 0.02},  {"converged_velocity", 0.02}, {"converged_attitude_deg", 2},
                    {"converged_body_rate", 0.02}, {"omega_bound_min_ud_norm", 0.1}, {"omega_bound_min_qtilde0", 0.05},
                    {"tracking", {{"settling_time", 4}, {"position", 0.3}, {"velocity", 0.4}}}};
  full["montecarlo"] = {{"n", 10}, {"seed", 3}, {"worst_runs", 2},
                        {"attitude", {{"distribution", "tilt_limited"}, {"min_tilt_deg", 10}, {"max_tilt_deg", 90}}},
                        {"position_min", {-1, -1, -1}}, {"position_max", {1, 1, 1}},
                        {"velocity_radius", 0.5}, {"body_rate_radius", 0.2},
                        {"velocity_min_radius", 0.1}, {"body_rate_min_radius", 0.05}};
  std::vector<json> docs;
  docs.push_back(with(full, "/checks/lyapunov_Q", json::array({1, 1, 1, 1, 1, 1, 1, 1, 1})));
  docs.push_back(with(full, "/montecarlo/attitude", {{"distribution", "fixed"}, {"quaternion", {1, 0, 0, 0}}}));
  docs.push_back(with(full, "/reference", {{"type", "hover"}, {"position", {0, 0, 1}}, {"heading", heading}, {"dt_shaping", dt}}));
  docs.push_back(with(full, "/reference",
                      {{"type", "velocity_steps"}, {"start_position", {0, 0, 0}}, {"levels", {{0, 0, 0}, {1, 0, 0}}},
                       {"switch_times", {0.5}}, {"rise_time", 0.1}, {"heading", heading}, {"dt_shaping", dt}}));
  docs.push_back(with(full, "/reference",
                      {{"type", "sine_velocity"}, {"start_position", {0, 0, 0}}, {"amplitude", {1, 0, 0}},
                       {"frequency_hz", 0.5}, {"phase_rad", 0.1}, {"heading", heading}, {"dt_shaping", dt}}));
  docs.push_back(with(full, "/reference",
                      {{"type", "circle"}, {"start_position", {0, 0, 0}}, {"radius", 1}, {"angular_rate", 0.5},
                       {"heading", heading}, {"dt_shaping", dt}}));
  docs.push_back(with(full, "/simulation/integrator",
                      {{"type", "cvode"}, {"method", "bdf"}, {"rtol", 1e-6}, {"atol", 1e-8},
                       {"max_steps_per_period", 500}, {"initial_step", 0}, {"max_order", 5}, {"vector", "fixed"}, {"nonlinear_conv_coef", 0.1}, {"eta_max_early_step", 10}, {"rotor_speed_tolerance_factor", 1}, {"jacobian", "difference_quotient"}}));
  docs.push_back(with(full, "/simulation/integrator", {{"type", "rk4"}, {"substeps", 4}}));
  json open = without(full, "/reference");
  open["controller"] = {{"type", "open_loop"}, {"rate_hz", 400}, {"rotor_speeds", {500, 500, 500, 500}}};
  open["initial_state"]["attitude"] = {{"quaternion", {1, 0, 0, 0}}};
  docs.push_back(open);
  // The Lee and PX4 controllers, every key (DT shaping is Kang's: off for them).
  json lee = with(full, "/reference", {{"type", "hover"}, {"position", {0, 0, 1}}, {"heading", heading}});
  lee["controller"] = {{"type", "lee"}, {"rate_hz", 400}, {"k_x", 24}, {"k_v", 8.4}, {"k_R", 2.0}, {"k_Omega", 0.6},
                       {"actuator", "saturated"}};
  docs.push_back(lee);
  json px4 = lee;
  px4["controller"] = {{"type", "px4"}, {"rate_hz", 400}, {"actuator", "ideal"}, {"MPC_TILTMAX_AIR", 45}};
  for (const char* k : {"MPC_XY_P", "MPC_Z_P", "MPC_XY_VEL_P_ACC", "MPC_XY_VEL_I_ACC", "MPC_XY_VEL_D_ACC", "MPC_Z_VEL_P_ACC",
                        "MPC_Z_VEL_I_ACC", "MPC_Z_VEL_D_ACC", "MPC_XY_VEL_MAX", "MPC_Z_VEL_MAX_UP", "MPC_Z_VEL_MAX_DN",
                        "MC_ROLL_P", "MC_PITCH_P", "MC_YAW_P", "MC_YAW_WEIGHT", "MC_ROLLRATE_P", "MC_ROLLRATE_I",
                        "MC_ROLLRATE_D", "MC_PITCHRATE_P", "MC_PITCHRATE_I", "MC_PITCHRATE_D", "MC_YAWRATE_P",
                        "MC_YAWRATE_I", "MC_YAWRATE_D"})
    px4["controller"][k] = 0.3;
  docs.push_back(px4);
  // The world (sim/world.hpp): every key of vehicle.frame/aerodynamics, environment, sensors, actuation,
  // model_error, and the lead term, in the forms each takes.
  json world = full;
  world["controller"]["attitude_mode"] = "transport";
  world["controller"]["K_omega_d"] = {0.01, 0.01, 0.01};
  world["vehicle"]["frame"] = "x";
  world["vehicle"]["aerodynamics"] = {{"enabled", true}, {"parasitic_drag", {0.01, 0.01, 0.02}}, {"rotor_drag_xy", 2e-4},
                                      {"rotor_drag_z", 1e-4}};
  world["environment"] = {{"seed", 5},
                          {"wind", {{"steady", {2, 1, 0}},
                                    {"dryden", {{"preset", "light"}, {"altitude", 10}, {"min_airspeed", 1.0}}},
                                    {"gusts", {{{"amplitude", {1, 0, 0}}, {"start", 0.2}, {"length", 0.3}, {"hold", true}}}}}},
                          {"ground", {{"height", -5}}}};
  const json channel = {{"noise_sigma", 0.01}, {"bias_sigma", 0.01}, {"bias_random_walk", 0.001}, {"latency", 0.005},
                        {"lowpass_time_constant", 0.01}, {"rate_hz", 100}};
  json density = channel;  // the other noise form
  density.erase("noise_sigma");
  density["noise_density"] = 0.001;
  world["sensors"] = {{"preset", "mocap"}, {"position", channel}, {"velocity", channel}, {"attitude", channel},
                      {"body_rate", density}};
  world["actuation"] = {{"latency", 0.004}};
  world["model_error"] = {{"mass", 1.05}, {"inertia", {0.9, 1.1}}, {"thrust_coefficient", 0.98},
                          {"torque_coefficient", {0.95, 1.05}}, {"arm_length", 1.02}};
  docs.push_back(world);
  docs.push_back(with(world, "/environment/wind/dryden", {{"w20", 5}, {"altitude", 20}}));
  docs.push_back(with(world, "/environment/wind/dryden", {{"sigma", {1, 1, 0.5}}, {"length_scale", {100, 100, 20}}}));
  return docs;
}

}  // namespace

TEST_CASE("every shipped config passes both the schema and the validator", "[io][schema]") {
  std::vector<fs::path> files = json_files(kSource / "configs");
  for (const auto& f : json_files(kSource / "configs/compare")) files.push_back(f);
  REQUIRE(files.size() >= 16);
  for (const auto& f : files) {
    DYNAMIC_SECTION(f.filename().string()) {
      const json raw = read_json(f);
      const auto errors = schema().validate(raw);
      INFO(joined(errors));
      CHECK(errors.empty());
      io::Config c;
      REQUIRE_NOTHROW(c = io::load_config(f.string()));
      // The resolved form (every key explicit) is a valid document too.
      const auto resolved_errors = schema().validate(io::to_json(c));
      INFO(joined(resolved_errors));
      CHECK(resolved_errors.empty());
    }
  }
  for (const auto& f : json_files(kSource / "configs/vehicles")) {
    DYNAMIC_SECTION("vehicle " << f.filename().string()) {
      const json vehicle = read_json(f);
      const auto errors = schema().validate(vehicle, "#/$defs/vehicle");
      INFO(joined(errors));
      CHECK(errors.empty());
      std::string why;
      CHECK(parser_accepts(with(base(), "/vehicle", vehicle), &why));
      INFO(why);
    }
  }
}

TEST_CASE("documents using every key pass both and cover every schema property", "[io][schema]") {
  // A fresh validator: only these valid documents count towards the coverage.
  testing::SchemaValidator local(read_json(kSource / "configs/schema/quadsim.config.schema.json"));
  for (const json& doc : every_key_docs()) {
    const auto errors = local.validate(doc);
    INFO(doc.dump(1) << "\n" << joined(errors));
    CHECK(errors.empty());
    std::string why;
    CHECK(parser_accepts(doc, &why));
    INFO(why);
  }
  for (const auto& f : json_files(kSource / "configs")) CHECK(local.validate(read_json(f)).empty());
  // Every property the schema declares was set by a document both accept (so the schema has no key
  // the parser would reject) -- except the two sections another issue is adding right now.
  const std::set<std::string> pending = {"#/checks", "#/montecarlo"};
  const auto declared = local.declared_properties();
  CHECK(declared.size() > 80);
  for (const auto& p : declared) {
    if (pending.count(p)) continue;
    INFO("schema property never exercised by a valid document: " << p);
    CHECK(local.used_properties().count(p) == 1);
  }
}

TEST_CASE("bad documents are rejected by both the schema and the validator", "[io][schema]") {
  struct Bad {
    const char* name;
    json doc;
  };
  const json b = base();
  json open = without(b, "/reference");
  open["controller"] = {{"type", "open_loop"}, {"rotor_speeds", {1, 1, 1, 1}}};
  const std::vector<Bad> cases = {
      {"unknown top-level key", with(b, "/outputs", json::object())},
      {"typo lamda_u", with(b, "/controller/lamda_u", 0.3)},
      {"typo in vehicle", with(b, "/vehicle/inertial", {1, 1, 1})},
      {"typo in integrator", with(b, "/simulation/integrator/rtoll", 1e-8)},
      {"typo in dt_shaping", with(b, "/reference/dt_shaping", {{"enable", true}})},
      {"missing mass", without(b, "/vehicle/mass")},
      {"missing controller", without(b, "/controller")},
      {"missing controller type", without(b, "/controller/type")},
      {"string for a number", with(b, "/vehicle/mass", "1.5")},
      {"number for an array", with(b, "/vehicle/inertia", 0.02)},
      {"inertia of 2", with(b, "/vehicle/inertia", {1, 1})},
      {"quaternion of 3", with(b, "/initial_state/attitude/quaternion", {1, 0, 0})},
      {"both attitude forms", with(b, "/initial_state/attitude/axis_angle", {{"axis", {1, 0, 0}}, {"angle_deg", 1}})},
      {"mass zero", with(b, "/vehicle/mass", 0)},
      {"inertia negative", with(b, "/vehicle/inertia/2", -0.036)},
      {"rotor inertia negative", with(b, "/vehicle/rotor_inertia", -1)},
      {"rotor lag time constant zero", with(b, "/vehicle/rotor_dynamics", {{"time_constant_up", 0}})},
      {"rotor lag typo", with(b, "/vehicle/rotor_dynamics", {{"time_constant_upp", 0.02}})},
      {"rotor lag enabled as number", with(b, "/vehicle/rotor_dynamics", {{"enabled", 1}, {"time_constant_up", 0.02}})},
      {"duration too long", with(b, "/simulation/duration", 2e5)},
      {"rate_hz too high", with(b, "/controller/rate_hz", 2e5)},
      {"rtol too large", with(b, "/simulation/integrator/rtol", 0.1)},
      {"atol zero", with(b, "/simulation/integrator/atol", 0)},
      {"bdf max order 6", with(with(b, "/simulation/integrator/method", "bdf"), "/simulation/integrator/max_order", 6)},
      {"fractional step budget", with(b, "/simulation/integrator/max_steps_per_period", 10.5)},
      {"rk4 with rtol", with(b, "/simulation/integrator", {{"type", "rk4"}, {"rtol", 1e-8}})},
      {"rk4 substeps zero", with(b, "/simulation/integrator", {{"type", "rk4"}, {"substeps", 0}})},
      {"unknown integrator", with(b, "/simulation/integrator/type", "euler")},
      {"unknown attitude mode", with(b, "/controller/attitude_mode", "fast")},
      {"K_v negative", with(b, "/controller/K_v", {-1, 2.5, 2.5})},
      {"K_i negative", with(b, "/controller/K_i", {-1, -1, -1})},
      {"kang key on open loop", with(open, "/controller/K_v", {1, 1, 1})},
      {"rotor speed negative", with(open, "/controller/rotor_speeds/0", -1)},
      {"rotor speeds of 3", with(open, "/controller/rotor_speeds", {1, 1, 1})},
      {"circle without radius", with(b, "/reference", {{"type", "circle"}, {"angular_rate", 1}})},
      {"sine key on hover", with(b, "/reference/amplitude", {1, 0, 0})},
      {"levels without type", with(b, "/reference", {{"levels", {{0, 0, 0}}}})},
      {"empty levels", with(b, "/reference", {{"type", "velocity_steps"}, {"levels", json::array()}})},
      {"negative switch time",
       with(b, "/reference", {{"type", "velocity_steps"}, {"levels", {{0, 0, 0}, {1, 0, 0}}}, {"switch_times", {-1}}})},
      {"dt_shaping enabled as number", with(b, "/reference/dt_shaping", {{"enabled", 1}})},
      {"heading psi0 as string", with(b, "/reference/heading", {{"psi0", "0"}})},
      {"top level array", json::array()},
      {"vehicle as number", with(b, "/vehicle", 3)},
      {"typo in checks", with(b, "/checks", {{"min_ud_nrom", 0.1}})},
      {"min_qtilde0 above 1", with(b, "/checks", {{"min_qtilde0", 1.5}})},
      {"negative lyapunov floor", with(b, "/checks", {{"lyapunov_floor", -1}})},
      {"montecarlo n zero", with(b, "/montecarlo", {{"n", 0}})},
      {"typo in montecarlo", with(b, "/montecarlo", {{"body_rate_radus", 0.5}})},
      {"negative velocity radius", with(b, "/montecarlo", {{"velocity_radius", -1}})},
      {"unknown distribution", with(b, "/montecarlo", {{"attitude", {{"distribution", "gaussian"}}}})},
  };
  for (const Bad& c : cases) {
    DYNAMIC_SECTION(c.name) {
      INFO(c.doc.dump());
      CHECK_FALSE(schema().validate(c.doc).empty());
      CHECK_FALSE(parser_accepts(c.doc));
    }
  }
}

TEST_CASE("edge values are accepted by both the schema and the validator", "[io][schema]") {
  const json b = base();
  const std::vector<json> cases = {
      with(b, "/controller/lambda_u", 0),
      with(b, "/controller/k_psi", 0),
      with(b, "/vehicle/rotor_inertia", 0),
      with(b, "/simulation/integrator/max_steps_per_period", 10.0),  // an integral float is an integer
      with(b, "/simulation/integrator/rtol", 1e-2),
      with(b, "/simulation/integrator/atol", 1.0),
      with(b, "/simulation/duration", 1e5),
      with(b, "/reference", json::object()),  // hover by default
      with(b, "/simulation/integrator", json::object()),
      with(b, "/reference", {{"type", "velocity_steps"}, {"levels", {{1, 0, 0}}}}),
  };
  for (const json& doc : cases) {
    INFO(doc.dump());
    const auto errors = schema().validate(doc);
    INFO(joined(errors));
    CHECK(errors.empty());
    std::string why;
    CHECK(parser_accepts(doc, &why));
    INFO(why);
  }
}

TEST_CASE("the cross-field rules the schema cannot express are enforced by the validator alone", "[io][schema]") {
  // Listed in the schema's description; each passes the schema and fails the parser.
  const json b = base();
  json open = without(b, "/reference");
  open["controller"] = {{"type", "open_loop"}, {"rotor_speeds", {1, 1, 1, 1}}};
  const std::vector<std::pair<const char*, json>> cases = {
      {"output rate not a divisor", with(b, "/simulation/output_rate_hz", 150)},
      {"duration not whole periods", with(b, "/simulation/duration", 1.0001)},
      {"K_i beyond Hurwitz", with(b, "/controller/K_i", {20, 20, 20})},
      {"K_i mixed zero", with(b, "/controller/K_i", {1, 0, 1})},
      {"saturated without max rotor speed",
       with(without(b, "/vehicle/max_rotor_speed"), "/controller/actuator", "saturated")},
      {"reference with open loop", with(open, "/reference", json::object())},
      {"switch times count", with(b, "/reference", {{"type", "velocity_steps"}, {"levels", {{0, 0, 0}, {1, 0, 0}}}})},
      {"zero quaternion", with(b, "/initial_state/attitude/quaternion", {0, 0, 0, 0})},
      {"zero axis", with(b, "/initial_state/attitude", {{"axis_angle", {{"axis", {0, 0, 0}}, {"angle_deg", 1}}}})},
  };
  for (const auto& [name, doc] : cases) {
    INFO(name << ": " << doc.dump());
    CHECK(schema().validate(doc).empty());
    CHECK_FALSE(parser_accepts(doc));
  }
}

TEST_CASE("the schema validator itself rejects what it should", "[io][schema]") {
  testing::SchemaValidator v(json{{"type", "object"},
                                  {"properties",
                                   {{"n", {{"type", "integer"}, {"minimum", 1}, {"maximum", 3}}},
                                    {"x", {{"type", "number"}, {"exclusiveMinimum", 0}}},
                                    {"e", {{"enum", {"a", "b"}}}},
                                    {"v", {{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 2}, {"maxItems", 2}}},
                                    {"o", {{"oneOf", {{{"type", "string"}}, {{"type", "number"}}}}}}}},
                                  {"required", {"n"}},
                                  {"additionalProperties", false}});
  CHECK(v.validate({{"n", 2}, {"x", 0.1}, {"e", "a"}, {"v", {1, 2}}, {"o", "s"}}).empty());
  CHECK(v.validate({{"n", 2.0}}).empty());
  CHECK_FALSE(v.validate({{"n", 2.5}}).empty());
  CHECK_FALSE(v.validate({{"n", 0}}).empty());
  CHECK_FALSE(v.validate({{"n", 4}}).empty());
  CHECK_FALSE(v.validate({{"n", "2"}}).empty());
  CHECK_FALSE(v.validate(json::object()).empty());
  CHECK_FALSE(v.validate({{"n", 2}, {"x", 0}}).empty());
  CHECK_FALSE(v.validate({{"n", 2}, {"e", "c"}}).empty());
  CHECK_FALSE(v.validate({{"n", 2}, {"v", {1}}}).empty());
  CHECK_FALSE(v.validate({{"n", 2}, {"v", {1, 2, 3}}}).empty());
  CHECK_FALSE(v.validate({{"n", 2}, {"v", {1, "2"}}}).empty());
  CHECK_FALSE(v.validate({{"n", 2}, {"o", true}}).empty());
  CHECK_FALSE(v.validate({{"n", 2}, {"extra", 1}}).empty());
  CHECK_THROWS(testing::SchemaValidator(json{{"pattern", "x"}}));  // unsupported keyword
  CHECK_THROWS(testing::SchemaValidator(json{{"$ref", "#/$defs/missing"}}));
}

TEST_CASE("each registered controller has its schema fragment, and there is no other", "[io][schema]") {
  // The registry (sim/controllers.hpp) is the one list of controllers; tools/build_schema.py assembles
  // whatever fragments it finds, so a missing or stray fragment would otherwise go unnoticed.
#define QUADSIM_CONTROLLER_SPELLING_(E, name, C, S) #name,
  const std::set<std::string> registered = {QUADSIM_FOR_EACH_CONTROLLER(QUADSIM_CONTROLLER_SPELLING_)};
#undef QUADSIM_CONTROLLER_SPELLING_
  const std::string suffix = ".schema.json";
  const fs::path dir = kSource / "configs/schema/controllers";
  std::set<std::string> fragments;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const bool fragment = name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
    // The tool skips other files, so a misnamed fragment (kang.json) would silently drop out.
    INFO(e.path().string() << ": not a <controller.type>" << suffix << " fragment");
    CHECK(fragment);
    if (fragment) fragments.insert(name.substr(0, name.size() - suffix.size()));
  }
  for (const auto& r : registered) {
    INFO("controller '" << r << "' is registered in include/quadsim/sim/controllers.hpp but " << (dir / (r + suffix)).string()
                        << " is missing (write it, then run tools/build_schema.py)");
    CHECK(fragments.count(r) == 1);
  }
  for (const auto& f : fragments) {
    INFO((dir / (f + suffix)).string() << " is a fragment for controller '" << f
                                       << "', which include/quadsim/sim/controllers.hpp does not register");
    CHECK(registered.count(f) == 1);
  }
  // And the assembled schema offers exactly these (tools/build_schema.py --check ties it to the fragments).
  const json assembled = read_json(kSource / "configs/schema/quadsim.config.schema.json");
  std::set<std::string> offered;
  for (const json& branch : assembled.at(P("/$defs/controller/oneOf")))
    for (const json& t : branch.at(P("/properties/type/enum"))) offered.insert(t.get<std::string>());
  CHECK(offered == registered);
}
