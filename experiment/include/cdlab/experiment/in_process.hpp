#pragma once
// The whole experiment of a scenario run in one process with the same cores the nodes use:
// identification, then each arm from the same disturbance. Used by `cdlab montecarlo`; a
// test checks it gives the numbers of the DDS path for a seed.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/design_report.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/experiment/metrics.hpp"
#include "cdlab/identifier/identify.hpp"

namespace cdlab::experiment {

struct ExperimentResult {
  std::string scenario;
  std::uint64_t seed = 0;
  core::ProcessModel model;
  Eigen::VectorXd true_gains;
  std::optional<ident::IdentificationResult> identification;  ///< bump mode only
  /// The design each controller instance reports for the model, by instance name.
  std::map<std::string, core::DesignReport> designs;
  /// Oracle arms (model = "true") only: by arm name, then instance, the design each of the
  /// arm's controllers reports for the true model (config::true_model) with the arm's
  /// constraint set. `designs` stays the identified model's.
  std::map<std::string, std::map<std::string, core::DesignReport>> arm_designs;
  std::vector<ArmMetrics> arms;
  std::vector<ArmRecorder> records;  ///< with time series when keep_series
};

/// Identification of the scenario (bump tests on an in-process plant, or the given model).
core::ProcessModel identify_in_process(
    const config::Scenario& s, std::uint64_t seed,
    std::optional<ident::IdentificationResult>* details = nullptr);

/// The design reports of every built-in controller instance of the scenario for `model`
/// (external instances are not in-process and are left out).
std::map<std::string, core::DesignReport> design_reports(const config::Scenario& s,
                                                         const core::ProcessModel& model);

/// The whole experiment in one process. Throws config::ScenarioError when an arm uses an
/// external controller (only `cdlab run` starts those).
ExperimentResult run_in_process(const config::Scenario& s, std::uint64_t seed, bool keep_series);

}  // namespace cdlab::experiment
