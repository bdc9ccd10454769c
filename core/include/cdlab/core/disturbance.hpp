#pragma once
// Output disturbance profiles (docs/DESIGN.md §7).
//
// Periodic AR(1): a stationary Gaussian profile on a circle whose covariance is circulant with
// spectrum S_k = (1 - rho^2) / (1 - 2 rho cos(2 pi k / n) + rho^2), normalised so that the
// variance of each point is exactly 1, then scaled by sigma_d. Drawn as R diag(sqrt(S)) w with
// w standard normal from the run's seeded generator.
// Flat-web AR(1): d_0 ~ N(0,1), d_i = rho d_{i-1} + sqrt(1-rho^2) e_i, times sigma_d.

#include <Eigen/Dense>
#include <random>

namespace cdlab::core {

/// The generator used for every random draw in cdlab (seeded, recorded in the run's output).
using Rng = std::mt19937_64;

/// Spectrum S_k of the periodic AR(1), one value per column of R (expanded pairs), normalised
/// to mean 1 (so the per-point variance is 1).
Eigen::VectorXd periodic_ar1_spectrum(int n, double rho);

Eigen::VectorXd periodic_ar1(int n, double rho, double sigma, Rng& rng);
Eigen::VectorXd flat_ar1(int n, double rho, double sigma, Rng& rng);

/// n independent N(0, sigma^2) draws written into out (no allocation), in index order, from a
/// fresh std::normal_distribution<double> per call. Its algorithm is library-specific: a seed
/// reproduces the same draws with libstdc++ (cdlab's toolchain), not across standard libraries.
/// periodic_ar1 and flat_ar1 draw their n variates through this function, then transform them;
/// they throw std::invalid_argument for n < 1, |rho| >= 1 or sigma < 0.
void gaussian_noise(Rng& rng, double sigma, Eigen::Ref<Eigen::VectorXd> out);

}  // namespace cdlab::core
