// Rate refinement (rate_refinement.hpp): the corpus's sampled-data case vanishes under refinement, an
// outside-the-assumptions case persists, and the classifier's every branch on hand-made per-rate tables.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>

#include "quadsim/io/config.hpp"
#include "quadsim/io/json_reader.hpp"
#include "quadsim/montecarlo/rate_refinement.hpp"

using namespace quadsim;
using nlohmann::json;

namespace {

struct Case {
  io::Config config;
  sim::InitialStateConfig x0;
};

Eigen::Vector3d vec3(const json& v) { return {v.at(0).get<double>(), v.at(1).get<double>(), v.at(2).get<double>()}; }

/// A corpus case's config and explicit initial state (taken as written, as test_counterexamples.cpp flies them).
Case load_case(const std::string& id) {
  const json c = json::parse(io::read_text_file(std::string(QUADSIM_SOURCE_DIR) + "/tests/counterexamples/" + id + ".json"));
  json doc = c.at("config");
  doc.erase("initial_state");
  Case k{io::parse_config(doc, id), {}};
  const json& x = c.at("initial_state");
  k.x0.position_W = vec3(x.at("position"));
  k.x0.velocity_W = vec3(x.at("velocity"));
  k.x0.body_rate_B = vec3(x.at("body_rate"));
  const json& q = x.at("attitude").at("quaternion");
  k.x0.attitude_WB = math::quat(q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(), q.at(3).get<double>());
  return k;
}

/// A hand-made row of a per-rate table: status, outcome and margin (value/threshold unused by the classifier).
montecarlo::RateFlight row(double rate, const char* status, verify::Outcome o, double margin,
                           verify::Tristate assumptions = verify::Tristate::True) {
  montecarlo::RateFlight r;
  r.rate_hz = rate;
  r.flight.status = status;
  r.flight.verdict.outcome = o;
  r.flight.margin = margin;
  r.flight.assumptions = assumptions;
  return r;
}
constexpr auto F = verify::Outcome::Fails;
constexpr auto H = verify::Outcome::Holds;
constexpr auto N = verify::Outcome::NotJudged;

}  // namespace

SCENARIO("Rate refinement of the corpus's inside-the-assumptions ||u_d|| case: a sampled-data effect",
         "[montecarlo][rate_refinement]") {
  GIVEN("sampled_data_inside_ud_seed1: delta = 0.0999, its DT path 1e-4 above it, 400 Hz") {
    const Case c = load_case("sampled_data_inside_ud_seed1");
    REQUIRE(c.config.controller.rate_hz == 400.0);
    WHEN("it is refined three times (400, 800, 1600, 3200 Hz) on two threads") {
      const montecarlo::RateRefinement rr =
          montecarlo::refine_rate(c.config, c.config.checks, c.x0, "ud_bounded_away_from_zero", 3, 2);
      REQUIRE(rr.complete);
      REQUIRE(rr.flights.size() == 4);
      for (const auto& r : rr.flights) INFO(r.rate_hz << " Hz: " << r.flight.status << ", min |u_d| " << r.flight.verdict.value);
      THEN("it fails at 400 Hz (the branch is reached), holds at 800 Hz and above: sampled_data") {
        const double rates[] = {400, 800, 1600, 3200};
        for (std::size_t k = 0; k < 4; ++k) {
          CHECK(rr.flights[k].rate_hz == rates[k]);
          CHECK(rr.flights[k].flight.status == "ok");
          CHECK(rr.flights[k].flight.assumptions == verify::Tristate::True);
          // The thresholds are the config's checks at every rate, not the rate's.
          CHECK(rr.flights[k].flight.verdict.threshold == 0.0999);
        }
        REQUIRE(rr.flights[0].flight.violated());
        CHECK(rr.flights[0].flight.verdict.value == Approx(0.09945233697265825).epsilon(1e-6));  // the corpus's value
        for (std::size_t k = 1; k < 4; ++k) {
          CHECK(rr.flights[k].flight.verdict.holds());
          CHECK(rr.flights[k].flight.margin >= 0);
        }
        // Above 400 Hz the value approaches the continuous-time path's minimum 0.1000000010 (from above:
        // 0.10065, 0.10023, 0.10007), its distance shrinking with the period.
        const auto gap = [&](std::size_t k) { return std::abs(rr.flights[k].flight.verdict.value - 0.1000000010); };
        CHECK(gap(2) < gap(1));
        CHECK(gap(3) < gap(2));
        CHECK(rr.result.kind == montecarlo::RefinementKind::SampledData);
        CHECK_THAT(rr.result.reason, Catch::Contains("holds from 800 Hz"));
        CHECK(montecarlo::verdict_pattern(rr.flights) == "fails at 400 Hz, holds at 800, 1600, 3200 Hz");
      }
      AND_WHEN("it is refined again on one thread") {
        const montecarlo::RateRefinement one =
            montecarlo::refine_rate(c.config, c.config.checks, c.x0, "ud_bounded_away_from_zero", 3, 1);
        THEN("every flight is the same to the bit") {
          REQUIRE(one.flights.size() == rr.flights.size());
          for (std::size_t k = 0; k < one.flights.size(); ++k) {
            CHECK(one.flights[k].flight.verdict.value == rr.flights[k].flight.verdict.value);
            CHECK(one.flights[k].flight.margin == rr.flights[k].flight.margin);
          }
          CHECK(one.result.reason == rr.result.reason);
        }
      }
    }
  }
}

SCENARIO("Rate refinement of an outside-the-assumptions ||u_d|| violation: it persists", "[montecarlo][rate_refinement]") {
  GIVEN("default_seed1_run9874: min ||u_d|| 0.055 against delta 0.1, outside Theorem 2's assumptions") {
    const Case c = load_case("default_seed1_run9874");
    WHEN("it is refined to 3200 Hz") {
      const montecarlo::RateRefinement rr = montecarlo::refine_rate(c.config, c.config.checks, c.x0, "ud_bounded_away_from_zero");
      REQUIRE(rr.flights.size() == 4);
      THEN("it fails at every rate with an undiminished margin: persists") {
        for (const auto& r : rr.flights) {
          INFO(r.rate_hz << " Hz: " << r.flight.status << ", min |u_d| " << r.flight.verdict.value << ", margin " << r.flight.margin);
          CHECK(r.flight.status == "ok");
          CHECK(r.flight.violated());
          CHECK(r.flight.assumptions == verify::Tristate::False);
          CHECK(r.flight.verdict.threshold == 0.1);
        }
        REQUIRE(rr.flights[0].flight.violated());
        CHECK(rr.flights.back().flight.margin <= 0.5 * rr.flights[0].flight.margin);
        CHECK(rr.result.kind == montecarlo::RefinementKind::Persists);
        CHECK(montecarlo::verdict_pattern(rr.flights) == "fails at 400, 800, 1600, 3200 Hz");
      }
    }
  }
}

SCENARIO("Rate refinement of a violation whose margin shrinks without vanishing yet: inconclusive",
         "[montecarlo][rate_refinement]") {
  GIVEN("the corpus's inside start with checks.converged_position = 1e-12, which no 10 s flight meets") {
    Case c = load_case("sampled_data_inside_ud_seed1");
    c.config.checks.converged_position = 1e-12;
    WHEN("`converged` is refined to 3200 Hz") {
      const montecarlo::RateRefinement rr = montecarlo::refine_rate(c.config, c.config.checks, c.x0, "converged");
      REQUIRE(rr.flights.size() == 4);
      for (const auto& r : rr.flights)
        INFO(r.rate_hz << " Hz: " << r.flight.status << ", value " << r.flight.verdict.value << ", margin " << r.flight.margin);
      THEN("it fails at every rate, but the final error (the margin) shrinks by more than half: inconclusive") {
        for (const auto& r : rr.flights) {
          CHECK(r.flight.status == "ok");
          CHECK(r.flight.violated());
        }
        REQUIRE(rr.flights[0].flight.violated());
        CHECK(rr.flights.back().flight.margin > 0.5 * rr.flights[0].flight.margin);
        CHECK(rr.result.kind == montecarlo::RefinementKind::Inconclusive);
        CHECK_THAT(rr.result.reason, Catch::Contains("shrinks"));
      }
    }
  }
}

SCENARIO("The refinement classifier on hand-made per-rate tables", "[montecarlo][rate_refinement]") {
  using montecarlo::classify_refinement;
  using K = montecarlo::RefinementKind;
  const double inf = std::numeric_limits<double>::infinity();
  WHEN("the base rate fails and every higher rate holds") {
    const auto c = classify_refinement({row(400, "ok", F, -0.01), row(800, "ok", H, 0.001), row(1600, "ok", H, 0.002)});
    THEN("sampled_data") { CHECK(c.kind == K::SampledData); }
  }
  WHEN("it fails up to 1600 Hz and holds at 3200 Hz only") {
    const auto c = classify_refinement({row(400, "ok", F, -0.4), row(800, "ok", F, -0.2), row(1600, "ok", F, -0.1), row(3200, "ok", H, 0.01)});
    THEN("sampled_data: the first hold may come late, it must last") {
      CHECK(c.kind == K::SampledData);
      CHECK_THAT(c.reason, Catch::Contains("holds from 3200 Hz"));
    }
  }
  WHEN("it fails at every rate with the margin at the highest rate exactly half the base rate's") {
    const auto c = classify_refinement({row(400, "ok", F, -0.4), row(800, "ok", F, -0.3), row(1600, "ok", F, -0.2)});
    THEN("persists (half is still 'not closer to 0 than half')") { CHECK(c.kind == K::Persists); }
  }
  WHEN("it fails at every rate with a margin that does not shrink, outside the assumptions") {
    const auto c = classify_refinement({row(400, "ok", F, -0.45, verify::Tristate::False), row(800, "ok", F, -0.46, verify::Tristate::False)});
    THEN("persists") { CHECK(c.kind == K::Persists); }
  }
  WHEN("it fails at every rate without a distance (-inf margins, status ok)") {
    const auto c = classify_refinement({row(400, "ok", F, -inf), row(800, "ok", F, -inf)});
    THEN("persists") { CHECK(c.kind == K::Persists); }
  }
  WHEN("it fails at every rate but the margin shrinks below half") {
    const auto c = classify_refinement({row(400, "ok", F, -0.4), row(800, "ok", F, -0.25), row(1600, "ok", F, -0.19)});
    THEN("inconclusive: it may vanish at higher rates") {
      CHECK(c.kind == K::Inconclusive);
      CHECK_THAT(c.reason, Catch::Contains("shrinks"));
    }
  }
  WHEN("a refined flight diverges") {
    const auto c = classify_refinement({row(400, "ok", F, -0.4), row(800, "diverged", F, -inf), row(1600, "ok", H, 0.1)});
    THEN("inconclusive, naming the status and the rate: a divergence above a rate that ended ok") {
      CHECK(c.kind == K::Inconclusive);
      CHECK_THAT(c.reason, Catch::Contains("status diverged at 800 Hz above a flight that ended ok"));
    }
  }
  WHEN("the base rate diverges (converged fails outright, margin -inf) and every higher rate holds") {
    // falsify --claim converged --set controller.rate_hz=25: diverged at 25 Hz, holds at 50, 100, 200 Hz.
    const auto c = classify_refinement({row(25, "diverged", F, -inf), row(50, "ok", H, 0.9), row(100, "ok", H, 0.95),
                                        row(200, "ok", H, 0.97)});
    THEN("sampled_data: the divergence vanishes as the period shrinks") {
      CHECK(c.kind == K::SampledData);
      CHECK_THAT(c.reason, Catch::Contains("holds from 50 Hz"));
    }
  }
  WHEN("the two lowest rates end in a controller failure and a divergence, the rest hold") {
    const auto c = classify_refinement({row(25, "controller_failure", F, -inf), row(50, "diverged", F, -inf),
                                        row(100, "ok", H, 0.5), row(200, "ok", H, 0.6)});
    THEN("sampled_data") { CHECK(c.kind == K::SampledData); }
  }
  WHEN("it diverges at every rate") {
    const auto c = classify_refinement({row(25, "diverged", F, -inf), row(50, "diverged", F, -inf), row(100, "diverged", F, -inf)});
    THEN("persists: the divergence does not vanish") { CHECK(c.kind == K::Persists); }
  }
  WHEN("the base rate diverges, the next fails with a finite margin") {
    const auto c = classify_refinement({row(25, "diverged", F, -inf), row(50, "ok", F, -0.3)});
    THEN("inconclusive: from no distance to a finite one, it may vanish at higher rates") {
      CHECK(c.kind == K::Inconclusive);
      CHECK_THAT(c.reason, Catch::Contains("shrinks"));
    }
  }
  WHEN("a diverged flight did not fail the claim (ud_bounded is judged on the samples flown and held)") {
    const auto c = classify_refinement({row(25, "diverged", H, 0.2), row(50, "ok", H, 0.3)});
    THEN("inconclusive: a stop that is not a violation says nothing") {
      CHECK(c.kind == K::Inconclusive);
      CHECK_THAT(c.reason, Catch::Contains("status diverged at 25 Hz"));
    }
  }
  WHEN("the base rate ends in a solver failure") {
    const auto c = classify_refinement({row(25, "solver_failure", N, inf), row(50, "ok", H, 0.3)});
    THEN("inconclusive: a numerical failure is no evidence") {
      CHECK(c.kind == K::Inconclusive);
      CHECK_THAT(c.reason, Catch::Contains("status solver_failure at 25 Hz"));
    }
  }
  WHEN("the claim is not judged at a rate") {
    const auto c = classify_refinement({row(400, "ok", F, -0.4), row(800, "ok", N, inf), row(1600, "ok", H, 0.1)});
    THEN("inconclusive") {
      CHECK(c.kind == K::Inconclusive);
      CHECK_THAT(c.reason, Catch::Contains("not judged at 800 Hz"));
    }
  }
  WHEN("it holds, then fails again at a higher rate") {
    const auto c = classify_refinement({row(400, "ok", F, -0.4), row(800, "ok", H, 0.01), row(1600, "ok", F, -0.01), row(3200, "ok", H, 0.02)});
    THEN("inconclusive: non-monotone") {
      CHECK(c.kind == K::Inconclusive);
      CHECK_THAT(c.reason, Catch::Contains("non-monotone"));
    }
  }
  WHEN("the base rate holds") {
    const auto c = classify_refinement({row(400, "ok", H, 0.1), row(800, "ok", H, 0.1)});
    THEN("inconclusive: nothing to refine") { CHECK(c.kind == K::Inconclusive); }
  }
  WHEN("a violation that does not shrink changes sides of Theorem 2's assumptions with the rate") {
    const auto c = classify_refinement({row(400, "ok", F, -0.4), row(800, "ok", F, -0.4, verify::Tristate::False)});
    THEN("inconclusive, naming both: no candidate for the theorem") {
      CHECK(c.kind == K::Inconclusive);
      CHECK_THAT(c.reason, Catch::Contains("inside at 400 Hz, outside at 800 Hz"));
    }
  }
  WHEN("a violation that vanishes goes from inside the assumptions to unknown (the boundary start of falsify)") {
    const auto c = classify_refinement({row(400, "ok", F, -0.005), row(800, "ok", H, 0.006, verify::Tristate::Unknown),
                                        row(1600, "ok", H, 0.002, verify::Tristate::Unknown)});
    THEN("sampled_data, the change named in the reason") {
      CHECK(c.kind == K::SampledData);
      CHECK_THAT(c.reason, Catch::Contains("inside at 400 Hz, unknown at 800 Hz"));
    }
  }
  WHEN("only the base rate is given") {
    THEN("inconclusive") { CHECK(classify_refinement({row(400, "ok", F, -0.4)}).kind == K::Inconclusive); }
  }
  THEN("the pattern groups rates and names a status instead of a verdict") {
    CHECK(montecarlo::verdict_pattern({row(400, "ok", F, -1), row(800, "ok", F, -1), row(1600, "solver_failure", N, inf),
                                       row(3200, "ok", H, 1)}) ==
          "fails at 400, 800 Hz, solver_failure at 1600 Hz, holds at 3200 Hz");
  }
}

SCENARIO("refine_rate refuses what it cannot refine", "[montecarlo][rate_refinement]") {
  const Case c = load_case("sampled_data_inside_ud_seed1");
  const auto refine = [&](const sim::FlightSettings& s, const std::string& claim, int levels) {
    return montecarlo::refine_rate(s, c.config.checks, c.x0, claim, levels);
  };
  CHECK_THROWS_AS(refine(c.config, "nope", 3), std::invalid_argument);
  CHECK_THROWS_AS(refine(c.config, "ud_bounded_away_from_zero", 0), std::invalid_argument);
  CHECK_THROWS_AS(refine(c.config, "ud_bounded_away_from_zero", montecarlo::kMaxRefinementLevels + 1), std::invalid_argument);
  sim::FlightSettings fast = c.config;
  fast.controller.rate_hz = 20000;  // x 2^3 = 160 kHz, above the config limit 1e5 Hz
  CHECK_THROWS_AS(refine(fast, "ud_bounded_away_from_zero", 3), std::invalid_argument);
  sim::FlightSettings lee = c.config;
  lee.controller.type = sim::ControllerConfig::Type::Lee;
  CHECK_THROWS_AS(refine(lee, "ud_bounded_away_from_zero", 1), std::invalid_argument);
}
