// The spatial power spectrum (spectrum.hpp) against closed forms: a cosine of frequency k has
// all its power at k (A^2 / 2, A^2 at k = 0 and Nyquist), Parseval (the powers sum to the
// mean square of the profile), and the band split.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cdlab/report/spectrum.hpp"

namespace cdlab::orchestrator {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::VectorXd cosine(int n, int k, double amplitude, double phase) {
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) y(i) = amplitude * std::cos(2.0 * kPi * k * i / n + phase);
  return y;
}

TEST(SpatialSpectrum, CosineHasAllItsPowerAtItsFrequency) {
  for (const int n : {45, 16, 5}) {
    const SpectralBasis basis = fourier_basis(n);
    ASSERT_EQ(basis.components, n / 2 + 1);
    for (int k = 0; k <= n / 2; ++k) {
      const double a = 0.3;
      // cos^2 averages to 1/2 over whole periods, except at k = 0 and Nyquist (phase 0: the
      // profile is a, or a (-1)^i, and its mean square a^2).
      const bool flat = k == 0 || 2 * k == n;
      const double phase = flat ? 0.0 : 0.7;
      const double expected = flat ? a * a : a * a / 2.0;
      const auto sp = spatial_spectrum({cosine(n, k, a, phase)}, basis);
      EXPECT_EQ(sp.samples, 1);
      EXPECT_NEAR(sp.total, expected, 1e-14) << "n " << n << " k " << k;
      for (int c = 0; c < basis.components; ++c)
        EXPECT_NEAR(sp.power(c), c == k ? expected : 0.0, 1e-14)
            << "n " << n << " k " << k << " component " << c;
      EXPECT_FALSE(sp.band_known);
    }
  }
}

TEST(SpatialSpectrum, ParsevalOverSeveralProfiles) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 0.2);
  const int n = 45;
  std::vector<Eigen::VectorXd> profiles;
  double mean_square = 0.0;
  for (int k = 0; k < 30; ++k) {
    Eigen::VectorXd y(n);
    for (int i = 0; i < n; ++i) y(i) = g(rng);
    double ms = 0.0;
    for (int i = 0; i < n; ++i) ms += y(i) * y(i);
    mean_square += ms / n / 30.0;
    profiles.push_back(y);
  }
  const auto sp = spatial_spectrum(profiles, fourier_basis(n));
  EXPECT_EQ(sp.samples, 30);
  EXPECT_NEAR(sp.total, mean_square, 1e-14);
  EXPECT_NEAR(sp.power.sum(), mean_square, 1e-13);
}

TEST(SpatialSpectrum, BandSplitByFourierColumns) {
  const int n = 16;
  const SpectralBasis basis = fourier_basis(n);
  // Manipulated: frequencies 0..2 (columns 0..4). Profile: cos at k = 1 (a = 1) plus a cos
  // at k = 5 (a = 0.5): powers 1/2 in the band, 1/8 outside it.
  std::vector<bool> mask(n, false);
  for (int j = 0; j <= 4; ++j) mask[j] = true;
  const Eigen::VectorXd y = cosine(n, 1, 1.0, 0.3) + cosine(n, 5, 0.5, -1.1);
  const auto sp = spatial_spectrum({y}, basis, mask);
  ASSERT_TRUE(sp.band_known);
  EXPECT_NEAR(sp.manipulated, 0.5, 1e-14);
  EXPECT_NEAR(sp.left_alone, 0.125, 1e-14);
  EXPECT_NEAR(sp.manipulated + sp.left_alone, sp.total, 1e-14);
  for (int c = 0; c < basis.components; ++c)
    EXPECT_EQ(sp.manipulated_share(c), c <= 2 ? 1.0 : 0.0) << c;
  // The same band as a subspace (the columns of R themselves) gives the same split.
  Eigen::MatrixXd cols = basis.directions.leftCols(5);
  const auto by_matrix = spatial_spectrum({y}, basis, cols);
  EXPECT_NEAR(by_matrix.manipulated, 0.5, 1e-14);
  EXPECT_NEAR(by_matrix.left_alone, 0.125, 1e-14);
  for (int c = 0; c < basis.components; ++c)
    EXPECT_NEAR(by_matrix.manipulated_share(c), c <= 2 ? 1.0 : 0.0, 1e-14) << c;
  // Nothing manipulated: everything is left alone.
  const auto none = spatial_spectrum({y}, basis, Eigen::MatrixXd(n, 0));
  EXPECT_EQ(none.manipulated, 0.0);
  EXPECT_NEAR(none.left_alone, 0.625, 1e-14);
}

TEST(SpatialSpectrum, GeneralDirectionsAndAPartialOverlap) {
  // Directions of a random orthonormal basis; a profile 2 q_0 - q_3 (n = 6) has power 4/6 on
  // direction 0 and 1/6 on direction 3.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  const int n = 6;
  Eigen::MatrixXd m(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m(i, j) = g(rng);
  const Eigen::MatrixXd q = m.householderQr().householderQ();
  const SpectralBasis basis = direction_basis(q);
  const Eigen::VectorXd y = 2.0 * q.col(0) - q.col(3);
  // The band: span of (q_0 + q_3) / sqrt 2 — half of direction 0 and half of direction 3.
  const Eigen::MatrixXd c = (q.col(0) + q.col(3)) / std::sqrt(2.0);
  const auto sp = spatial_spectrum({y}, basis, c);
  EXPECT_NEAR(sp.power(0), 4.0 / n, 1e-14);
  EXPECT_NEAR(sp.power(3), 1.0 / n, 1e-14);
  EXPECT_NEAR(sp.total, 5.0 / n, 1e-14);
  // (c^T y)^2 = (2 - 1)^2 / 2 = 1/2; the rest 5 - 1/2.
  EXPECT_NEAR(sp.manipulated, 0.5 / n, 1e-14);
  EXPECT_NEAR(sp.left_alone, 4.5 / n, 1e-14);
  EXPECT_NEAR(sp.manipulated_share(0), 0.5, 1e-14);
  EXPECT_NEAR(sp.manipulated_share(3), 0.5, 1e-14);
  EXPECT_NEAR(sp.manipulated_share(1), 0.0, 1e-14);
}

TEST(SpatialSpectrum, BadInputIsRefusedAndNoProfilesGiveZero) {
  const SpectralBasis basis = fourier_basis(5);
  EXPECT_THROW(spatial_spectrum({Eigen::VectorXd::Zero(4)}, basis), std::invalid_argument);
  EXPECT_THROW(spatial_spectrum({}, basis, std::vector<bool>(4, true)), std::invalid_argument);
  EXPECT_THROW(spatial_spectrum({}, basis, Eigen::MatrixXd(4, 1)), std::invalid_argument);
  EXPECT_THROW(fourier_basis(0), std::invalid_argument);
  EXPECT_THROW(direction_basis(Eigen::MatrixXd(3, 2)), std::invalid_argument);
  SpectralBasis broken = basis;
  broken.component[2] = 7;
  EXPECT_THROW(spatial_spectrum({}, broken), std::invalid_argument);
  const auto empty = spatial_spectrum({}, basis, std::vector<bool>(5, true));
  EXPECT_EQ(empty.samples, 0);
  EXPECT_EQ(empty.total, 0.0);
  EXPECT_EQ(empty.power.size(), 3);
  EXPECT_EQ(empty.power.sum(), 0.0);
}

}  // namespace
}  // namespace cdlab::orchestrator
