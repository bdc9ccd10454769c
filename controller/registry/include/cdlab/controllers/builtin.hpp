#pragma once
// The controller kinds shipped with cdlab (docs/DESIGN.md §5): the one place that lists them.
// A user's controller is not registered here; it is its own executable built on the SDK.

#include "cdlab/core/controller.hpp"

namespace cdlab::controllers {

/// svd (Featherstone & Braatz 1997), qpf (Chen & Wilhelm 1986, as we read it) and
/// loopshaping (Stewart, Gorinevsky & Dumont 2003).
const core::ControllerRegistry& builtin_controllers();

}  // namespace cdlab::controllers
