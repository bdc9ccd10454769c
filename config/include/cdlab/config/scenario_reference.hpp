#pragma once
// The scenario format's reference, printed from the key declarations (scenario_keys.hpp):
// docs/SCENARIO.md is scenario_reference_markdown()'s output (a test compares the checked-in
// file), and scenario_json_schema() is the JSON Schema editors use to complete keys and flag
// bad values while a user types (Taplo / Even Better TOML; docs/SCENARIO.md "Editors").

#include <nlohmann/json.hpp>
#include <string>

namespace cdlab::config {

/// docs/SCENARIO.md: every table and key with its type, default, bounds or choices, unit,
/// whether `cdlab sweep --set` may sweep it, and its documentation.
std::string scenario_reference_markdown();

/// A JSON Schema (draft-07) of the scenario format: tables, keys, types, bounds, choices;
/// additionalProperties false where the parser refuses unknown keys. A [controllers.NAME]
/// table admits any further key (the controller's own settings, which the controller
/// validates). The schema is looser than the parser on rules between keys (the matrix's
/// shape, arms naming instances): `cdlab check` remains the full check.
nlohmann::json scenario_json_schema();

}  // namespace cdlab::config
