#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "cdlab/identifier/bump_test_runner.hpp"

namespace cdlab::ident {
namespace {

// The command sequence follows from the plan alone: test i is stepped on calls
// [2 W i, 2 W i + W) and zero otherwise; the scan of test i is the profile at call 2 W i + W.
TEST(BumpTestRunner, CommandSequenceAndPhases) {
  BumpPlan plan = BumpPlan::paper_5x5();
  plan.tests = 3;
  BumpTestRunner runner(plan);
  const int w = plan.wait_samples();
  ASSERT_EQ(w, 90);
  EXPECT_EQ(runner.samples_to_done(), 5 * w + 1);
  const Eigen::VectorXd bump = plan.input(0);
  std::int64_t calls = 0;
  for (std::int64_t k = 100; !runner.done(); ++k, ++calls) {
    // Encode the sample index in the profile to check what is recorded where.
    const Eigen::VectorXd y = Eigen::VectorXd::Constant(5, static_cast<double>(k));
    const BumpPhase before = runner.phase();
    const Eigen::VectorXd u = runner.on_sample(k, 0.1 * static_cast<double>(k), y);
    const std::int64_t in_cycle = calls % (2 * w);
    const bool stepped = in_cycle < w && calls / (2 * w) < plan.tests;
    EXPECT_EQ(u, stepped ? bump : Eigen::VectorXd::Zero(5)) << "call " << calls;
    if (calls > 0 && in_cycle > w) {
      EXPECT_EQ(before, BumpPhase::returning) << "call " << calls;
    }
    ASSERT_LT(calls, 10000);
  }
  EXPECT_EQ(calls, runner.samples_to_done());
  const BumpData data = runner.data();
  ASSERT_EQ(data.scans.size(), 3u);
  ASSERT_EQ(data.responses.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const std::int64_t k_scan = 100 + 2 * w * i + w;
    EXPECT_EQ(data.scans[i].k, k_scan);
    EXPECT_EQ(data.scans[i].y(0), static_cast<double>(k_scan));
    EXPECT_EQ(data.scans[i].u, bump);
    EXPECT_NEAR(data.responses[i].t_step, 0.1 * static_cast<double>(100 + 2 * w * i), 1e-12);
    EXPECT_EQ(data.responses[i].y.rows(), w + 1);
    EXPECT_EQ(data.responses[i].y(0, 0), static_cast<double>(100 + 2 * w * i));
    EXPECT_EQ(data.responses[i].y(w, 0), static_cast<double>(k_scan));
    EXPECT_NEAR(data.responses[i].time(w), 9.0, 1e-12);
    EXPECT_NEAR(data.responses[i].t_return, 0.1 * static_cast<double>(k_scan), 1e-12);
  }
  // Done: zero forever.
  EXPECT_EQ(runner.on_sample(100 + calls, 0.0, Eigen::VectorXd::Zero(5)), Eigen::VectorXd::Zero(5));
}

TEST(BumpTestRunner, SeveralScansAreTheLastSamplesOfTheWait) {
  BumpPlan plan = BumpPlan::paper_5x5();
  plan.tests = 2;
  plan.scans = 4;
  BumpTestRunner runner(plan);
  const int w = plan.wait_samples();
  for (std::int64_t k = 0; !runner.done(); ++k) {
    runner.on_sample(k, 0.1 * static_cast<double>(k),
                     Eigen::VectorXd::Constant(5, static_cast<double>(k)));
  }
  const BumpData data = runner.data();
  ASSERT_EQ(data.scans.size(), 8u);
  for (int i = 0; i < 2; ++i) {
    for (int q = 0; q < 4; ++q) {
      EXPECT_EQ(data.scans[4 * i + q].k, 2 * w * i + w - 3 + q);
      EXPECT_EQ(data.scans[4 * i + q].test, i);
    }
  }
}

TEST(BumpTestRunner, RejectsBadSamples) {
  BumpTestRunner runner(BumpPlan::paper_5x5());
  EXPECT_THROW(runner.on_sample(0, 0.0, Eigen::VectorXd::Zero(4)), std::invalid_argument);
  runner.on_sample(0, 0.0, Eigen::VectorXd::Zero(5));
  EXPECT_THROW(runner.on_sample(2, 0.2, Eigen::VectorXd::Zero(5)), std::invalid_argument);
  Eigen::VectorXd bad = Eigen::VectorXd::Zero(5);
  bad(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(runner.on_sample(1, 0.1, bad), std::invalid_argument);
  runner.reset();
  EXPECT_EQ(runner.phase(), BumpPhase::bumping);
  EXPECT_EQ(runner.recorded_scans(), 0);
}

}  // namespace
}  // namespace cdlab::ident
