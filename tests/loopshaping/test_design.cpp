// The design rule: spatial window, the sampled loop's gain margin (checked against the roots
// of the closed-loop characteristic polynomial), the status of each mode and the robustness
// caps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/loopshaping/design.hpp"
#include "closed_loop.hpp"

namespace cdlab::loopshaping {
namespace {

using test::circulant_model;
using test::paper_c;
using test::table1_model;

// Spectral radius of the closed loop 1 + gamma L_0(z) = 0 of one mode (design.hpp): with
// A = (1 - z^-1)(1 - a z^-1) and B = K ((1 + c) - z^-1) z^-(1+D) (b1 + b2 z^-1), the roots of
// A + gamma B, a polynomial in z^-1 of degree D + 3, through its companion matrix.
double closed_loop_radius(double tau, double theta, double lambda, double ts, double gamma) {
  const double a = std::exp(-ts / tau);
  const double q = theta / ts;
  const int delay = static_cast<int>(std::floor(q + 1e-9));
  double f = q - delay;
  if (f < 1e-9) f = 0.0;
  const double ar = std::pow(a, 1.0 - f);
  const double b1 = 1.0 - ar, b2 = ar - a;
  const double k = tau / (lambda + theta), c = ts / tau;
  const int deg = delay + 3;
  Eigen::VectorXd p = Eigen::VectorXd::Zero(deg + 1);  // coefficient of z^-j
  p(0) += 1.0;
  p(1) += -(1.0 + a);
  p(2) += a;
  // ((1 + c) - z^-1)(b1 + b2 z^-1) = (1+c) b1 + ((1+c) b2 - b1) z^-1 - b2 z^-2, times z^-(1+D)
  const double q0 = (1.0 + c) * b1, q1 = (1.0 + c) * b2 - b1, q2 = -b2;
  p(delay + 1) += gamma * k * q0;
  p(delay + 2) += gamma * k * q1;
  p(delay + 3) += gamma * k * q2;
  // z^deg p(z^-1) = z^deg + p1 z^(deg-1) + ... + p_deg: companion matrix.
  Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(deg, deg);
  for (int j = 0; j < deg; ++j) comp(0, j) = -p(j + 1) / p(0);
  for (int j = 1; j < deg; ++j) comp(j, j - 1) = 1.0;
  return Eigen::EigenSolver<Eigen::MatrixXd>(comp).eigenvalues().cwiseAbs().maxCoeff();
}

TEST(LoopShapingDesign, SpatialWindowIsASmoothRollOff) {
  EXPECT_DOUBLE_EQ(spatial_window(0.0, 0.3, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(spatial_window(0.15, 0.3, 0.5), 1.0);
  EXPECT_NEAR(spatial_window(0.225, 0.3, 0.5), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(spatial_window(0.3, 0.3, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(spatial_window(0.45, 0.3, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(spatial_window(0.0, 0.0, 0.5), 0.0);
  double last = 1.0;
  for (int i = 0; i <= 100; ++i) {  // monotone, continuous
    const double s = spatial_window(0.005 * i, 0.4, 0.7);
    EXPECT_LE(s, last + 1e-15);
    EXPECT_LT(last - s, 0.05);
    last = s;
  }
}

TEST(LoopShapingDesign, NominalGainMarginIsTheStabilityLimit) {
  struct Case {
    double tau, theta, lambda, ts;
  };
  for (const Case& c :
       {Case{1.0, 1.0, 1.7, 0.1}, Case{1.0, 1.05, 1.785, 0.1}, Case{2.0, 0.5, 0.85, 0.1},
        Case{1.0, 0.0, 0.1, 0.1}, Case{1.0, 1.0, 0.3, 0.1}}) {
    const double gm = nominal_gain_margin(c.tau, c.theta, c.lambda, c.ts);
    ASSERT_TRUE(std::isfinite(gm));
    EXPECT_LT(closed_loop_radius(c.tau, c.theta, c.lambda, c.ts, 0.98 * gm), 1.0)
        << "theta " << c.theta << " lambda " << c.lambda;
    EXPECT_GT(closed_loop_radius(c.tau, c.theta, c.lambda, c.ts, 1.02 * gm), 1.0)
        << "theta " << c.theta << " lambda " << c.lambda;
  }
  // Continuous approximation pi (lambda + theta) / (2 theta) = 4.24 for lambda = 1.7 theta;
  // the zero-order hold adds about Ts/2 of delay.
  const double gm = nominal_gain_margin(1.0, 1.0, 1.7, 0.1);
  std::printf("GM_0 (tau = theta = 1, lambda = 1.7, Ts = 0.1) = %.4f\n", gm);
  EXPECT_GT(gm, 3.8);
  EXPECT_LT(gm, 4.3);
}

TEST(LoopShapingDesign, DirectionFrequencyOfFourierColumns) {
  for (const int n : {5, 44, 45}) {
    const Eigen::MatrixXd r = core::real_fourier_matrix(n);
    for (int col = 0; col < n; ++col)
      EXPECT_DOUBLE_EQ(direction_frequency(r.col(col)),
                       static_cast<double>(core::frequency_of_column(n, col)) / n)
          << "n " << n << " column " << col;
  }
  // The m-th eigenvector of a tridiagonal Toeplitz matrix, sin(pi m (i + 1) / (n + 1)):
  // m - 1 sign changes inside, one more around the circle when m is even.
  const int n = 30;
  for (int m = 1; m <= n; ++m) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = std::sin(3.14159265358979323846 * m * (i + 1) / (n + 1));
    EXPECT_NEAR(direction_frequency(v), (m - 1) / (2.0 * n), 0.5 / n + 1e-12) << m;
  }
}

TEST(LoopShapingDesign, Table1ModelLeavesTheUnsureModeAlone) {
  LoopShapingSettings s;
  s.spatial_bandwidth = 0.5;  // only the confidence rule can leave k = 2 alone
  const LoopShapingDesign d = design_loop_shaping(table1_model(), s, 0.1);
  ASSERT_EQ(d.modes.size(), 3u);
  EXPECT_EQ(d.modes[0].status, ModeStatus::controlled);
  EXPECT_EQ(d.modes[1].status, ModeStatus::controlled);
  EXPECT_EQ(d.modes[2].status, ModeStatus::not_confident);
  EXPECT_EQ(d.modes[2].filter, 0.0);
  EXPECT_EQ(d.kp_column(3), 0.0);
  EXPECT_EQ(d.kp_column(4), 0.0);
  EXPECT_EQ(d.controlled_modes, 2);
  EXPECT_EQ(d.controlled_directions, 3);
  EXPECT_DOUBLE_EQ(d.lambda, 1.7);
  EXPECT_DOUBLE_EQ(d.modes[0].filter, 1.0);  // below the roll-off: full PI
  // kp = tau / (g (lambda + theta)) at h = 1; lambda_i >= 1.7 theta for every controlled mode.
  EXPECT_NEAR(d.modes[0].kp, 1.0 / (d.modes[0].gain * 2.7), 1e-12);
  EXPECT_NEAR(d.modes[0].ki, d.modes[0].kp, 1e-12);  // tau_I = tau = 1
  for (const ModeDesign& m : d.modes)
    if (m.status == ModeStatus::controlled) {
      EXPECT_GE(m.time_constant, 1.7 - 1e-12);
      EXPECT_GE(m.gain_margin, 2.0 - 1e-12);
    }
  // Defaults: the automatic bandwidth lies between k = 1 and k = 2.
  const LoopShapingDesign a = design_loop_shaping(table1_model(), LoopShapingSettings{}, 0.1);
  EXPECT_TRUE(a.bandwidth_automatic);
  EXPECT_GT(a.spatial_bandwidth, 0.2);
  EXPECT_LT(a.spatial_bandwidth, 0.4);
  EXPECT_EQ(a.modes[2].status, ModeStatus::not_confident);
}

TEST(LoopShapingDesign, TrueModelBandwidthAndRollOff) {
  const core::ProcessModel m = circulant_model(5, paper_c(), 0.01);  // all confident
  const LoopShapingDesign d = design_loop_shaping(m, LoopShapingSettings{}, 0.1);
  // |g_2| / g_0 = 0.0056 < bandwidth_gain_ratio = 0.02: beyond the automatic bandwidth.
  EXPECT_EQ(d.modes[2].status, ModeStatus::beyond_bandwidth);
  EXPECT_EQ(d.modes[1].status, ModeStatus::controlled);
  EXPECT_GT(d.modes[1].filter, 0.5);
  EXPECT_LT(d.modes[1].filter, 1.0);
  EXPECT_NEAR(d.modes[1].time_constant, 2.7 / d.modes[1].filter - 1.0, 1e-12);
  LoopShapingSettings wide;
  wide.spatial_bandwidth = 0.5;
  const LoopShapingDesign w = design_loop_shaping(m, wide, 0.1);
  EXPECT_EQ(w.modes[2].status, ModeStatus::controlled);
  EXPECT_LT(w.modes[2].kp, 0.0);  // the true (negative) sign
  LoopShapingSettings strict = wide;
  strict.min_relative_gain = 0.01;
  EXPECT_EQ(design_loop_shaping(m, strict, 0.1).modes[2].status, ModeStatus::small_gain);
}

TEST(LoopShapingDesign, GainMarginCapSlowsUncertainModes) {
  // lambda = 0.2 theta: GM_0 is about 1.8, so the cap GM_0 / (2 (1 + r/|g|)) binds.
  LoopShapingSettings s;
  s.lambda_factor = 0.2;
  s.spatial_bandwidth = 0.5;
  const LoopShapingDesign d = design_loop_shaping(table1_model(), s, 0.1);
  EXPECT_LT(d.nominal_gain_margin, 2.0);
  for (const ModeDesign& m : d.modes) {
    if (m.status != ModeStatus::controlled) continue;
    EXPECT_LT(m.filter, 1.0);
    EXPECT_NEAR(m.gain_margin, 2.0, 1e-9);  // exactly the required margin
    EXPECT_GE(m.time_constant, d.lambda);
  }
  // The more uncertain k = 1 (r/|g| = 0.52) is slowed more than k = 0 (0.09).
  EXPECT_LT(d.modes[1].filter, d.modes[0].filter);
}

TEST(LoopShapingDesign, InconsistentConfidenceCountsAsUnsure) {
  core::ProcessModel m = table1_model();
  m.confident = {true, true, true};
  m.gain_radius(2) = 0.06;  // |g| = 0.0568 <= radius although flagged confident
  LoopShapingSettings s;
  s.spatial_bandwidth = 0.5;
  EXPECT_EQ(design_loop_shaping(m, s, 0.1).modes[2].status, ModeStatus::not_confident);
}

TEST(LoopShapingDesign, GeneralStructureUsesItsDirections) {
  const core::ProcessModel c = circulant_model(5, paper_c(), 0.01);
  const core::ProcessModel g = test::as_general(c);
  LoopShapingSettings s;
  s.spatial_bandwidth = 1.0;  // window = 1 on [0, 0.5]: no roll-off, same gains per column
  const LoopShapingDesign dc = design_loop_shaping(c, s, 0.1);
  const LoopShapingDesign dg = design_loop_shaping(g, s, 0.1);
  EXPECT_EQ(dg.modes.size(), 5u);
  EXPECT_LT((dc.kp_column - dg.kp_column).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((dc.ki_ts_column - dg.ki_ts_column).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(dg.controlled_directions, 5);
}

TEST(LoopShapingDesign, RefusesBadInput) {
  core::ProcessModel m = table1_model();
  m.tau = -1.0;
  EXPECT_THROW(design_loop_shaping(m, LoopShapingSettings{}, 0.1), std::invalid_argument);
  EXPECT_THROW(design_loop_shaping(table1_model(), LoopShapingSettings{}, 0.0),
               std::invalid_argument);
  LoopShapingSettings bad;
  bad.rolloff_width = 0.0;
  EXPECT_THROW(design_loop_shaping(table1_model(), bad, 0.1), core::SettingError);
}

}  // namespace
}  // namespace cdlab::loopshaping
