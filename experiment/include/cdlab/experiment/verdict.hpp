#pragma once
// Whether an experiment's results are results: an arm whose metrics are not finite, or that
// never closed the loop (no applied input came from a command: every one was refused by the
// plant's command guard or the input was held), is a failed arm, not a candidate winner.
// `cdlab run` exits 1 naming such arms (after writing the run folder, which says the same);
// non-finite metrics fail the run or the Monte Carlo seed at once (require_finite).

#include <stdexcept>
#include <string>
#include <vector>

#include "cdlab/experiment/in_process.hpp"
#include "cdlab/experiment/metrics.hpp"

namespace cdlab::experiment {

/// "sigma_final = nan, two_sigma_final = nan" for the metrics that are not finite; empty if
/// all are.
std::string non_finite_metrics(const ArmMetrics& a);

/// Throws std::runtime_error naming the arm and its non-finite metrics.
void require_finite(const ArmMetrics& a);

/// The arm ran samples and at least one applied input was a command (ArmMetrics::commanded).
bool closed_loop(const ArmMetrics& a);

/// One failed arm of a result and why, for people ("never closed the loop: ...").
struct ArmFailure {
  std::string arm;
  std::string why;
};

/// Every arm of `r` that is not finite or never closed the loop, in the scenario's order.
std::vector<ArmFailure> failed_arms(const ExperimentResult& r);

/// The plant's refusal events of every arm (kind "refused", as the run recorded them), as
/// "arm A: plant refused N command(s) from 'X' (none applied)".
std::vector<std::string> refused_commands(const ExperimentResult& r);

}  // namespace cdlab::experiment
