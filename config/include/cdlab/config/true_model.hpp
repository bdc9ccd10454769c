#pragma once
// The plant's own model (an oracle arm's, [[arms]] model = "true"; docs/DESIGN.md §7). It lives
// in config, beside true_gains, because everyone that designs on it has the scenario: the
// in-process experiment and every controller node, which computes it from the scenario text its
// RESET carries (no topic brings it, so no participant can pass off another model as the truth).

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/process_model.hpp"

namespace cdlab::config {

/// The true steady-state model of the scenario's plant as a core::ProcessModel:
///  - circulant: the plant's parameters, gains = F c by spatial frequency (U = V = R);
///  - toeplitz, general: the signed pseudo-SVD of the true matrix (u, v, gains), parameters
///    as an identification would give them (toeplitz: c; general: the matrix row by row);
///  - tau, theta and noise_variance of the plant, gain radii 0, no parameter covariance;
///  - confident: every gain except those at rounding level (|g| <= 64 n eps max|g|), which
///    are exact zeros of the plant whose sign no model can know (the pseudo-SVD of a singular
///    matrix gives 1e-17 there, and inverting that would be absurd);
///  - version 1, like every first model of a run.
/// Throws std::invalid_argument (from ProcessModel::validate) if the result were unusable.
core::ProcessModel true_model(const Scenario& s);

}  // namespace cdlab::config
