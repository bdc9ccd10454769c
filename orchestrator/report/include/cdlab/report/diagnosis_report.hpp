#pragma once
// The per-direction closed-loop diagnosis in the run folder (experiment/diagnosis.hpp for the
// theory): the "diagnosis" array of each arm in summary.json (schema in docs/DESIGN.md §10.1), a
// table per arm in report.md and a figure per arm (figures/diagnosis_<arm>.svg: spectral
// radius per direction, the unit line, colour by cause).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/diagnosis.hpp"
#include "cdlab/experiment/in_process.hpp"

namespace cdlab::orchestrator {

/// One arm's directions as a JSON array (one object per direction; infinities become null).
nlohmann::json diagnosis_json(const experiment::ArmDiagnosis& d);

/// Diagnoses every arm of `r` for r.model (or the true model of an oracle arm) and adds
/// "diagnosis" (array, empty when not diagnosed) and "diagnosis_note" (string) to the arm
/// objects of `arms` with the same "name".
void add_diagnosis(nlohmann::json& arms, const config::Scenario& s,
                   const experiment::ExperimentResult& r);

/// Writes figures/diagnosis_<arm>.dat and .gp for every diagnosed arm into `figs` and returns
/// the report.md section (heading, tables, figure links).
std::string diagnosis_section(const std::filesystem::path& figs, const config::Scenario& s,
                              const experiment::ExperimentResult& r);

}  // namespace cdlab::orchestrator
