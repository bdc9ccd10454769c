// Measurement noise statistics, reproducibility and the output disturbance (docs/DESIGN.md §3, §7).

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <vector>

#include "cdlab/core/disturbance.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "plant_test_util.hpp"

namespace cdlab::plant {
namespace {

using test::paper_g;
using test::paper_settings;

TEST(PlantNoise, SampleMeanAndVarianceMatchSigma) {
  // With zero input and disturbance, y = v. 2500 samples x 5 sensors = 12500 draws.
  PlantSettings s = paper_settings(1.0);
  s.noise_sigma = 0.2;
  PlantSimulator plant(s);
  plant.reset(12345, Eigen::VectorXd::Zero(5), true);
  std::vector<double> draws;
  for (int k = 0; k < 2500; ++k) {
    for (int i = 0; i < 5; ++i) draws.push_back(plant.measure()(i));
    plant.advance();
  }
  const double n = static_cast<double>(draws.size());
  double mean = 0.0;
  for (double v : draws) mean += v;
  mean /= n;
  double var = 0.0, lag1 = 0.0;
  for (std::size_t j = 0; j < draws.size(); ++j) {
    var += (draws[j] - mean) * (draws[j] - mean);
    if (j > 0) lag1 += (draws[j] - mean) * (draws[j - 1] - mean);
  }
  var /= n - 1.0;
  const double sigma2 = 0.04;
  const double se_mean = std::sqrt(sigma2 / n);
  const double se_var =
      sigma2 * std::sqrt(2.0 / (n - 1.0));  // Gaussian: Var(s^2) = 2 sigma^4/(n-1)
  std::cout << "[ info ] " << draws.size() << " draws: mean " << mean << " (SE " << se_mean
            << "), variance " << var << " (SE " << se_var << ")\n";
  EXPECT_LE(std::abs(mean), 4.0 * se_mean) << "mean " << mean;
  EXPECT_LE(std::abs(var - sigma2), 4.0 * se_var) << "variance " << var;
  // Independence between consecutive draws (across sensors and samples): |r1| <= 4 / sqrt(n).
  EXPECT_LE(std::abs(lag1 / (var * (n - 1.0))), 4.0 / std::sqrt(n));
}

TEST(PlantNoise, DrawOrderIsOneGaussianNoiseCallPerSample) {
  // The documented order: on arrival at sample k, one core::gaussian_noise call of n values.
  PlantSettings s = paper_settings(1.0);
  PlantSimulator plant(s);
  plant.reset(99, Eigen::VectorXd::Zero(5), true);
  core::Rng rng(99);
  Eigen::VectorXd v(5);
  for (int k = 0; k < 20; ++k) {
    core::gaussian_noise(rng, s.noise_sigma, v);
    for (int i = 0; i < 5; ++i) EXPECT_EQ(plant.noise()(i), v(i)) << "k " << k << " i " << i;
    EXPECT_EQ((plant.measure() - plant.noise_free_output() - plant.noise()).cwiseAbs().maxCoeff(),
              0.0);
    plant.advance();
  }
}

std::vector<double> y_stream(std::uint64_t seed) {
  PlantSettings s = paper_settings(0.37);
  PlantSimulator plant(s);
  core::Rng drng(5);
  const Eigen::VectorXd d = core::periodic_ar1(5, 0.8, 0.12, drng);
  plant.reset(seed, d, true);
  std::vector<double> out;
  for (int k = 0; k < 200; ++k) {
    Eigen::VectorXd u = -0.3 * plant.measure();  // a crude proportional loop
    plant.apply(u);
    for (int i = 0; i < 5; ++i) out.push_back(plant.measure()(i));
    plant.advance();
  }
  return out;
}

TEST(PlantDeterminism, SameSeedIsBitIdenticalDifferentSeedDiffers) {
  const auto a = y_stream(2024), b = y_stream(2024), c = y_stream(2025);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  int differ = 0;
  for (std::size_t j = 0; j < a.size(); ++j) differ += a[j] != c[j] ? 1 : 0;
  EXPECT_GT(differ, static_cast<int>(a.size()) - 5);
}

TEST(PlantDeterminism, ResetReproducesTheSameRun) {
  PlantSimulator plant(paper_settings(1.0));
  auto run = [&] {
    plant.reset(7, Eigen::VectorXd::Constant(5, 0.1), true);
    std::vector<double> out;
    for (int k = 0; k < 50; ++k) {
      plant.apply(Eigen::VectorXd::Constant(5, 0.01 * k));
      plant.advance();
      for (int i = 0; i < 5; ++i) out.push_back(plant.measure()(i));
    }
    return out;
  };
  EXPECT_EQ(run(), run());
}

TEST(PlantDisturbance, OutputIsStateplusStepDisturbance) {
  PlantSimulator plant(paper_settings(0.37));
  Eigen::VectorXd d(5);
  d << 0.1, -0.2, 0.05, 0.3, -0.15;
  plant.reset(1, d, false);
  // The step acts from t = 0: y_0 = d with the plant at rest.
  EXPECT_EQ((plant.measure() - d).cwiseAbs().maxCoeff(), 0.0);
  Eigen::VectorXd u = Eigen::VectorXd::Constant(5, 0.4);
  plant.apply(u);
  const Eigen::VectorXd gu = paper_g() * u;
  for (int k = 0; k < 60; ++k) {
    plant.advance();
    const double t = plant.time();
    EXPECT_EQ((plant.measure() - (plant.state() + d)).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(plant.noise_free_output(), plant.measure());
    const Eigen::VectorXd x_exact =
        t > 0.37 ? Eigen::VectorXd(gu * (1.0 - std::exp(-(t - 0.37)))) : Eigen::VectorXd::Zero(5);
    EXPECT_LE((plant.measure() - x_exact - d).cwiseAbs().maxCoeff(), 1e-6 * gu.maxCoeff());
  }
  // A new disturbance takes effect at the current sample without touching the state.
  const Eigen::VectorXd x = plant.state();
  plant.set_disturbance(-d);
  EXPECT_EQ((plant.measure() - (x - d)).cwiseAbs().maxCoeff(), 0.0);
}

TEST(PlantSettingsValidation, NamesTheField) {
  PlantSettings s = paper_settings(1.0);
  s.tau = -1.0;
  try {
    PlantSimulator plant(s);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tau"), std::string::npos) << e.what();
  }
  s = paper_settings(1.0);
  s.g = Eigen::MatrixXd::Identity(4, 4);
  EXPECT_THROW(PlantSimulator{s}, std::invalid_argument);
  s = paper_settings(-0.1);
  EXPECT_THROW(PlantSimulator{s}, std::invalid_argument);
  s = paper_settings(1.0);
  s.cvode.rtol = 0.0;
  EXPECT_THROW(PlantSimulator{s}, std::invalid_argument);
}

}  // namespace
}  // namespace cdlab::plant
