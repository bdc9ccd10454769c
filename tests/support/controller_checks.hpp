#pragma once
// Checks of the core::ControllerCore contract (controller.hpp) that hold for every controller
// kind, shared by the controller unit tests (header only, target cdlab_test_support; the
// allocation checks need cdlab_alloc_counter linked too).

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <stdexcept>

#include "alloc_counter.hpp"
#include "cdlab/core/controller.hpp"
#include "cdlab/core/process_model.hpp"

namespace cdlab::test {

/// On a controller without a model: start() before a model and step() before start() throw
/// std::logic_error, a wrong length std::invalid_argument, and a model that fails validation
/// (tau < 0) std::invalid_argument while the design made for `model` stays in force. Leaves
/// `c` started from u = 0 with `model`.
inline void expect_refuses_misuse(core::ControllerCore& c, const core::ProcessModel& model) {
  const int n = model.n;
  EXPECT_FALSE(c.has_model());
  EXPECT_THROW(c.start(Eigen::VectorXd::Zero(n)), std::logic_error);
  c.set_model(model);
  Eigen::VectorXd u(n);
  const Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(n, false);
  EXPECT_THROW(c.step(Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n), limited, u),
               std::logic_error);
  EXPECT_THROW(c.start(Eigen::VectorXd::Zero(n - 1)), std::invalid_argument);
  c.start(Eigen::VectorXd::Zero(n));
  EXPECT_THROW(c.step(Eigen::VectorXd::Zero(n - 1), Eigen::VectorXd::Zero(n), limited, u),
               std::invalid_argument);
  core::ProcessModel bad = model;
  bad.tau = -1.0;
  EXPECT_THROW(c.set_model(bad), std::invalid_argument);
  EXPECT_TRUE(c.has_model());
}

/// Bumpless start: a controller with a model, started with u0 applied and then held at zero
/// error (y = 0, the flat setpoint) with u0 applied, commands u0 (to 1e-12) for `samples`
/// samples.
inline void expect_bumpless_start(core::ControllerCore& c, const Eigen::VectorXd& u0,
                                  int samples = 50) {
  const Eigen::Index n = u0.size();
  c.start(u0);
  Eigen::VectorXd u(n);
  const Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(n, false);
  for (int k = 0; k < samples; ++k) {
    c.step(Eigen::VectorXd::Zero(n), u0, limited, u);
    ASSERT_LT((u - u0).cwiseAbs().maxCoeff(), 1e-12) << "sample " << k;
  }
}

/// The counter sees an Eigen allocation, so a zero from step_allocations() proves something.
inline void expect_counter_sees_allocations() {
  const long before = allocation_count();
  Eigen::VectorXd probe = Eigen::VectorXd::Random(1000);
  EXPECT_GT(allocation_count() - before, 0);
  EXPECT_GT(probe.size(), 0);
}

/// Heap allocations made by `steps` samples of a controller that has a model for n actuators:
/// started from u = 0, y = 0.1 everywhere, actuator 0 flagged limited (so anti-windup paths
/// run too).
inline long step_allocations(core::ControllerCore& c, int n, int steps = 100) {
  const Eigen::VectorXd y = Eigen::VectorXd::Constant(n, 0.1), ua = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd u(n);
  Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(n, false);
  c.start(ua);
  limited(0) = true;
  const long before = allocation_count();
  for (int k = 0; k < steps; ++k) c.step(y, ua, limited, u);
  return allocation_count() - before;
}

}  // namespace cdlab::test
