// The controllers a flight can fly: the one list in sim (registration 1 of 2; the other is
// src/io/controllers.hpp, their config parse and write). Each entry: the ControllerConfig::Type
// enumerator, the config's `controller.type` spelling (also ControllerConfig's member holding the
// controller's Params), and the class, which control/controller.hpp describes.
//
// Adding a controller: its own files under control/ (its parse/write under src/io/controllers/, its
// JSON-schema fragment configs/schema/controllers/<config_name>.schema.json), one line here (naming its
// claim set: GenericClaimSet if it has no theorem of its own) and two
// declarations in src/io/controllers.hpp; then run tools/build_schema.py, which assembles the shipped
// schema (the fuzz dictionary's keys are derived from it). tests/io/test_schema.cpp requires one
// fragment per entry here and checks the schema against the parser.
#pragma once

#include <variant>

#include "quadsim/control/kang_controller.hpp"
#include "quadsim/control/lee/lee_controller.hpp"
#include "quadsim/control/open_loop.hpp"
#include "quadsim/control/px4/px4_controller.hpp"

// X(Enumerator, config_name, Class, ClaimSet), in the order of ControllerConfig::Type and of the variant.
// ClaimSet names the controller's own claims (verify/claim_sets.hpp: a theorem's, or GenericClaimSet for
// a law without one); it is a verify:: name, expanded only in verify (sim ignores the fourth column).
// Every controller's flights are also judged by the generic claims (verify/generic_claims.hpp).
#define QUADSIM_FOR_EACH_CONTROLLER(X)                                \
  X(OpenLoop, open_loop, control::OpenLoopController, GenericClaimSet) \
  X(Kang, kang, control::KangController, KangClaims)                  \
  X(Lee, lee, control::LeeController, LeeClaims)                      \
  X(Px4, px4, control::Px4Controller, GenericClaimSet)

namespace quadsim::sim {
namespace detail {
template <class First, class... Rest>
struct VariantOfRest {
  using type = std::variant<Rest...>;
};
}  // namespace detail

#define QUADSIM_CONTROLLER_CLASS_(E, name, C, S) , C
/// One of the registered controllers (closed set: the sampled loop is compiled once per controller, with
/// no virtual call per sample).
using ControllerVariant = typename detail::VariantOfRest<void QUADSIM_FOR_EACH_CONTROLLER(QUADSIM_CONTROLLER_CLASS_)>::type;
#undef QUADSIM_CONTROLLER_CLASS_

}  // namespace quadsim::sim
