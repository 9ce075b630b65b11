// The pieces of `quadsim falsify`'s report (cmd_falsify.cpp): a flight, its start, a margin, and the rate
// refinement's section and summary line. Private to the CLI.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadsim/montecarlo/falsify_flights.hpp"
#include "quadsim/montecarlo/rate_refinement.hpp"
#include "quadsim/montecarlo/search_space.hpp"

namespace quadsim::cli {

/// A margin: the number, null for +inf (not judged), "-inf" for a failure without a distance.
nlohmann::json margin_json(double m);
/// An initial state as the config writes it (quaternion w, x, y, z).
nlohmann::json state_json(const sim::InitialStateConfig& s);
/// One flight of the report: its coordinates u in the search space, state, margin, verdict, assumptions.
nlohmann::json flight_json(const montecarlo::SearchSpace& space, const std::vector<double>& u,
                           const montecarlo::FalsifyFlight& f, std::uint64_t evaluation);
/// A rate in a message: 400, 3200, 12.5.
std::string hz_text(double rate);
/// The report's `rate_refinement`: the best flight's start flown again at rate_hz x 2^k.
nlohmann::json refinement_json(const montecarlo::RateRefinement& rr);
/// The summary line of a refinement, e.g. "fails at 400 Hz, holds at 800, 1600, 3200 Hz: a sampled-data
/// effect of the hold".
std::string refinement_line(const montecarlo::RateRefinement& rr, bool inside_only, verify::Tristate best_assumptions);

}  // namespace quadsim::cli
