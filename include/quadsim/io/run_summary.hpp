// summary.json of one flight (`quadsim run`): status, final state and errors, integrator counts, and
// the claims with the certificate when the model monitors the paper's claims. In io: it serialises the
// flight (sim), its verdicts (verify) and the resolved config (io).
#pragma once

#include <nlohmann/json.hpp>

#include "quadsim/io/config.hpp"
#include "quadsim/verify/checked_flight.hpp"

namespace quadsim::io {

/// The summary document (schema "quadsim.run/2") of flight `r` of `model`, built from `config`.
nlohmann::json flight_summary(const verify::CheckedFlight& r, const verify::CheckedModel& model, const Config& config);

}  // namespace quadsim::io
