#pragma once
// Structured singular value of a 2 x 2 complex matrix M for the structure
// Delta = diag(delta_1, delta_2), delta_i complex scalars (the input and gain uncertainty of
// one SVD direction, paper Eq. 18):
//
//     mu(M) = 1 / min{ sigma_max(Delta) : det(I - M Delta) = 0 }.
//
// Two 1x1 full complex blocks satisfy 2S + F = 2 <= 3 (Packard and Doyle 1993), so mu equals
// its D-scaled upper bound exactly:
//
//     mu(M) = inf_{d > 0} sigma_max(D M D^-1),   D = diag(d, 1).
//
// Closed form. D M D^-1 = [m11, d m12; m21/d, m22] has a determinant independent of d, and
// for a 2x2 matrix A, sigma_max(A)^2 = (F + sqrt(F^2 - 4|det A|^2)) / 2 with F = ||A||_F^2,
// which increases with F. F(d) = |m11|^2 + |m22|^2 + d^2 |m12|^2 + |m21|^2 / d^2 is smallest
// at d^2 = |m21| / |m12|, F* = |m11|^2 + |m22|^2 + 2 |m12 m21|, hence
//
//     mu(M) = sqrt((F* + sqrt(F*^2 - 4 |m11 m22 - m12 m21|^2)) / 2).
//
// (When m12 or m21 is zero the infimum is approached as d -> 0 or infinity and the formula
// gives its limit max(|m11|, |m22|).)

#include <Eigen/Dense>

namespace cdlab::svd {

/// Exact mu for two complex scalar blocks (closed form above). Dimensionless.
double mu_two_scalar(const Eigen::Matrix2cd& m);

/// sigma_max(D M D^-1) with D = diag(d, 1), d > 0.
double scaled_sigma_max(const Eigen::Matrix2cd& m, double d);

struct ScalingMinimum {
  double mu = 0.0;      ///< min over d of sigma_max(D M D^-1)
  double d = 1.0;       ///< the minimising scaling
  int evaluations = 0;  ///< sigma_max evaluations used (bracketing + Brent)
};

/// The same infimum found numerically: bracket the minimum in x = ln d by expanding steps
/// from x = 0 (|x| capped at 60), then Brent's method (boost::math::tools::brent_find_minima).
/// sigma_max(D M D^-1) is quasi-convex in ln d, so the bracket holds the global minimum.
ScalingMinimum mu_two_scalar_brent(const Eigen::Matrix2cd& m);

}  // namespace cdlab::svd
