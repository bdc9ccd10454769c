#pragma once
// From a scenario's controller instances to configured controller cores (docs/DESIGN.md §5,
// §7). The controller node, the in-process experiment and `cdlab check` all build a
// controller here, so its settings are validated by the controller's own validate() in every
// path, and a bad one names its scenario key ("controllers.qpf.beta: must be > 0, got 0").

#include <memory>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/controller.hpp"

namespace cdlab::config {

/// The context of instance `name`: its settings, the plant's n and Ts. Throws ScenarioError
/// when the scenario has no such instance.
core::ControllerContext controller_context(const Scenario& s, const std::string& name);

/// Builds instance `name` of kind spec.kind from `registry` and gives it the constraint set
/// `constraint_set`. Throws ScenarioError naming the key (unknown kind, bad or unknown
/// setting, external controller).
std::unique_ptr<core::ControllerCore> build_controller(const core::ControllerRegistry& registry,
                                                       const Scenario& s, const std::string& name,
                                                       const std::string& constraint_set);

/// Builds every instance whose kind `registry` has (external ones are skipped) with each
/// constraint set it is used with: the settings check of `cdlab check` and `cdlab run`.
void validate_controllers(const core::ControllerRegistry& registry, const Scenario& s);

}  // namespace cdlab::config
