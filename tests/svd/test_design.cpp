// Design against the paper's 5x5 example (Table 1, Figure 6, "Controller Synthesis").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/svd/design.hpp"
#include "cdlab/svd/robustness.hpp"
#include "closed_loop.hpp"

namespace cdlab::svd {
namespace {

using test::table1_model;

TEST(SvdDesign, Table1GainsFromParameters) {
  const core::ProcessModel m = table1_model();
  // Table 1 prints 4.2683, 0.5342, 0.0568 (rounded from c with 4 digits).
  EXPECT_NEAR(m.gains(0), 4.2683, 2e-4);
  EXPECT_NEAR(m.gains(1), 0.5342, 2e-4);
  EXPECT_NEAR(m.gains(2), 0.0568, 2e-4);
}

TEST(SvdDesign, PaperTable1ThreeDirectionsLambdaAtBoundMu05416) {
  const SvdSettings s;
  const SvdDesign d = design_svd(table1_model(), s);
  EXPECT_EQ(d.info.status, DesignStatus::ok);
  EXPECT_EQ(d.info.controlled_directions, 3);
  EXPECT_EQ(d.info.not_confident_directions, 2);
  for (const DirectionDesign& dir : d.directions) {
    if (dir.status != DirectionStatus::controlled) continue;
    EXPECT_DOUBLE_EQ(dir.tuning.lambda, 1.7);
    std::printf("column %d k %d gain %.4f radius %.4f mu %.5f at omega %.4f\n", dir.column,
                dir.frequency, dir.gain, dir.radius, dir.mu_peak, dir.omega_peak);
  }
  std::printf("system mu %.5f\n", d.info.system_mu);
  EXPECT_NEAR(d.info.system_mu, 0.5416, 1e-3);
  SvdSettings literal;
  literal.gain_path = GainPathDynamics::static_gain;
  const SvdDesign dl = design_svd(table1_model(), literal);
  std::printf("static gain path (Eq. 18 literal): system mu %.5f\n", dl.info.system_mu);
}

}  // namespace
}  // namespace cdlab::svd

namespace cdlab::svd {
namespace {

TEST(SvdDesign, PeakIsGridIndependent) {
  // sup_w mu for direction k = 1 of Table 1: the default grid (40/decade + golden section)
  // against 4x and 16x denser grids, and against a brute-force scan of 10^5 points around the
  // peak. The contract: refining does not change the peak by more than 1e-4.
  const SvdSettings s;
  const SisoProblem p{0.5342, 0.2772, 1.0, 1.0};
  const ImcPidTuning k = imc_pid_tuning(p.model_gain, 1.0, 1.0, 1.7);
  const MuPeak base = peak_mu(p, k, s);
  const MuPeak fine = peak_mu(p, k, s, 160);
  const MuPeak finer = peak_mu(p, k, s, 640);
  EXPECT_NEAR(base.mu, fine.mu, 1e-4);
  EXPECT_NEAR(base.mu, finer.mu, 1e-4);
  double brute = 0.0;
  for (int i = 0; i <= 100000; ++i) {
    const double w = std::pow(10.0, -3.0 + 4.0 * i / 100000.0);
    brute = std::max(brute, mu_at(p, k, s, w));
  }
  EXPECT_NEAR(base.mu, brute, 1e-6);
  EXPECT_GE(base.mu, brute - 1e-9);  // refinement can only add to the brute-force scan
}

TEST(SvdDesign, LowFrequencyLimitIsRelativeRadius) {
  // omega -> 0: T -> 1, S -> 0, so mu -> max(|W_I(0)|, W_Lambda / |Lambda_m(0)|) = 0.2772/0.5342.
  const SvdSettings s;
  const SisoProblem p{0.5342, 0.2772, 1.0, 1.0};
  const ImcPidTuning k = imc_pid_tuning(p.model_gain, 1.0, 1.0, 1.7);
  EXPECT_NEAR(mu_at(p, k, s, 1e-7), 0.2772 / 0.5342, 1e-6);
  const SisoProblem q{4.2682, 0.01, 1.0, 1.0};
  const ImcPidTuning kq = imc_pid_tuning(q.model_gain, 1.0, 1.0, 1.7);
  EXPECT_NEAR(mu_at(q, kq, s, 1e-7), 0.1, 1e-6);  // |W_I(0)| = 0.3/3
}

TEST(SvdDesign, MuDependsOnRelativeRadiusOnlyAndNotOnSign) {
  const SvdSettings s;
  const LambdaSearch a = find_lambda(0.5342, 0.2772, 1.0, 1.0, s);
  const LambdaSearch b = find_lambda(-53.42, 27.72, 1.0, 1.0, s);
  EXPECT_NEAR(a.mu, b.mu, 1e-9);
  EXPECT_DOUBLE_EQ(a.lambda, b.lambda);
}

TEST(SvdDesign, LargeGainUncertaintyForcesSlowerLambda) {
  // Relative radius 0.99 (radius close to the gain): at lambda = 1.7 theta the peak exceeds 1, so
  // lambda must grow.
  const SvdSettings s;
  const double gain = 0.5342, radius = 0.99 * 0.5342;
  const SisoProblem p{gain, radius, 1.0, 1.0};
  EXPECT_GT(peak_mu(p, imc_pid_tuning(gain, 1.0, 1.0, 1.7), s).mu, 1.0);
  const LambdaSearch r = find_lambda(gain, radius, 1.0, 1.0, s);
  ASSERT_TRUE(r.robust);
  EXPECT_GT(r.lambda, 1.7);
  EXPECT_GE(r.mu, 0.99);
  EXPECT_LT(r.mu, 1.0);
  // Smallest such lambda: slightly faster fails.
  const double faster = r.lambda * (1.0 - 2.0 * s.lambda_rel_tol);
  EXPECT_GT(peak_mu(p, imc_pid_tuning(gain, 1.0, 1.0, faster), s).mu, 1.0 - s.mu_margin);
  std::printf("relative radius 0.99: lambda %.4f mu %.6f (%d sup evaluations)\n", r.lambda, r.mu,
              r.evaluations);
}

TEST(SvdDesign, RadiusAboveGainCannotBeMadeRobust) {
  core::ProcessModel m = table1_model();
  m.confident = {true, true, true};  // claim the third gain although 0.2772 > 0.0567
  const SvdDesign d = design_svd(m, SvdSettings{});
  EXPECT_EQ(d.info.status, DesignStatus::some_not_robust);
  EXPECT_EQ(d.info.controlled_directions, 3);
  EXPECT_EQ(d.info.not_robust_directions, 2);
  EXPECT_EQ(d.directions[3].status, DirectionStatus::not_robust);
  EXPECT_EQ(d.directions[3].discrete.a_i, 0.0);
}

TEST(SvdDesign, DenseModelMatchesCirculant) {
  // The same Table 1 model handed over as a general structure with U = V = R.
  const core::ProcessModel c = table1_model();
  const core::ProcessModel g = test::as_general(c);
  const SvdDesign dc = design_svd(c, SvdSettings{});
  const SvdDesign dg = design_svd(g, SvdSettings{});
  ASSERT_EQ(dg.directions.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(dg.directions[i].status, dc.directions[i].status);
    EXPECT_DOUBLE_EQ(dg.directions[i].mu_peak, dc.directions[i].mu_peak);
  }
  EXPECT_DOUBLE_EQ(dg.info.system_mu, dc.info.system_mu);
}

TEST(SvdDesign, SettingsValidationNamesTheField) {
  SvdSettings s;
  s.sample_time = -0.1;
  try {
    s.validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample_time"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("-0.1"), std::string::npos);
  }
  SvdSettings t;
  t.omega_max = t.omega_min;
  EXPECT_THROW(t.validate(), std::invalid_argument);
  SvdSettings u;
  u.setpoint = Eigen::VectorXd::Zero(4);
  EXPECT_THROW(design_svd(table1_model(), u), std::invalid_argument);
}

}  // namespace
}  // namespace cdlab::svd
