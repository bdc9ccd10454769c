// Whether results are results (verdict.hpp): non-finite metrics and arms that never closed the
// loop are failed arms, named; the recorder counts the samples whose input was a command.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "cdlab/experiment/verdict.hpp"

namespace cdlab::experiment {
namespace {

SettleRule rule() {
  SettleRule r;
  r.min_samples = r.max_samples = 20;
  r.window_samples = 5;
  r.tolerance = 0.02;
  r.sample_time = 0.5;
  return r;
}

ArmRecorder recorder(const std::string& name) {
  return ArmRecorder(name, "ctl", core::ConstraintSet::cs1(true), Eigen::VectorXd::Zero(2), rule(),
                     false);
}

// Held samples (commanded = false) are counted apart; samples after the end count in neither.
TEST(Verdict, RecorderCountsCommandedSamples) {
  ArmRecorder rec = recorder("a");
  const Eigen::VectorXd y = Eigen::VectorXd::Ones(2);
  for (long k = 0; k < 25; ++k) rec.add(k, 0.5 * static_cast<double>(k), y, y, y, k % 4 == 0);
  const ArmMetrics m = rec.metrics();
  EXPECT_EQ(m.samples, 20);
  EXPECT_EQ(m.commanded, 5);  // 0, 4, 8, 12, 16
  EXPECT_TRUE(closed_loop(m));
  ArmRecorder held = recorder("b");
  for (long k = 0; k < 20; ++k) held.add(k, 0.5 * static_cast<double>(k), y, y, y, false);
  EXPECT_EQ(held.metrics().commanded, 0);
  EXPECT_FALSE(closed_loop(held.metrics()));
}

// A NaN output makes sigma_final NaN: require_finite names the arm and the metric.
TEST(Verdict, NonFiniteResultsFailNamingTheArm) {
  ArmRecorder rec = recorder("svd-cs1");
  Eigen::VectorXd y = Eigen::VectorXd::Ones(2);
  for (long k = 0; k < 20; ++k) {
    if (k == 18) y(1) = std::numeric_limits<double>::quiet_NaN();
    rec.add(k, 0.5 * static_cast<double>(k), y, y, y);
  }
  ArmMetrics m = rec.metrics();
  ASSERT_TRUE(std::isnan(m.sigma_final));
  try {
    require_finite(m);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("arm svd-cs1 (ctl at CS-1)"), std::string::npos) << what;
    EXPECT_NE(what.find("sigma_final = nan"), std::string::npos) << what;
    EXPECT_EQ(what.find("sigma_initial ="), std::string::npos) << what;
  }
  m.sigma_final = 1.0;
  m.two_sigma_final = std::numeric_limits<double>::infinity();
  m.sigma_window_min = m.sigma_window_max = 1.0;
  EXPECT_EQ(non_finite_metrics(m), "two_sigma_final = inf");
  m.two_sigma_final = 2.0;
  EXPECT_NO_THROW(require_finite(m));
}

// failed_arms: in the scenario's order, non-finite first (it says more), an arm with no
// commanded sample, never an arm that commanded at least once; refused events by arm.
TEST(Verdict, FailedArmsAndRefusedCommands) {
  ExperimentResult r;
  ArmMetrics ok;
  ok.name = "ok";
  ok.controller = "svd";
  ok.samples = 10;
  ok.commanded = 1;
  ArmMetrics open = ok;
  open.name = "open";
  open.commanded = 0;
  ArmMetrics nan = ok;
  nan.name = "nan";
  nan.commanded = 0;
  nan.sigma_final = std::numeric_limits<double>::quiet_NaN();
  r.arms = {ok, open, nan};
  const auto f = failed_arms(r);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].arm, "open");
  EXPECT_NE(f[0].why.find("never closed the loop: none of its 10 applied inputs came from a "
                          "command of svd"),
            std::string::npos)
      << f[0].why;
  EXPECT_EQ(f[1].arm, "nan");
  EXPECT_NE(f[1].why.find("not finite (sigma_final = nan)"), std::string::npos) << f[1].why;

  r.records.push_back(recorder("open"));
  r.records.back().event({3, 1.5, "swap", "to x", "x"});
  r.records.back().event({4, 2.0, "refused", "plant refused 7 command(s) from 'intruder'", {}});
  EXPECT_EQ(refused_commands(r),
            std::vector<std::string>{"arm open: plant refused 7 command(s) from 'intruder'"});
}

}  // namespace
}  // namespace cdlab::experiment
