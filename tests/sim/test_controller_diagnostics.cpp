// Generic and controller-specific diagnostics (issue 16): sim passes a controller's own diagnostics
// (Kang's q̃, ω̃_r, e) to the observers through a typed reference without knowing them, the Kang claims
// monitor reads them from there, and trajectory.csv's law columns come from the controller's own type.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadsim/control/kang_controller.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/verify/checked_flight.hpp"

using namespace quadsim;

namespace {

io::Config shipped(const std::string& name) {
  return io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/" + name);
}

/// What the observers were handed: whether each sample's detail is Kang's, and Kang's q̃0 if so.
struct DetailRecorder final : sim::FlightObserver {
  int samples = 0, kang = 0, same_object = 0;
  std::vector<double> qtilde0;
  void on_sample(const sim::Sample& s) override {
    ++samples;
    if (const auto* k = s.detail.get<control::KangDiagnostics>()) {
      ++kang;
      same_object += static_cast<const control::Diagnostics*>(k) == &s.diag ? 1 : 0;
      qtilde0.push_back(k->q_tilde.w());
    }
  }
};

}  // namespace

SCENARIO("A DetailRef gives back the object only as the type it was made from", "[control][diagnostics]") {
  GIVEN("Kang's diagnostics and generic ones") {
    control::KangDiagnostics kd;
    control::Diagnostics gd;
    WHEN("references are made from their static types") {
      const control::DetailRef rk(kd), rg(gd), none;
      THEN("each is found as its own type and as no other") {
        CHECK(rk.get<control::KangDiagnostics>() == &kd);
        CHECK(rk.get<control::Diagnostics>() == nullptr);
        CHECK(rg.get<control::Diagnostics>() == &gd);
        CHECK(rg.get<control::KangDiagnostics>() == nullptr);
        CHECK(none.get<control::KangDiagnostics>() == nullptr);
        CHECK(none.get<control::Diagnostics>() == nullptr);
      }
    }
  }
}

SCENARIO("Law columns: Kang's q̃ in w, x, y, z order, ω̃_r and the flip, and NaN for other controllers", "[control][diagnostics]") {
  GIVEN("Kang diagnostics with a known q̃, ω̃_r and a flip") {
    control::KangDiagnostics kd;
    kd.q_tilde = math::normalized(math::quat(0.9, 0.1, -0.2, 0.3));
    kd.w_tilde_r_B = Eigen::Vector3d(0.5, -1.5, 2.5);
    kd.sign_flipped = true;
    WHEN("no sample has succeeded yet (has_law false)") {
      THEN("every law column is NaN") {
        const control::LawColumns c = control::law_columns(kd);
        CHECK(c.attitude_error_wxyz.array().isNaN().all());
        CHECK(c.rate_error_B.array().isNaN().all());
        CHECK(std::isnan(c.sign_flipped));
      }
    }
    WHEN("the law is set") {
      kd.has_law = true;
      const control::LawColumns c = control::law_columns(kd);
      THEN("q̃ comes out scalar first, as trajectory.csv's qtilde0..3, with ω̃_r and the flag") {
        const double n = std::sqrt(0.81 + 0.01 + 0.04 + 0.09);
        CHECK(c.attitude_error_wxyz[0] == Approx(0.9 / n).epsilon(1e-15));
        CHECK(c.attitude_error_wxyz[1] == Approx(0.1 / n).epsilon(1e-15));
        CHECK(c.attitude_error_wxyz[2] == Approx(-0.2 / n).epsilon(1e-15));
        CHECK(c.attitude_error_wxyz[3] == Approx(0.3 / n).epsilon(1e-15));
        CHECK(c.rate_error_B == kd.w_tilde_r_B);
        CHECK(c.sign_flipped == 1.0);
        kd.sign_flipped = false;
        CHECK(control::law_columns(kd).sign_flipped == 0.0);
      }
      AND_WHEN("the same object is seen through its generic base") {
        const control::Diagnostics& base = kd;
        THEN("the generic overload knows no law columns") {
          CHECK(control::law_columns(base).attitude_error_wxyz.array().isNaN().all());
        }
      }
    }
  }
}

SCENARIO("The observers of a flight get the controller's own diagnostics through the sample", "[sim][diagnostics]") {
  GIVEN("the 30° recovery under Kang (without DT shaping, so q̃ starts 30° away) and under Lee, 0.25 s") {
    io::Config kang = shipped("tilt30_recovery.json");
    kang.simulation.duration = 0.25;
    kang.dt_shaping.enabled = false;
    io::Config lee = shipped("compare/lee.json");
    lee.simulation.duration = 0.25;
    REQUIRE(kang.controller.type == sim::ControllerConfig::Type::Kang);
    REQUIRE(lee.controller.type == sim::ControllerConfig::Type::Lee);
    WHEN("each is flown with a recorder and a log") {
      DetailRecorder rk, rl;
      sim::TrajectoryLog log_k, log_l;
      sim::Simulator sk(std::make_shared<const sim::FlightModel>(kang));
      sim::Simulator sl(std::make_shared<const sim::FlightModel>(lee));
      REQUIRE(sk.fly(kang.initial_state, &log_k, {&rk}).status == sim::FlightStatus::Ok);
      REQUIRE(sl.fly(lee.initial_state, &log_l, {&rl}).status == sim::FlightStatus::Ok);
      THEN("every Kang sample carries Kang's diagnostics (the very object behind s.diag), no Lee sample does") {
        REQUIRE(rk.samples == kang.samples() + 1);
        CHECK(rk.kang == rk.samples);
        CHECK(rk.same_object == rk.samples);
        CHECK(rl.samples == lee.samples() + 1);
        CHECK(rl.kang == 0);
      }
      THEN("Kang's log has its q̃ (q̃0 as the observer saw it, below 1 at a 30° start), Lee's has NaN there") {
        const auto& names = sim::TrajectoryLog::columns();
        int q0 = -1;
        for (int i = 0; i < sim::TrajectoryLog::kColumns; ++i)
          if (std::string(names[i]) == "qtilde0") q0 = i;
        REQUIRE(q0 >= 0);
        REQUIRE(!log_k.rows().empty());
        CHECK(log_k.rows().front()[q0] == rk.qtilde0.front());
        CHECK(log_k.rows().front()[q0] < 0.99);
        for (const auto& row : log_l.rows()) CHECK(std::isnan(row[q0]));
      }
    }
    WHEN("Kang's claims observer is wired to the Lee flight by mistake") {
      const verify::CheckedModel checked(kang, kang.checks);
      REQUIRE(checked.monitor_setup() != nullptr);
      verify::KangClaimsObserver claims(*checked.monitor_setup());
      sim::Simulator sl(std::make_shared<const sim::FlightModel>(lee));
      THEN("it refuses the first sample instead of reading Lee's diagnostics as Kang's") {
        CHECK_THROWS_AS(sl.fly(lee.initial_state, nullptr, {&claims}), std::logic_error);
      }
    }
  }
}
