#pragma once
// The scenario format's reference, printed from the key declarations (scenario_keys.hpp):
// docs/SCENARIO.md is scenario_reference_markdown()'s output (a test compares the checked-in
// file), and scenario_json_schema() is the JSON Schema editors use to complete keys and flag
// bad values while a user types (Taplo / Even Better TOML; docs/SCENARIO.md "Editors").

#include <nlohmann/json.hpp>
#include <string>

#include "cdlab/core/controller.hpp"

namespace cdlab::config {

/// docs/SCENARIO.md: every table and key with its type, default, bounds or choices, unit,
/// whether `cdlab sweep --set` may sweep it, and its documentation; then the settings each
/// kind of `kinds` declares (controllers::builtin_controllers() for the shipped ones).
std::string scenario_reference_markdown(const core::ControllerRegistry& kinds);

/// A JSON Schema (draft-07) of the scenario format: tables, keys, types, bounds, choices;
/// additionalProperties false where the parser refuses unknown keys. A [controllers.NAME]
/// table of a kind in `kinds` that declares its settings (by `kind`, or by the table's name
/// when it has no `kind`) admits the run's keys and those settings only, each with its type
/// and bounds; a table of another kind (an external controller's) admits any further key.
/// The schema is looser than the parser on rules between keys (the matrix's shape, arms
/// naming instances, cross-setting rules such as mu_margin < mu_target): `cdlab check`
/// remains the full check.
nlohmann::json scenario_json_schema(const core::ControllerRegistry& kinds);

/// The JSON Schema of one kind's [controllers.NAME] table: the run's keys and the kind's
/// declared settings, no other key (an SDK controller prints it with --settings-schema, to
/// use beside `cdlab schema`'s). A kind without declarations: the run's keys, any other key.
nlohmann::json controller_table_schema(const core::ControllerRegistry::Entry& kind);

/// The kind's section of docs/SCENARIO.md "Controller settings" (--settings-doc).
std::string controller_settings_markdown(const core::ControllerRegistry::Entry& kind);

}  // namespace cdlab::config
