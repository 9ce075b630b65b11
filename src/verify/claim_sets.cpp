#include "quadsim/verify/claim_sets.hpp"

#include <stdexcept>

namespace quadsim::verify {

namespace {
ClaimVerdict claim_of(const char* name, const char* source, const Verdict& v, Tristate assumptions) {
  ClaimVerdict c;
  c.name = name;
  c.source = source;
  c.verdict = v;
  c.assumptions = assumptions;
  return c;
}
}  // namespace

KangClaims::KangClaims(const sim::FlightSettings& flight, const ChecksConfig& checks) {
  std::optional<KangClaimsSetup> s = make_monitor_setup(flight, checks);
  if (!s) throw std::logic_error("KangClaims: the flight's controller is not the Kang controller");
  setup_ = std::move(*s);
}

ClaimsResult KangClaims::claims(const KangClaimsResult& r) const {
  ClaimsResult out;
  out.set = kName;
  for (int i = 0; i < kClaimCount; ++i) {
    ClaimVerdict c = claim_of(kClaimNames[i], kTheorem2Claim[i] ? "Thm 2" : "proof", r.claims[i], r.assumptions);
    if (i == kConverged) c.quantity = r.converged_quantity;
    out.add(c);
  }
  out.add_metric("V0", "", r.V0);
  out.add_metric("V_peak", "", r.V_peak);
  out.add_metric("min_qtilde0", "", r.min_qtilde0);
  out.add_metric("omega_tilde0", "rad/s", r.omega_tilde0);
  out.add_metric("omega_tilde0_bound", "rad/s", r.omega_tilde0_bound);
  out.add_metric("decay_rate", "1/s", r.fit.valid ? r.fit.rate : std::numeric_limits<double>::quiet_NaN());
  out.add_metric("convergence_time", "s", r.convergence_time);
  return out;
}

LeeClaims::LeeClaims(const sim::FlightSettings& flight, const ChecksConfig& checks) {
  std::optional<LeeClaimsSetup> s = make_lee_monitor_setup(flight, checks);
  if (!s) throw std::logic_error("LeeClaims: the flight's controller is not the Lee controller");
  setup_ = std::move(*s);
}

ClaimsResult LeeClaims::claims(const LeeClaimsResult& r) const {
  ClaimsResult out;
  out.set = kName;
  for (int i = 0; i < kLeeClaimCount; ++i)
    out.add(claim_of(kLeeClaimNames[i], kLeeClaimSource[i], r.claims[i], r.assumptions[i]));
  out.add_metric("psi_bound", "", r.psi_bound);
  out.add_metric("max_psi", "", r.max_psi);
  out.add_metric("max_e_x", "m", r.max_e_x);
  out.add_metric("B", "N", r.B);
  out.add_metric("E0", "", r.E0);
  return out;
}

}  // namespace quadsim::verify
