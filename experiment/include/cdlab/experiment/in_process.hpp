#pragma once
// The whole experiment of a scenario run in one process with the same cores the nodes use:
// identification, then each arm from the same disturbance. Used by `cdlab montecarlo`; a
// test checks it gives the numbers of the DDS path for a seed.

#include <optional>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/experiment/metrics.hpp"
#include "cdlab/identifier/identify.hpp"

namespace cdlab::experiment {

struct SvdSummary {
  std::vector<double> lambda;  ///< per controlled direction
  std::vector<double> mu;      ///< sup_w mu_i per controlled direction
  double mu_total = 0.0;       ///< whole-system mu (Eq. 9)
  int controlled_directions = 0;
};

struct ExperimentResult {
  std::string scenario;
  std::uint64_t seed = 0;
  core::ProcessModel model;
  Eigen::VectorXd true_gains;
  std::optional<ident::IdentificationResult> identification;  ///< bump mode only
  SvdSummary svd;
  std::vector<ArmMetrics> arms;
  std::vector<ArmRecorder> records;  ///< with time series when keep_series
};

/// Identification of the scenario (bump tests on an in-process plant, or the given model).
core::ProcessModel identify_in_process(const config::Scenario& s, std::uint64_t seed,
                                       std::optional<ident::IdentificationResult>* details = nullptr);

SvdSummary summarize_svd(const config::Scenario& s, const core::ProcessModel& model);

ExperimentResult run_in_process(const config::Scenario& s, std::uint64_t seed, bool keep_series);

}  // namespace cdlab::experiment
