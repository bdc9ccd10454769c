// Design against the paper's 5x5 example (Table 1, Figure 6, "Controller Synthesis").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/svd/design.hpp"
#include "cdlab/svd/robustness.hpp"

namespace cdlab::svd {
namespace {

core::ProcessModel table1_model() {
  core::ProcessModel m;
  m.structure = core::StructureKind::circulant;
  m.n = 5;
  m.parameters = Eigen::Vector3d(1.0900, 0.9013, 0.6878);
  m.parameter_covariance = Eigen::Matrix3d::Identity() * 1e-3;
  m.gains = core::circulant_gain_map(5, 3) * m.parameters;
  m.gain_radius = Eigen::Vector3d(0.3920, 0.2772, 0.2772);
  m.confident = {true, true, false};
  m.tau = 1.0;
  m.theta = 1.0;
  return m;
}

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
