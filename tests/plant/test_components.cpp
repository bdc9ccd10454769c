// Unit tests of the plant's parts: delay line, CVODE wrapper, process right-hand side.

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>

#include "cdlab/plant/cd_process.hpp"
#include "cdlab/plant/cvode_integrator.hpp"
#include "cdlab/plant/delay_line.hpp"
#include "plant_test_util.hpp"

namespace cdlab::plant {
namespace {

TEST(PlantDelayLine, CapacityAndBreakpoints) {
  DelayLine line(2, 0.37, 0.1);
  EXPECT_EQ(line.capacity(), 6);  // ceil(3.7) + 2
  EXPECT_TRUE(std::isinf(line.next_breakpoint_after(0.0)));
  EXPECT_EQ(line.delayed_at(0.5), Eigen::VectorXd::Zero(2));
  for (int j = 0; j < 20; ++j) {
    line.push(0.1 * j, Eigen::VectorXd::Constant(2, j + 1.0));
  }
  // Entry j is active on [0.1 j + 0.37, 0.1 (j + 1) + 0.37).
  EXPECT_EQ(line.delayed_at(1.9 + 0.37)(0), 20.0);
  EXPECT_EQ(line.delayed_at(1.8)(0), 15.0);  // 1.8 - 0.37 = 1.43 -> j = 14
  EXPECT_NEAR(line.next_breakpoint_after(1.8), 1.87, 1e-12);
  EXPECT_TRUE(std::isinf(line.next_breakpoint_after(1.9 + 0.37)));
  // Only ceil(theta/Ts) + 2 = 6 inputs are kept (j = 14..19): the one active at t = 1.5
  // (j = 11) is gone.
  EXPECT_THROW(line.delayed_at(1.5), std::logic_error);
  EXPECT_THROW(line.push(1.9, Eigen::VectorXd::Zero(2)), std::invalid_argument);
  EXPECT_THROW(line.push(2.0, Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

TEST(PlantDelayLine, ZeroDelayAndInitialInput) {
  DelayLine line(1, 0.0, 0.1);
  line.reset(Eigen::VectorXd::Constant(1, 3.0));
  EXPECT_EQ(line.delayed_at(-5.0)(0), 3.0);
  line.push(0.0, Eigen::VectorXd::Constant(1, 4.0));
  EXPECT_EQ(line.delayed_at(0.0)(0), 4.0);
  EXPECT_EQ(line.delayed_at(-1e-12)(0), 3.0);
}

TEST(PlantCdProcess, RightHandSide) {
  CdProcess p(test::paper_g(), 2.0);
  Eigen::VectorXd u = Eigen::VectorXd::Constant(5, 1.0), x = Eigen::VectorXd::Constant(5, 1.0);
  p.set_delayed_input(u);
  Eigen::VectorXd xdot(5);
  p.rhs(0.0, Eigen::Map<const Eigen::VectorXd>(x.data(), 5),
        Eigen::Map<Eigen::VectorXd>(xdot.data(), 5));
  // Row sums of G are 4.2: (-1 + 4.2) / 2.
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(xdot(i), 1.6, 1e-14);
  Eigen::VectorXd xdot2(5);
  p.derivative(x, u, xdot2);
  EXPECT_EQ(xdot, xdot2);
  EXPECT_THROW(CdProcess(Eigen::MatrixXd::Ones(2, 3), 1.0), std::invalid_argument);
  EXPECT_THROW(CdProcess(test::paper_g(), 0.0), std::invalid_argument);
}

TEST(PlantCvode, ExponentialDecayToTolerance) {
  // tau dx/dt = -x, x(0) = 1: x(t) = e^{-t/tau}.
  CdProcess p(Eigen::MatrixXd::Identity(3, 3), 1.0);
  for (const auto method : {CvodeMethod::adams, CvodeMethod::bdf}) {
    for (const auto iteration : {CvodeIteration::fixed_point, CvodeIteration::newton_diag}) {
      CvodeSettings s;
      s.method = method;
      s.iteration = iteration;
      CvodeIntegrator integ(p, s);
      integ.reset(0.0, Eigen::VectorXd::Ones(3));
      integ.integrate_to(2.0);
      EXPECT_EQ(integ.time(), 2.0);
      EXPECT_NEAR(integ.state()(0), std::exp(-2.0), 1e-9)
          << to_string(method) << " " << to_string(iteration);
      EXPECT_GT(integ.stats().steps, 0);
    }
  }
}

TEST(PlantCvode, FailureNamesCallAndFlag) {
  CdProcess p(Eigen::MatrixXd::Identity(2, 2), 1.0);
  CvodeSettings s;
  s.max_steps = 2;
  CvodeIntegrator integ(p, s);
  integ.reset(0.0, Eigen::VectorXd::Ones(2));
  try {
    integ.integrate_to(100.0);
    FAIL() << "no exception";
  } catch (const SundialsError& e) {
    EXPECT_NE(std::string(e.what()).find("CVode"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("CV_TOO_MUCH_WORK"), std::string::npos) << e.what();
    EXPECT_EQ(e.flag(), -1);
    std::cout << "[ info ] " << e.what() << "\n";
  }
  CvodeSettings bad;
  bad.atol = -1.0;
  EXPECT_THROW(CvodeIntegrator(p, bad), std::invalid_argument);
}

}  // namespace
}  // namespace cdlab::plant
