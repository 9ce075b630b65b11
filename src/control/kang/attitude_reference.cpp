// Kang's attitude references — SPEC.md §4 step 6 (mode T's parameters). The per-sample functions are
// inline in the header.
#include "quadsim/control/kang/attitude_reference.hpp"

#include <cmath>
#include <stdexcept>

namespace quadsim::control::kang {

void TransportParams::validate() const {
  if (!(k_psi >= 0.0 && std::isfinite(k_psi)))
    throw std::invalid_argument("kang transport reference: k_psi must be finite and >= 0");
  if (!(period > 0.0 && std::isfinite(period)))
    throw std::invalid_argument("kang transport reference: period must be finite and > 0");
}

TransportReference::TransportReference(const TransportParams& params) : p_(params) { p_.validate(); }

}  // namespace quadsim::control::kang
