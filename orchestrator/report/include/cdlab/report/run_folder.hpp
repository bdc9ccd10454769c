#pragma once
// Run folder outputs: summary.json, report.md (our Table 1 / Figure 6, the controller designs
// and Table 2 or 3 beside the paper's numbers), figures drawn by gnuplot from .dat files with
// the .gp scripts kept beside them (users restyle and re-run `gnuplot fig8.gp`).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/design_report.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/experiment/in_process.hpp"

namespace cdlab::orchestrator {

/// The identified model as JSON (params, gains, ci_radius, confident, tau, theta): the
/// "identification" block of summary.json and the model rows of the run record.
nlohmann::json model_json(const core::ProcessModel& model);

/// A controller's design facts as JSON, {fact: value}: a number when the fact has one value,
/// an array when it has several (or none and no text), its text otherwise; a fact with both
/// values and text becomes {"values": ..., "text": ...}.
nlohmann::json design_facts_json(const core::DesignReport& report);

/// `text` as one single-quoted gnuplot string literal: quotes doubled, control characters
/// (a line break would end the command) turned into spaces. Every string a .gp script gets
/// from a scenario goes through it.
std::string gnuplot_string(const std::string& text);

/// Runs gnuplot on each script in `dir` (file names relative to it, as the scripts name their
/// data), from an argument vector with `dir` as working directory; gnuplot's messages go to
/// dir/gnuplot.log. Returns false, with a warning on stderr naming `what`, when gnuplot is not
/// on PATH or a script fails (the .dat and .gp files stay either way).
bool draw_gnuplot(const std::string& dir, const std::vector<std::string>& scripts,
                  const std::string& what);

nlohmann::json summary_json(const config::Scenario& s, const experiment::ExperimentResult& r);
/// The sigma table (initial and final per arm, ours and the paper's) as plain text.
std::string sigma_table(const config::Scenario& s, const experiment::ExperimentResult& r);
/// Writes summary.json, report.md and figures/ into `dir`. Returns false (with a warning on
/// stderr) when gnuplot is missing: the data and scripts are still written.
bool write_run_folder(const std::string& dir, const config::Scenario& s,
                      const experiment::ExperimentResult& r);

}  // namespace cdlab::orchestrator
