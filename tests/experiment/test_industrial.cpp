// paper-machine-240 in one process with the nodes' cores: identification from the shipped
// bump tests and a short SVD arm, the first closed loop at an industrial size.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"

using namespace cdlab;

namespace {

void check_seed(const config::Scenario& s, std::uint64_t seed) {
  const auto r = experiment::run_in_process(s, seed, false);

  // Identification: 5 tests x 6 whole responses of 9 points with noise sd 0.2 put each c_j
  // within a few hundredths of the truth; 0.1 is several standard errors (the identifier
  // reports the covariance, checked against it too).
  ASSERT_EQ(r.model.structure, core::StructureKind::toeplitz);
  ASSERT_EQ(r.model.parameters.size(), s.plant.parameters.size());
  for (Eigen::Index j = 0; j < s.plant.parameters.size(); ++j) {
    const double err = std::abs(r.model.parameters(j) - s.plant.parameters(j));
    const double se = std::sqrt(r.model.parameter_covariance(j, j));
    EXPECT_LT(err, 0.1) << "c_" << j + 1;
    EXPECT_LT(err, 5 * se) << "c_" << j + 1 << " (se " << se << ")";
  }
  // The identified response keeps the negative side lobe.
  EXPECT_LT(r.model.parameters(2), 0.0);

  ASSERT_EQ(r.arms.size(), 1u);
  const auto& arm = r.arms[0];
  std::printf("paper-machine-240 seed %llu, svd: sigma_initial %.4f, sigma_final %.4f\n",
              static_cast<unsigned long long>(seed), arm.sigma_initial, arm.sigma_final);
  EXPECT_GT(arm.sigma_initial, 0.0);
  EXPECT_LT(arm.sigma_final, arm.sigma_initial);
  // The SVD controller knows no constraints (its commands may leave CS-1, counted in
  // constraint_violations); the plant applies only what the set allows.
  EXPECT_LE(arm.max_abs_u, s.constraint_set("CS-1").u_max + 1e-12);
  EXPECT_LE(arm.max_bending, s.constraint_set("CS-1").bend_limit + 1e-9);
}

}  // namespace

// 300 samples of the SVD arm instead of the shipped 60..600 time units: the SVD loop's
// slowest closed-loop time constant is lambda_min_factor theta = 1.7 plus the delay, so 30
// time units are over ten of them, ample to act on the step disturbance; the bound asserted
// is only that control helps, not a tuned figure. Seeds 1-4: four identifications and
// disturbances.
TEST(ExperimentIndustrial, PaperMachine240SvdReducesVariance) {
  auto s = config::load_scenario("paper-machine-240");
  std::erase_if(s.run.arms, [](const config::ArmSpec& a) { return a.name != "svd"; });
  ASSERT_EQ(s.run.arms.size(), 1u);
  s.run.min_duration = 30.0;
  s.run.max_duration = 30.0;
  s.run.settle_window = 10.0;

  for (const std::uint64_t seed : {1, 2, 3, 4}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    check_seed(s, seed);
  }
}
