#pragma once
// The JSON of an identified model and of a controller's design facts: the same text in the run
// record's model rows and design events (written live, during the run) and in summary.json
// (written after it), so a reader of either sees one shape.

#include <nlohmann/json.hpp>

#include "cdlab/core/design_report.hpp"
#include "cdlab/core/process_model.hpp"

namespace cdlab::orchestrator {

/// The identified model as JSON (params, gains, ci_radius, confident, tau, theta): the
/// "identification" block of summary.json and the model rows of the run record.
nlohmann::json model_json(const core::ProcessModel& model);

/// A controller's design facts as JSON, {fact: value}: a number when the fact has one value,
/// an array when it has several (or none and no text), its text otherwise; a fact with both
/// values and text becomes {"values": ..., "text": ...}.
nlohmann::json design_facts_json(const core::DesignReport& report);

}  // namespace cdlab::orchestrator
