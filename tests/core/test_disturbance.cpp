// Disturbances (docs/DESIGN.md §7). Periodic AR(1): the covariance R diag(S) R^T must equal the
// aliased AR(1) autocorrelation r_h = (rho^h + rho^(n-h)) / (1 + rho^n) (closed form), and
// sampled draws must reproduce S per column. Tolerances are 5 standard errors: a column's
// mean of N squared N(0, S) draws divided by S has standard error sqrt(2/N) (chi-square);
// a lag-1 product mean has standard error sqrt((1 + r^2)/N) for unit-variance normals, and
// a sample correlation (1 - r^2)/sqrt(N).
#include <gtest/gtest.h>

#include <cmath>

#include "cdlab/core/disturbance.hpp"
#include "cdlab/core/pseudo_svd.hpp"

namespace cdlab::core {
namespace {

double aliased_correlation(int n, double rho, int h) {
  return (std::pow(rho, h) + std::pow(rho, n - h)) / (1.0 + std::pow(rho, n));
}

TEST(CoreDisturbance, PeriodicSpectrumMatchesClosedFormCovariance) {
  for (int n : {5, 6, 45}) {
    for (double rho : {0.0, 0.5, 0.8, 0.95, -0.3}) {
      const Eigen::VectorXd s = periodic_ar1_spectrum(n, rho);
      ASSERT_EQ(s.size(), n);
      EXPECT_NEAR(s.mean(), 1.0, 1e-12);
      const Eigen::MatrixXd r = real_fourier_matrix(n);
      const Eigen::MatrixXd cov = r * s.asDiagonal() * r.transpose();
      double worst = 0.0;
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          const int h = std::abs(i - j);
          worst = std::max(worst, std::abs(cov(i, j) - aliased_correlation(n, rho, h)));
        }
      }
      EXPECT_LT(worst, 1e-12) << "n=" << n << " rho=" << rho;
    }
  }
  EXPECT_THROW(periodic_ar1_spectrum(5, 1.0), std::invalid_argument);
}

TEST(CoreDisturbance, PeriodicSampleSpectrumAndVariance) {
  const int n = 45;
  const double rho = 0.95;
  const int draws = 4000;
  const Eigen::VectorXd s = periodic_ar1_spectrum(n, rho);
  const Eigen::MatrixXd rt = real_fourier_matrix(n).transpose();  // dense, independent of FFTW
  Rng rng(2024);
  Eigen::VectorXd modal_power = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd point_power = Eigen::VectorXd::Zero(n);
  double lag1 = 0.0;
  for (int k = 0; k < draws; ++k) {
    const Eigen::VectorXd d = periodic_ar1(n, rho, 1.0, rng);
    modal_power += (rt * d).cwiseAbs2();
    point_power += d.cwiseAbs2();
    for (int i = 0; i < n; ++i) lag1 += d(i) * d((i + 1) % n);
  }
  modal_power /= draws;
  point_power /= draws;
  lag1 /= static_cast<double>(draws) * n;
  const double se_power = std::sqrt(2.0 / draws);  // 0.0224
  const Eigen::VectorXd ratio = modal_power.cwiseQuotient(s);
  EXPECT_LT((ratio.array() - 1.0).abs().maxCoeff(), 5.0 * se_power);
  EXPECT_LT((point_power.array() - 1.0).abs().maxCoeff(), 5.0 * se_power);
  const double r1 = aliased_correlation(n, rho, 1);  // 0.9593
  EXPECT_NEAR(lag1, r1, 5.0 * std::sqrt((1.0 + r1 * r1) / draws));
  // The sample correlation (normalised by the sample variance) is much sharper: its
  // standard error is (1 - r^2)/sqrt(N) for bivariate normals.
  EXPECT_NEAR(lag1 / point_power.mean(), r1, 5.0 * (1.0 - r1 * r1) / std::sqrt(draws));
  ::testing::Test::RecordProperty("modal_ratio_max_dev",
                                  std::to_string((ratio.array() - 1.0).abs().maxCoeff()));
}

TEST(CoreDisturbance, PeriodicScalesBySigmaAndIsReproducible) {
  Rng a(7), b(7), c(8);
  const Eigen::VectorXd d1 = periodic_ar1(5, 0.8, 0.12, a);
  const Eigen::VectorXd d2 = periodic_ar1(5, 0.8, 1.0, b);
  EXPECT_LT((d1 - 0.12 * d2).cwiseAbs().maxCoeff(), 1e-15);
  Rng a2(7);
  EXPECT_EQ(periodic_ar1(5, 0.8, 0.12, a2), d1);  // same seed -> identical draws
  EXPECT_GT((periodic_ar1(5, 0.8, 0.12, c) - d1).cwiseAbs().maxCoeff(), 0.0);
}

TEST(CoreDisturbance, FlatAr1Correlation) {
  const int n = 100;
  const double rho = 0.8;
  const int draws = 10000;
  Rng rng(99);
  Eigen::VectorXd var = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd lag = Eigen::VectorXd::Zero(n - 1);
  for (int k = 0; k < draws; ++k) {
    const Eigen::VectorXd d = flat_ar1(n, rho, 1.0, rng);
    var += d.cwiseAbs2();
    lag += d.head(n - 1).cwiseProduct(d.tail(n - 1));
  }
  var /= draws;
  lag /= draws;
  const double se_var = std::sqrt(2.0 / draws);
  const double se_lag = std::sqrt((1.0 + rho * rho) / draws);
  EXPECT_LT((var.array() - 1.0).abs().maxCoeff(), 5.0 * se_var);
  for (int i : {0, n / 2, n - 2}) EXPECT_NEAR(lag(i), rho, 5.0 * se_lag) << "i=" << i;
  EXPECT_NEAR(lag.mean(), rho, 5.0 * se_lag);
  for (int i : {0, n / 2, n - 2}) {
    const double corr = lag(i) / std::sqrt(var(i) * var(i + 1));
    EXPECT_NEAR(corr, rho, 5.0 * (1.0 - rho * rho) / std::sqrt(draws)) << "i=" << i;
  }
  Rng a(3), b(3);
  EXPECT_EQ(flat_ar1(n, rho, 0.5, a), flat_ar1(n, rho, 0.5, b));
  EXPECT_THROW(flat_ar1(n, -1.0, 0.5, a), std::invalid_argument);
  EXPECT_THROW(flat_ar1(n, 0.5, -0.5, a), std::invalid_argument);
}

TEST(CoreDisturbance, GaussianNoiseMomentsAndReproducibility) {
  const int n = 20000;
  Eigen::VectorXd x(n), y(n);
  Rng a(5), b(5);
  gaussian_noise(a, 0.2, x);
  gaussian_noise(b, 0.2, y);
  EXPECT_EQ(x, y);
  // mean: sd 0.2/sqrt(n); variance: relative sd sqrt(2/n). 5 standard errors each.
  EXPECT_NEAR(x.mean(), 0.0, 5.0 * 0.2 / std::sqrt(n));
  EXPECT_NEAR(x.squaredNorm() / n / 0.04, 1.0, 5.0 * std::sqrt(2.0 / n));
}

}  // namespace
}  // namespace cdlab::core
