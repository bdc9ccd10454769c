// Monte Carlo over seeds with the paper's steady-state measurement model (Eq. 13):
// y_s = G alpha p_s + v_s, v ~ N(0, 0.04 I), one scan per test.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cdlab/core/disturbance.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/statistics.hpp"
#include "cdlab/core/structure.hpp"
#include "cdlab/identifier/identify.hpp"

namespace cdlab::ident {
namespace {

constexpr double kSigma = 0.2;  // sqrt(0.04)

struct Draw {
  std::vector<Eigen::VectorXd> u, y;
};

Draw draw(const BumpPlan& plan, const Eigen::MatrixXd& g, core::Rng& rng) {
  Draw d;
  Eigen::VectorXd v(plan.n);
  for (int s = 0; s < plan.tests; ++s) {
    d.u.push_back(plan.input(s));
    core::gaussian_noise(rng, kSigma, v);
    d.y.push_back(g * d.u.back() + v);
  }
  return d;
}

struct Summary {
  Eigen::VectorXd mean, sd, coverage;
  double third_sign_right = 0.0;
};

Summary paper_monte_carlo(const LeastSquaresSettings& ls, int seeds) {
  const BumpPlan plan = BumpPlan::paper_5x5();
  const core::CirculantStructure s(5, 3);
  const Eigen::VectorXd c = (Eigen::VectorXd(3) << 1.0, 0.9, 0.7).finished();
  const Eigen::MatrixXd g = s.matrix(c);
  const Eigen::VectorXd truth = core::circulant_gain_map(5, 3) * c;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(3), sum2 = Eigen::VectorXd::Zero(3),
                  covered = Eigen::VectorXd::Zero(3);
  int third_right = 0;
  for (int seed = 0; seed < seeds; ++seed) {
    core::Rng rng(static_cast<std::uint64_t>(seed) + 1000);
    const Draw d = draw(plan, g, rng);
    const ParameterFit fit = fit_parameters(s, d.u, d.y, ls);
    const GainEstimate est = estimate_gains(s, fit);
    sum += est.gains;
    sum2 += est.gains.cwiseAbs2();
    for (int i = 0; i < 3; ++i) covered(i) += std::abs(est.gains(i) - truth(i)) <= est.radius(i);
    third_right += est.gains(2) < 0.0;
  }
  Summary out;
  out.mean = sum / seeds;
  out.sd = (sum2 / seeds - out.mean.cwiseAbs2()).cwiseSqrt() * std::sqrt(seeds / (seeds - 1.0));
  out.coverage = covered / seeds;
  out.third_sign_right = static_cast<double>(third_right) / seeds;
  return out;
}

// Closed form: 5 centre bumps observe c1 5 times and c2, c3 10 times each, so
// Cov(c) = 0.04 diag(1/5, 1/10, 1/10) and sd(gains) = 0.2, sqrt(0.02), sqrt(0.02).
TEST(IdentifierStatistics, Paper5x5CovarianceClosedForm) {
  const BumpPlan plan = BumpPlan::paper_5x5();
  const core::CirculantStructure s(5, 3);
  core::Rng rng(1);
  const Draw d = draw(plan, s.matrix(Eigen::Vector3d(1.0, 0.9, 0.7)), rng);
  const ParameterFit fit = fit_parameters(s, d.u, d.y, LeastSquaresSettings{});
  const Eigen::Matrix3d expected = Eigen::Vector3d(0.04 / 5, 0.04 / 10, 0.04 / 10).asDiagonal();
  EXPECT_LT((fit.covariance - expected).cwiseAbs().maxCoeff(), 1e-15);
  const GainEstimate est = estimate_gains(s, fit);
  EXPECT_NEAR(est.sd(0), 0.2, 1e-12);
  EXPECT_NEAR(est.sd(1), std::sqrt(0.02), 1e-12);
  EXPECT_NEAR(est.sd(2), std::sqrt(0.02), 1e-12);
  EXPECT_NEAR(fit.quantile, 1.959964, 1e-6);
}

TEST(IdentifierStatistics, Paper5x5KnownVarianceOver4000Seeds) {
  const int seeds = 4000;
  const Summary r = paper_monte_carlo(LeastSquaresSettings{}, seeds);
  std::printf("paper-5x5 known variance: sd %.4f %.4f %.4f coverage %.4f %.4f %.4f P(sign3) %.4f\n",
              r.sd(0), r.sd(1), r.sd(2), r.coverage(0), r.coverage(1), r.coverage(2),
              r.third_sign_right);
  EXPECT_NEAR(r.sd(0), 0.2, 0.05 * 0.2);
  EXPECT_NEAR(r.sd(1), 0.1414, 0.05 * 0.1414);
  EXPECT_NEAR(r.sd(2), 0.1414, 0.05 * 0.1414);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.coverage(i), 0.95, 0.015) << "gain " << i;
  // Phi(0.0236 / 0.1414) = 0.566 (paper: 0.57).
  EXPECT_NEAR(r.third_sign_right, 0.566, 0.025);
}

TEST(IdentifierStatistics, Paper5x5EstimatedVarianceStudentT) {
  LeastSquaresSettings ls;
  ls.estimate_variance = true;
  const Summary r = paper_monte_carlo(ls, 4000);
  std::printf("paper-5x5 estimated variance (t, 22 dof): coverage %.4f %.4f %.4f\n", r.coverage(0),
              r.coverage(1), r.coverage(2));
  // Student-t intervals with s^2 = RSS/22 are exact for Gaussian noise.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.coverage(i), 0.95, 0.015) << "gain " << i;
  core::Rng rng(5);
  const core::CirculantStructure s(5, 3);
  const Draw d = draw(BumpPlan::paper_5x5(), s.matrix(Eigen::Vector3d(1.0, 0.9, 0.7)), rng);
  const ParameterFit fit = fit_parameters(s, d.u, d.y, ls);
  EXPECT_EQ(fit.dof, 22);
  EXPECT_NEAR(fit.quantile, core::student_t_quantile(0.975, 22), 1e-12);
  EXPECT_NEAR(fit.noise_variance, fit.rss / 22, 1e-15);
}

TEST(IdentifierStatistics, BlownFilmUnsureAndMisidentifiedOver2000Seeds) {
  const BumpPlan plan = BumpPlan::blown_film_45();
  const core::CirculantStructure s(45, 7);
  Eigen::VectorXd c(7);
  for (int j = 0; j < 7; ++j) c(j) = std::exp(-(j * j) / 8.0);
  const Eigen::MatrixXd g = s.matrix(c);
  const Eigen::VectorXd truth = core::circulant_gain_map(45, 7) * c;
  ASSERT_EQ(truth.size(), 23);
  const int seeds = 2000;
  double unsure = 0.0, wrong = 0.0;
  for (int seed = 0; seed < seeds; ++seed) {
    core::Rng rng(static_cast<std::uint64_t>(seed) + 50000);
    const Draw d = draw(plan, g, rng);
    const ParameterFit fit = fit_parameters(s, d.u, d.y, LeastSquaresSettings{});
    const IdentificationReport rep = make_report(estimate_gains(s, fit), truth);
    unsure += rep.unsure;
    wrong += rep.misidentified;
  }
  std::printf("blown-film-45: mean unsure %.3f, mean misidentified %.3f\n", unsure / seeds,
              wrong / seeds);
  // Paper (Figure 12): 13 of 23 unsure, 6 misidentified.
  EXPECT_NEAR(unsure / seeds, 13.0, 1.0);
  EXPECT_NEAR(wrong / seeds, 6.0, 1.0);
}

}  // namespace
}  // namespace cdlab::ident
