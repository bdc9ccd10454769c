#pragma once
// From a scenario to the identifier's plan and settings (docs/DESIGN.md §4, §7). The
// identifier node and the in-process experiment build them here, so both identify the same
// model bit for bit.

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/identifier/bump_plan.hpp"
#include "cdlab/identifier/identify.hpp"

namespace cdlab::ident {

/// The bump plan of the scenario, validated against its constraint set (alpha = 0 becomes the
/// largest allowed). Throws std::invalid_argument naming the violated limit.
BumpPlan scenario_bump_plan(const config::Scenario& s);
IdentifierSettings scenario_identifier_settings(const config::Scenario& s);
/// identification.mode = "given": the model of the scenario (e.g. the paper's Table 1).
core::ProcessModel scenario_given_model(const config::Scenario& s);

}  // namespace cdlab::ident
