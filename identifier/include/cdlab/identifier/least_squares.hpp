#pragma once
// Least-squares fit of the structure parameters and confidence intervals of the gains
// (docs/DESIGN.md §4, paper "Identification" and Figures 6, 12).
//
// Every scan s gives y_s = G(c) u_s + v_s = Phi(u_s) c + v_s (core::Structure::regressor),
// v ~ N(0, sigma_v^2 I). Stacking the N = n * scans rows, Phi c = y:
//     c_hat = argmin ||Phi c - y||^2            (column-pivoted Householder QR, no normal
//     equations) Cov(c_hat) = sigma^2 (Phi^T Phi)^-1 = sigma^2 P R^-1 R^-T P^T   (from the same QR)
// with sigma^2 the known noise variance or, as an option, s^2 = RSS / (N - m); the interval
// quantile is then Student-t with N - m degrees of freedom instead of normal (1.96 at 95%).
//
// Gains. Circulant (U = V = R known a priori): distinct gains Lambda = F c_hat with
// F = core::circulant_gain_map(n, m), exactly linear, Cov(Lambda) = F Cov(c) F^T.
// Other structures: G(c_hat) = U diag(lambda) V^T by core::pseudo_svd; to first order
//     d lambda_i = u_i^T dG v_i = sum_j (u_i^T G(e_j) v_i) dc_j = J_ij dc_j
// (the derivative of a simple singular value/eigenvalue, U and V held fixed), so
// Cov(lambda) ~= J Cov(c) J^T. It assumes distinct gains (a repeated one has no unique
// direction) and is accurate while the radius is small against the gap between gains.
// In both cases radius_i = q sd_i, and the sign is known with confidence (`confident`) when
// |lambda_i| > radius_i, i.e. the interval excludes zero.

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "cdlab/core/structure.hpp"
#include "cdlab/identifier/bump_test_runner.hpp"

namespace cdlab::ident {

struct LeastSquaresSettings {
  double noise_variance = 0.04;    ///< known sigma_v^2 (docs/DESIGN.md §7), profile units^2
  bool estimate_variance = false;  ///< use s^2 = RSS/(N-m) and Student-t quantiles instead
  double confidence = 0.95;        ///< two-sided interval level, 0 < confidence < 1
  /// Relative tolerance on |R_ii| / |R_00| below which Phi counts as rank deficient.
  double rank_tolerance = 1e-10;
  /// Throws std::invalid_argument naming the field (variance <= 0 without estimation, ...).
  void validate() const;
};

enum class FitStatus { ok, rank_deficient, too_few_observations };
const char* to_string(FitStatus status);

struct ParameterFit {
  FitStatus status = FitStatus::ok;
  std::string message;          ///< why, when status != ok
  Eigen::VectorXd c;            ///< c_hat
  Eigen::MatrixXd covariance;   ///< Cov(c_hat)
  double noise_variance = 0.0;  ///< sigma^2 used (known or estimated)
  double rss = 0.0;             ///< residual sum of squares
  int observations = 0;         ///< N
  int dof = 0;                  ///< N - m
  double quantile = 0.0;        ///< z or t used for the radii
  int rank = 0;
};

/// Fits c from (u_s, y_s) pairs; the vectors must have equal length and every entry size n.
ParameterFit fit_parameters(const core::Structure& structure,
                            const std::vector<Eigen::VectorXd>& inputs,
                            const std::vector<Eigen::VectorXd>& outputs,
                            const LeastSquaresSettings& settings);
/// Same from a runner's scans.
ParameterFit fit_parameters(const core::Structure& structure, const BumpData& data,
                            const LeastSquaresSettings& settings);

struct GainEstimate {
  Eigen::VectorXd gains;  ///< circulant: distinct gains by spatial frequency; else per direction
  Eigen::MatrixXd covariance;   ///< Cov(gains)
  Eigen::VectorXd sd;           ///< sqrt(diag(covariance))
  Eigen::VectorXd radius;       ///< quantile * sd
  std::vector<bool> confident;  ///< |gain| > radius
  Eigen::MatrixXd u;            ///< output directions (empty for circulant: U = R)
  Eigen::MatrixXd v;            ///< input directions (empty for circulant: V = R)
};

/// Non-circulant first-order map: J_ij = u_i^T G(e_j) v_i (columns u_i, v_i of u, v), so
/// d lambda = J dc. (The circulant map is core::circulant_gain_map, exact.)
Eigen::MatrixXd direction_gain_jacobian(const core::Structure& structure, const Eigen::MatrixXd& u,
                                        const Eigen::MatrixXd& v);

/// Requires fit.status == ok (std::invalid_argument otherwise).
GainEstimate estimate_gains(const core::Structure& structure, const ParameterFit& fit);

/// True gains comparable with an estimate: circulant F c_true; others u_i^T G_true v_i along
/// the estimated directions (the true plant's gain in the directions the controller will use).
Eigen::VectorXd true_gains(const core::Structure& structure, const GainEstimate& estimate,
                           const Eigen::VectorXd& c_true);

}  // namespace cdlab::ident
