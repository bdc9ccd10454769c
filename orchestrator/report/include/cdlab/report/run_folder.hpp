#pragma once
// Run folder outputs: summary.json, report.md (our Table 1 / Figure 6, the controller designs
// and Table 2 or 3 beside the paper's numbers) and figures/ (drawn by gnuplot, gnuplot.hpp).

#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"

namespace cdlab::orchestrator {

/// The sigma table (initial and final per arm, ours and the paper's) as plain text.
std::string sigma_table(const config::Scenario& s, const experiment::ExperimentResult& r);
/// Writes summary.json, report.md and figures/ into `dir`. Returns false (with a warning on
/// stderr) when gnuplot is missing: the data and scripts are still written.
bool write_run_folder(const std::string& dir, const config::Scenario& s,
                      const experiment::ExperimentResult& r);

}  // namespace cdlab::orchestrator
