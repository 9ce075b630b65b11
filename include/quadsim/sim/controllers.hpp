// The controllers a flight can fly: the one list in sim (registration 1 of 2; the other is
// src/io/controllers.hpp, their config parse and write). Each entry: the ControllerConfig::Type
// enumerator, the config's `controller.type` spelling (also ControllerConfig's member holding the
// controller's Params), and the class, which control/controller.hpp describes.
//
// Adding a controller: its own files under control/ (its parse/write under src/io/controllers/, its
// JSON-schema fragment configs/schema/controllers/<config_name>.schema.json), one line here and two
// declarations in src/io/controllers.hpp; then run tools/build_schema.py, which assembles the shipped
// schema (the fuzz dictionary's keys are derived from it). tests/io/test_schema.cpp requires one
// fragment per entry here and checks the schema against the parser.
#pragma once

#include <variant>

#include "quadsim/control/kang_controller.hpp"
#include "quadsim/control/lee/lee_controller.hpp"
#include "quadsim/control/open_loop.hpp"
#include "quadsim/control/px4/px4_controller.hpp"

// X(Enumerator, config_name, Class), in the order of ControllerConfig::Type and of the variant.
#define QUADSIM_FOR_EACH_CONTROLLER(X)           \
  X(OpenLoop, open_loop, control::OpenLoopController) \
  X(Kang, kang, control::KangController)         \
  X(Lee, lee, control::LeeController)            \
  X(Px4, px4, control::Px4Controller)

namespace quadsim::sim {
namespace detail {
template <class First, class... Rest>
struct VariantOfRest {
  using type = std::variant<Rest...>;
};
}  // namespace detail

#define QUADSIM_CONTROLLER_CLASS_(E, name, C) , C
/// One of the registered controllers (closed set: the sampled loop is compiled once per controller, with
/// no virtual call per sample).
using ControllerVariant = typename detail::VariantOfRest<void QUADSIM_FOR_EACH_CONTROLLER(QUADSIM_CONTROLLER_CLASS_)>::type;
#undef QUADSIM_CONTROLLER_CLASS_

}  // namespace quadsim::sim
