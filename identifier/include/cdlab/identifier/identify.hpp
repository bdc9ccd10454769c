#pragma once
// Whole identification (docs/DESIGN.md §4): bump data -> least squares -> gains and intervals ->
// dynamics -> core::ProcessModel, plus a report comparing with the true model when known.

#include <Eigen/Dense>
#include <cstdint>
#include <optional>
#include <string>

#include "cdlab/core/process_model.hpp"
#include "cdlab/core/structure.hpp"
#include "cdlab/identifier/bump_test_runner.hpp"
#include "cdlab/identifier/dynamics_fit.hpp"
#include "cdlab/identifier/least_squares.hpp"

namespace cdlab::ident {

struct IdentifierSettings {
  core::StructureKind structure = core::StructureKind::circulant;
  int parameters = 3;  ///< m (the structure's parameter count; general: ignored, n*n)
  LeastSquaresSettings least_squares;
  bool fit_dynamics = true;  ///< false: keep prior_tau / prior_theta
  double prior_tau = 1.0;    ///< used when the dynamics are not fitted
  double prior_theta = 1.0;
  DynamicsFitSettings dynamics;
  void validate() const;
};

/// Every distinct gain (circulant) or direction gain (others).
struct IdentificationReport {
  Eigen::VectorXd estimate;
  Eigen::VectorXd radius;
  Eigen::VectorXd truth;  ///< empty when no true model was given
  std::vector<bool> confident;
  int unsure = 0;                 ///< intervals containing zero
  int misidentified = -1;         ///< sign(estimate) != sign(truth); -1 without truth
  int misidentified_unsure = -1;  ///< of those, how many were flagged unsure
};

/// Counts from a gain estimate (truth optional, same length as the gains).
IdentificationReport make_report(const GainEstimate& estimate,
                                 const std::optional<Eigen::VectorXd>& truth = std::nullopt);

enum class IdentifyStatus { ok, fit_failed, dynamics_failed };
const char* to_string(IdentifyStatus status);

struct IdentificationResult {
  IdentifyStatus status = IdentifyStatus::ok;
  std::string message;
  core::ProcessModel model;
  IdentificationReport report;
  ParameterFit fit;
  DynamicsFit dynamics;
};

/// c_true (optional): the true parameters for the report. The model's version is `version`.
/// A failed dynamics fit keeps the priors and returns dynamics_failed with the model filled.
IdentificationResult identify(const BumpData& data, int n, const IdentifierSettings& settings,
                              const std::optional<Eigen::VectorXd>& c_true = std::nullopt,
                              std::uint32_t version = 1);

}  // namespace cdlab::ident
