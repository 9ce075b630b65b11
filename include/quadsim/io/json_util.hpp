// The JSON value helpers under io's names (they live in util/json.hpp so that modules below io can
// write JSON without depending on io).
#pragma once

#include "quadsim/util/json.hpp"

namespace quadsim::io {

using util::finite_or_null;
using util::json_array;

}  // namespace quadsim::io
