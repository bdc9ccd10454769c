// Monte Carlo over seeds with the in-process cores (the same cores the nodes run).

#include <gtest/gtest.h>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/montecarlo.hpp"

using namespace cdlab;

// paper-5x5: the third gain's sign is right with probability 0.57 in the paper (our
// identifier tests pin 0.566 +- 0.025 on the steady-state model); over 400 seeds through the
// CVODE plant, bump tests and least squares the share must agree within 4 standard errors
// (sd = sqrt(0.57 * 0.43 / 400) = 0.025). Interval coverage 0.95 within 4 standard errors
// (0.011) for every gain.
TEST(ExperimentMonteCarlo, Paper5x5SignProbabilityAndCoverage) {
  auto s = config::load_scenario("paper-5x5");
  // The gains are the study; one arm keeps the closed-loop share of the time small.
  s.run.arms.resize(1);
  experiment::MonteCarloOptions o;
  o.runs = 400;
  o.jobs = 2;
  o.progress = false;
  const auto j = experiment::run_montecarlo(s, o);
  ASSERT_EQ(j["gains"].size(), 3u);
  EXPECT_NEAR(j["gains"][2]["sign_correct_probability"].get<double>(), 0.57, 4 * 0.025);
  for (const auto& g : j["gains"]) EXPECT_NEAR(g["ci_coverage"].get<double>(), 0.95, 4 * 0.011);
}

// blown-film-45 over 50 seeds: QPF at CS-2 is worse than at CS-1 in most seeds (paper Table 3:
// 3.5069 vs 0.3642). The share of seeds in which SVD beats QPF at CS-1 is printed: with our
// QPF reading (docs/DESIGN.md §6) it is NOT a majority (see the issue notes), so it is reported,
// not asserted.
TEST(ExperimentMonteCarlo, BlownFilmQpfWorseUnderWeakerConstraints) {
  auto s = config::load_scenario("blown-film-45");
  // The arms the claim compares (svd for the printed share); the oracle and loop-shaping arms
  // are not part of it.
  std::erase_if(s.run.arms, [](const config::ArmSpec& a) {
    return a.name != "svd" && a.name != "qpf-cs1" && a.name != "qpf-cs2";
  });
  ASSERT_EQ(s.run.arms.size(), 3u);
  experiment::MonteCarloOptions o;
  o.runs = 50;
  o.jobs = 2;
  o.progress = false;
  const auto j = experiment::run_montecarlo(s, o);
  const double cs1_beats_cs2 = j["beats"]["qpf-cs1"]["qpf-cs2"].get<double>();
  std::printf(
      "blown-film-45, 50 seeds: QPF CS-1 beats QPF CS-2 in %.0f%%, SVD beats QPF CS-1 in "
      "%.0f%%\n",
      100 * cs1_beats_cs2, 100 * j["beats"]["svd"]["qpf-cs1"].get<double>());
  EXPECT_GT(cs1_beats_cs2, 0.5);
}
