// The sampled SVD controller in closed loop with the paper's true 5x5 plant (Eq. 12),
// simulated exactly: tau = theta = 1, Ts = 0.1 (theta = 10 samples),
//     x_{k+1} = a x_k + (1 - a) G u_{k-10},  a = e^{-Ts/tau},   y_k = x_k + d.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/svd/svd_controller.hpp"

// The paper's models and plant, the lockstep loop, and the ControllerCore checks (misuse,
// no allocation in step(): tests/support's counter sees every heap allocation).
#include "alloc_counter.hpp"
#include "closed_loop.hpp"
#include "controller_checks.hpp"
#include "settings_checks.hpp"

namespace cdlab::svd {
namespace {

using test::table1_model;

Eigen::MatrixXd true_plant() { return test::paper_plant(); }

struct Trace : test::Trace {
  Eigen::MatrixXd m_cmd;  // n x steps, modal commands V^T u_cmd (modal_command())
};

// test::simulate (tests/support/closed_loop.hpp) that also records the modal command.
Trace simulate(SvdController& c, const Eigen::MatrixXd& g, const Eigen::VectorXd& d,
               const Eigen::VectorXd& u0, int steps, double limit = 1e300) {
  Trace t;
  t.m_cmd.resize(g.rows(), steps);
  static_cast<test::Trace&>(t) = test::simulate_with(
      c, g, [&d](int) -> const Eigen::VectorXd& { return d; }, u0, steps, limit,
      [&](int k) { t.m_cmd.col(k) = c.modal_command(); });
  return t;
}

TEST(SvdController, BumplessStartHoldsAppliedInput) {
  SvdController c;
  c.set_model(table1_model());
  test::expect_bumpless_start(c, (Eigen::VectorXd(5) << 0.3, -0.2, 0.5, 0.1, -0.4).finished());
}

TEST(SvdController, ControlledModesGoToZeroUncontrolledLeftAlone) {
  SvdController c;
  c.set_model(table1_model());
  const Eigen::MatrixXd r = core::real_fourier_matrix(5);
  const Eigen::VectorXd d = (Eigen::VectorXd(5) << 0.12, -0.05, 0.08, 0.15, -0.1).finished();
  const Eigen::VectorXd u0 = (Eigen::VectorXd(5) << 0.1, 0.0, -0.1, 0.05, 0.0).finished();
  const Trace t = simulate(c, true_plant(), d, u0, 600);
  const Eigen::VectorXd y_modal_end = r.transpose() * t.y.col(599);
  const Eigen::VectorXd y_modal_start = r.transpose() * t.y.col(0);
  // Controlled directions: columns 0, 1, 2 of R (k = 0 and the pair k = 1). Closed-loop time
  // constant about lambda + theta = 2.7, so after 60 time units the error is < 1e-6 of start.
  for (int i = 0; i < 3; ++i)
    EXPECT_LT(std::abs(y_modal_end(i)), 1e-6 * std::abs(y_modal_start(i)) + 1e-12) << i;
  // Uncontrolled (k = 2 pair): the modal input stays at its start value, so its output mode
  // is the disturbance plus the true plant's response to that constant input.
  const Eigen::VectorXd m0 = r.transpose() * u0;
  const Eigen::MatrixXd lambda_t = r.transpose() * true_plant() * r;  // diagonal
  for (int k = 0; k < 600; ++k) {
    const Eigen::VectorXd m = r.transpose() * t.u.col(k);
    for (int i = 3; i < 5; ++i) ASSERT_NEAR(m(i), m0(i), 1e-12) << "sample " << k;
  }
  for (int i = 3; i < 5; ++i) {
    const double expected = (r.transpose() * d)(i) + lambda_t(i, i) * m0(i);
    EXPECT_NEAR(y_modal_end(i), expected, 1e-9);
  }
}

TEST(SvdController, Theorem1WrongSignGrowsUntilLimitBinds) {
  // The model claims the third gain (true -0.0236, model +0.0568) with a tiny radius, so the
  // design controls it with the wrong sign. Theorem 1: unstable; with limits the input
  // grows until an actuator saturates, whatever the disturbance size.
  core::ProcessModel m = table1_model();
  m.gain_radius(2) = 0.005;
  m.confident = {true, true, true};
  SvdController wrong;
  wrong.set_model(m);
  ASSERT_EQ(wrong.design().info.controlled_directions, 5);
  const Eigen::MatrixXd r = core::real_fourier_matrix(5);
  const Eigen::VectorXd d = 0.01 * (r.col(3) + r.col(4)) + 0.02 * r.col(0);
  const Eigen::VectorXd u0 = Eigen::VectorXd::Zero(5);
  const Trace t = simulate(wrong, true_plant(), d, u0, 1500, 1.0);
  ASSERT_GE(t.first_limited, 0) << "no actuator limit ever bound";
  const Eigen::VectorXd m_end = r.transpose() * t.u.col(1499);
  EXPECT_GT(std::hypot(m_end(3), m_end(4)), 1.0);  // grew far beyond the 0.01 disturbance
  std::printf("wrong sign: first limit at t = %.1f, |m_k2| at end = %.3f\n", 0.1 * t.first_limited,
              std::hypot(m_end(3), m_end(4)));
  // Positive control: the same design with the correct sign never reaches the limits and
  // removes the k = 2 output component.
  m.gains(2) = -0.0236;
  SvdController right;
  right.set_model(m);
  ASSERT_EQ(right.design().info.controlled_directions, 5);
  const Trace tr = simulate(right, true_plant(), d, u0, 1500, 1.0);
  EXPECT_EQ(tr.first_limited, -1);
  const Eigen::VectorXd y_end = r.transpose() * tr.y.col(1499);
  EXPECT_LT(std::hypot(y_end(3), y_end(4)), 1e-3 * 0.01 * std::sqrt(2.0));
}

TEST(SvdController, BackCalculationStopsWindup) {
  // A uniform disturbance of -6 needs u = 6/4.2 = 1.43 per actuator: beyond the limit of 1.
  const Eigen::VectorXd d = Eigen::VectorXd::Constant(5, -6.0);
  const Eigen::VectorXd u0 = Eigen::VectorXd::Zero(5);
  const double mode0_limit = std::sqrt(5.0);  // V^T u for u = 1 everywhere
  SvdController aw;
  aw.set_model(table1_model());
  const Trace ta = simulate(aw, true_plant(), d, u0, 600, 1.0);
  ASSERT_GE(ta.first_limited, 0);
  SvdSettings none;
  none.anti_windup = AntiWindup::none;
  SvdController wind(none);
  wind.set_model(table1_model());
  const Trace tw = simulate(wind, true_plant(), d, u0, 600, 1.0);
  // With back-calculation the modal command tracks the reachable level; without, it winds up.
  EXPECT_LT(ta.m_cmd(0, 599), mode0_limit + 0.5);
  EXPECT_GT(tw.m_cmd(0, 599), mode0_limit + 5.0);
  std::printf("mode 0 command at t = 60: back-calculation %.3f, none %.3f (limit %.3f)\n",
              ta.m_cmd(0, 599), tw.m_cmd(0, 599), mode0_limit);
}

TEST(SvdController, DenseAndFourierPathsAgree) {
  const core::ProcessModel c = table1_model();
  const core::ProcessModel g = test::as_general(c);
  SvdSettings fourier;
  fourier.fourier_min_n = 1;  // force the FFTW path at n = 5
  SvdController fc(fourier), dc;
  fc.set_model(c);
  dc.set_model(g);
  const Eigen::VectorXd d = (Eigen::VectorXd(5) << 0.1, -0.2, 0.05, 0.0, 0.3).finished();
  const Trace tf = simulate(fc, true_plant(), d, Eigen::VectorXd::Zero(5), 200);
  const Trace td = simulate(dc, true_plant(), d, Eigen::VectorXd::Zero(5), 200);
  EXPECT_LT((tf.u - td.u).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(SvdController, StepDoesNotAllocate) {
  if (!test::allocation_counting_available()) GTEST_SKIP() << "off under AddressSanitizer";
  test::expect_counter_sees_allocations();
  // n = 64, 1000: FFTW path; n = 5, 45: dense R (fourier_min_n = 64). Actuator 0 is flagged
  // limited: the anti-windup path runs too.
  for (const int n : {5, 45, 64, 1000}) {
    SvdController c;
    c.set_model(test::circulant_model(n, Eigen::Vector3d(1.0, 0.5, 0.2), 0.05));
    EXPECT_EQ(test::step_allocations(c, n), 0) << "n = " << n;
  }
  // A general structure: dense U^T and V.
  SvdController g;
  g.set_model(test::as_general(test::circulant_model(20, Eigen::Vector3d(1.0, 0.5, 0.2), 0.05)));
  EXPECT_EQ(test::step_allocations(g, 20), 0) << "general n = 20";
}

TEST(SvdController, NewModelWhileRunningIsBumpless) {
  SvdController c;
  c.set_model(table1_model());
  const Eigen::VectorXd d = (Eigen::VectorXd(5) << 0.1, -0.2, 0.05, 0.0, 0.3).finished();
  simulate(c, true_plant(), d, Eigen::VectorXd::Zero(5), 50);  // leaves c running
  Eigen::VectorXd u_last(5);
  const Eigen::MatrixXd r = core::real_fourier_matrix(5);
  u_last = r * c.modal_command();
  core::ProcessModel m2 = table1_model();
  m2.version = 2;
  m2.gain_radius(1) = 0.53;  // relative radius 0.992: slower design in k = 1
  c.set_model(m2);
  ASSERT_TRUE(c.running());
  EXPECT_GT(c.design().directions[1].tuning.lambda, 1.7);
  Eigen::VectorXd u(5);
  const Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(5, false);
  c.step(Eigen::VectorXd::Zero(5), u_last, limited, u);
  EXPECT_LT((u - u_last).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SvdController, RejectsMisuse) {
  SvdController c;
  test::expect_refuses_misuse(c, table1_model());
  EXPECT_EQ(c.design().info.controlled_directions, 3);  // a failing model keeps the old design
}

TEST(SvdController, ContextConstructorGivesBitIdenticalCommands) {
  // The windup case (limits bind, so the back-calculation path runs too) and the Table 1
  // disturbance rejection, each through both constructors with the same non-default setting.
  core::ControllerContext ctx = test::controller_context("svd", 5, 0.1);
  ctx.settings.set("lambda_min_factor", 2.0);
  ctx.settings.set("tracking_time", 0.5);
  SvdSettings s;
  s.lambda_min_factor = 2.0;
  s.tracking_time = 0.5;
  const Eigen::VectorXd windup = Eigen::VectorXd::Constant(5, -6.0);
  const Eigen::VectorXd d = (Eigen::VectorXd(5) << 0.12, -0.05, 0.08, 0.15, -0.1).finished();
  for (const double limit : {1.0, 1e300}) {
    const Eigen::VectorXd& dist = limit < 10.0 ? windup : d;
    SvdController from_ctx(ctx), from_settings(s);
    EXPECT_EQ(from_ctx.name(), "svd");
    from_ctx.set_model(table1_model());
    from_settings.set_model(table1_model());
    const Trace a = simulate(from_ctx, true_plant(), dist, Eigen::VectorXd::Zero(5), 600, limit);
    const Trace b =
        simulate(from_settings, true_plant(), dist, Eigen::VectorXd::Zero(5), 600, limit);
    EXPECT_TRUE((a.u.array() == b.u.array()).all()) << "limit " << limit;
    EXPECT_TRUE((a.m_cmd.array() == b.m_cmd.array()).all()) << "limit " << limit;
    EXPECT_EQ(a.first_limited, b.first_limited);
  }
}

TEST(SvdController, DesignReportOnTable1) {
  SvdController c;
  EXPECT_TRUE(c.design_report().empty());
  c.set_model(table1_model());
  const core::DesignReport r = c.design_report();
  const SvdDesign& d = c.design();

  const core::DesignFact* lambda = r.find("lambda");
  const core::DesignFact* mu = r.find("mu");
  ASSERT_NE(lambda, nullptr);
  ASSERT_NE(mu, nullptr);
  EXPECT_EQ(lambda->unit, "time");
  ASSERT_EQ(lambda->values.size(), 3u);
  ASSERT_EQ(mu->values.size(), 3u);
  // Controlled directions are columns 0, 1, 2 of R (k = 0 and the pair k = 1).
  for (int i = 0; i < 3; ++i) {
    const DirectionDesign& dir = d.directions[static_cast<std::size_t>(i)];
    ASSERT_EQ(dir.status, DirectionStatus::controlled);
    EXPECT_EQ(lambda->values[static_cast<std::size_t>(i)], dir.tuning.lambda);
    EXPECT_EQ(mu->values[static_cast<std::size_t>(i)], dir.mu_peak);
    EXPECT_DOUBLE_EQ(lambda->values[static_cast<std::size_t>(i)], 1.7);
  }
  EXPECT_NEAR(r.number("mu_total"), 0.5416, 1e-3);
  EXPECT_EQ(r.number("mu_total"), d.info.system_mu);
  EXPECT_EQ(*std::max_element(mu->values.begin(), mu->values.end()), r.number("mu_total"));
  ASSERT_NE(r.find("controlled_directions"), nullptr);
  EXPECT_EQ(r.find("controlled_directions")->values, std::vector<double>{3.0});
  ASSERT_NE(r.find("direction_status"), nullptr);
  EXPECT_EQ(r.find("direction_status")->text,
            "controlled,controlled,controlled,not_confident,not_confident");
  ASSERT_NE(r.find("design_status"), nullptr);
  EXPECT_EQ(r.find("design_status")->text, "ok");

  // A later model replaces the facts.
  core::ProcessModel m = table1_model();
  m.confident = {true, false, false};
  c.set_model(m);
  const core::DesignReport r1 = c.design_report();
  EXPECT_EQ(r1.number("controlled_directions"), 1.0);
  EXPECT_EQ(r1.find("lambda")->values.size(), 1u);
  EXPECT_EQ(r1.find("direction_status")->text,
            "controlled,not_confident,not_confident,not_confident,not_confident");
}

}  // namespace
}  // namespace cdlab::svd
