// mu for two complex scalar blocks against brute force (mu.hpp).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <random>

#include "cdlab/svd/mu.hpp"

namespace cdlab::svd {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix2cd random_matrix(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> scale(-2.0, 2.0);
  Eigen::Matrix2cd m;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      m(i, j) = std::pow(10.0, scale(rng)) * std::complex<double>(n(rng), n(rng));
  return m;
}

// Upper bound by brute force: sigma_max(D M D^-1) on a dense grid in log d, then a second
// dense grid around the best point (at the optimum both singular values can coincide, where
// the function has a kink and a single grid converges only linearly).
double sigma_scaled_svd(const Eigen::Matrix2cd& m, double x) {
  Eigen::Matrix2cd a = m;
  a(0, 1) *= std::exp(x);
  a(1, 0) /= std::exp(x);
  return Eigen::JacobiSVD<Eigen::Matrix2cd>(a).singularValues()(0);
}

double grid_upper_bound(const Eigen::Matrix2cd& m) {
  double best = 1e300, best_x = 0.0;
  for (int i = 0; i <= 20000; ++i) {
    const double x = -20.0 + 40.0 * i / 20000.0;
    const double v = sigma_scaled_svd(m, x);
    if (v < best) best = v, best_x = x;
  }
  const double c = best_x;
  for (int i = -2000; i <= 2000; ++i) {
    best = std::min(best, sigma_scaled_svd(m, c + 2e-3 * i / 1000.0));
  }
  return best;
}

// Lower bound by brute force: for complex scalar blocks mu = max over unit-modulus
// Delta = diag(e^{i a}, e^{i b}) of rho(M Delta) (the smallest destabilising Delta scaled by
// 1/rho makes det(I - M Delta) = 0). One common phase does not change rho, so b = 0.
double rho_phase(const Eigen::Matrix2cd& m, double a) {
  Eigen::Matrix2cd md = m;
  md.col(0) *= std::polar(1.0, a);
  const Eigen::Vector2cd ev = Eigen::ComplexEigenSolver<Eigen::Matrix2cd>(md).eigenvalues();
  return std::max(std::abs(ev(0)), std::abs(ev(1)));
}

double phase_lower_bound(const Eigen::Matrix2cd& m) {
  double best = 0.0, best_a = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double a = 2.0 * kPi * i / 10000.0;
    const double v = rho_phase(m, a);
    if (v > best) best = v, best_a = a;
  }
  const double h = 2.0 * kPi / 10000.0;
  for (int i = -1000; i <= 1000; ++i) best = std::max(best, rho_phase(m, best_a + h * i / 1000.0));
  return best;
}

TEST(SvdMu, ClosedFormMatchesBruteForceOnRandomMatrices) {
  std::mt19937_64 rng(20240601);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Matrix2cd m = random_matrix(rng);
    const double mu = mu_two_scalar(m);
    const double upper = grid_upper_bound(m);
    const double lower = phase_lower_bound(m);
    const double scale = std::max(mu, 1e-12);
    // Both searches end on a grid of step 2e-6 (log d) or 6e-7 rad (phase) around the best
    // coarse point, so a kink at the optimum costs at most a few 1e-6 relative.
    EXPECT_NEAR(mu, upper, 1e-5 * scale) << "trial " << trial;
    EXPECT_NEAR(mu, lower, 1e-5 * scale) << "trial " << trial;
    EXPECT_LE(lower, mu * (1.0 + 1e-12)) << "a lower bound above mu, trial " << trial;
  }
}

TEST(SvdMu, BrentMatchesClosedForm) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix2cd m = random_matrix(rng);
    const double mu = mu_two_scalar(m);
    const ScalingMinimum b = mu_two_scalar_brent(m);
    EXPECT_NEAR(b.mu, mu, 1e-9 * mu) << "trial " << trial;
    EXPECT_NEAR(scaled_sigma_max(m, b.d), mu, 1e-9 * mu);
    EXPECT_LT(b.evaluations, 200);
  }
}

TEST(SvdMu, DiagonalAndTriangularLimits) {
  Eigen::Matrix2cd m;
  m << std::complex<double>(0.3, 0.4), 0.0, 2.0, std::complex<double>(0.0, -0.7);
  // Triangular: mu = max |diagonal| (no loop through both deltas).
  EXPECT_NEAR(mu_two_scalar(m), 0.7, 1e-12);
  EXPECT_NEAR(mu_two_scalar_brent(m).mu, 0.7, 1e-6);
  // Rank one m = a b^T: mu = |a1 b1| + |a2 b2| (classic result for rank-one M).
  const Eigen::Vector2cd a(std::complex<double>(1.0, 2.0), std::complex<double>(-0.5, 0.1));
  const Eigen::Vector2cd b(std::complex<double>(0.2, -0.3), std::complex<double>(1.5, 0.5));
  const Eigen::Matrix2cd r1 = a * b.transpose();
  EXPECT_NEAR(mu_two_scalar(r1), std::abs(a(0) * b(0)) + std::abs(a(1) * b(1)), 1e-12);
}

}  // namespace
}  // namespace cdlab::svd
