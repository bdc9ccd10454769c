#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "cdlab/identifier/bump_plan.hpp"

namespace cdlab::ident {
namespace {

using core::ConstraintSet;

std::string validation_message(const BumpPlan& plan, const ConstraintSet& cs) {
  try {
    validate(plan, cs);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

TEST(BumpPlan, Paper5x5Factory) {
  const BumpPlan p = BumpPlan::paper_5x5();
  EXPECT_EQ(p.n, 5);
  EXPECT_EQ(p.tests, 5);
  EXPECT_EQ(p.scans, 1);
  EXPECT_EQ(p.actuators, std::vector<int>{2});
  // Default wait theta + 8 tau = 9 for tau = theta = 1, 90 samples at Ts = 0.1.
  EXPECT_DOUBLE_EQ(p.wait_time(), 9.0);
  EXPECT_EQ(p.wait_samples(), 90);
  const Eigen::VectorXd u = p.input(0);
  EXPECT_EQ(u, (Eigen::VectorXd(5) << 0, 0, 1, 0, 0).finished());
}

TEST(BumpPlan, BlownFilmActuators15Apart) {
  const BumpPlan p = BumpPlan::blown_film_45();
  ASSERT_EQ(p.actuators.size(), 3u);
  EXPECT_EQ(p.actuators[1] - p.actuators[0], 15);
  EXPECT_EQ(p.actuators[2] - p.actuators[1], 15);
  EXPECT_EQ(p.input(4).sum(), 3.0);
}

TEST(BumpPlan, ExplicitWait) {
  BumpPlan p = BumpPlan::paper_5x5();
  p.wait = 12.0;
  EXPECT_NO_THROW(p.validate());
  EXPECT_EQ(p.wait_samples(), 120);
  p.wait = 6.0;  // not > theta + 5 tau = 6
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

TEST(BumpPlan, LargestAlphaClosedForm) {
  // A single bump of alpha: bending 2 alpha at its centre, so alpha <= min(u_max, l_b / 2).
  EXPECT_DOUBLE_EQ(largest_allowed_alpha(BumpPlan::paper_5x5(), ConstraintSet::cs1()), 1.0);
  EXPECT_DOUBLE_EQ(largest_allowed_alpha(BumpPlan::paper_5x5(), ConstraintSet::cs2()), 5.0);
  EXPECT_DOUBLE_EQ(largest_allowed_alpha(BumpPlan::blown_film_45(), ConstraintSet::cs1()), 1.0);
  EXPECT_DOUBLE_EQ(largest_allowed_alpha(BumpPlan::blown_film_45(), ConstraintSet::cs1(false)),
                   1.0);
  // Two adjacent bumps: every bending moment is +-alpha, so with a loose l_b min-max binds.
  BumpPlan adj = BumpPlan::paper_5x5();
  adj.actuators = {1, 2};
  ConstraintSet loose = ConstraintSet::cs2();
  loose.bend_limit = 100.0;
  EXPECT_DOUBLE_EQ(largest_allowed_alpha(adj, loose), 10.0);
}

TEST(BumpPlan, Cs1AcceptsAlphaOneRefusesOnePointFive) {
  BumpPlan p = BumpPlan::paper_5x5();
  EXPECT_NO_THROW(validate(p, ConstraintSet::cs1()));
  p.alpha = 1.5;
  const std::string msg = validation_message(p, ConstraintSet::cs1());
  ASSERT_FALSE(msg.empty());
  EXPECT_NE(msg.find("alpha = 1.5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("min-max"), std::string::npos) << msg;                // |u| = 1.5 > 1
  EXPECT_NE(msg.find("bending limit l_b = 2"), std::string::npos) << msg;  // 3 > 2
  EXPECT_NE(msg.find("largest allowed alpha is 1"), std::string::npos) << msg;
  // Bending alone: CS-2 allows |u| <= 10 but l_b = 10 caps alpha at 5.
  p.alpha = 6.0;
  const std::string msg2 = validation_message(p, ConstraintSet::cs2());
  EXPECT_NE(msg2.find("bending limit l_b = 10"), std::string::npos) << msg2;
  EXPECT_EQ(msg2.find("min-max"), std::string::npos) << msg2;
  p.alpha = 5.0;
  EXPECT_NO_THROW(validate(p, ConstraintSet::cs2()));
}

TEST(BumpPlan, FieldValidationNamesTheField) {
  auto msg_of = [](const BumpPlan& p) {
    try {
      p.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  BumpPlan p = BumpPlan::paper_5x5();
  p.settle_taus = 5.0;
  EXPECT_NE(msg_of(p).find("settle_taus"), std::string::npos);
  p = BumpPlan::paper_5x5();
  p.actuators = {5};
  EXPECT_NE(msg_of(p).find("actuator 5"), std::string::npos);
  p = BumpPlan::paper_5x5();
  p.scans = 91;
  EXPECT_NE(msg_of(p).find("scans = 91"), std::string::npos);
  p = BumpPlan::paper_5x5();
  p.alpha = 0.0;
  EXPECT_NE(msg_of(p).find("alpha"), std::string::npos);
  p = BumpPlan::paper_5x5();
  p.wait = 6.0;
  EXPECT_NE(msg_of(p).find("wait = 6"), std::string::npos);
  p = BumpPlan::paper_5x5();
  p.actuators_per_test = {{1}, {2}};
  EXPECT_NE(msg_of(p).find("actuators_per_test"), std::string::npos);
}

}  // namespace
}  // namespace cdlab::ident
