#include "cdlab/identifier/bump_plan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "cdlab/core/text_format.hpp"

namespace cdlab::ident {
namespace {

[[noreturn]] void fail(const BumpPlan& plan, const std::string& what) {
  throw std::invalid_argument("bump plan '" + plan.name + "': " + what);
}

void check_actuators(const BumpPlan& plan, const std::vector<int>& acts, const std::string& field) {
  if (acts.empty()) fail(plan, field + " is empty");
  std::vector<int> sorted = acts;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (sorted[i] < 0 || sorted[i] >= plan.n) {
      fail(plan, field + " holds actuator " + std::to_string(sorted[i]) + ", outside 0.." +
                     std::to_string(plan.n - 1));
    }
    if (i > 0 && sorted[i] == sorted[i - 1]) {
      fail(plan, field + " repeats actuator " + std::to_string(sorted[i]));
    }
  }
}

}  // namespace

void BumpPlan::validate() const {
  if (n < 1) fail(*this, "n = " + std::to_string(n) + " must be >= 1");
  if (!(std::isfinite(alpha) && alpha > 0.0))
    fail(*this, "alpha = " + core::format_number(alpha) + " must be > 0");
  if (tests < 1) fail(*this, "tests = " + std::to_string(tests) + " must be >= 1");
  if (!(std::isfinite(sample_time) && sample_time > 0.0)) {
    fail(*this, "sample_time = " + core::format_number(sample_time) + " must be > 0");
  }
  if (!(std::isfinite(prior_tau) && prior_tau > 0.0)) {
    fail(*this, "prior_tau = " + core::format_number(prior_tau) + " must be > 0");
  }
  if (!(std::isfinite(prior_theta) && prior_theta >= 0.0)) {
    fail(*this, "prior_theta = " + core::format_number(prior_theta) + " must be >= 0");
  }
  // docs/DESIGN.md §4: steady state means t > theta + 5 tau.
  if (!(std::isfinite(settle_taus) && settle_taus > 5.0)) {
    fail(*this, "settle_taus = " + core::format_number(settle_taus) +
                    " must be > 5 (wait > theta + 5 tau)");
  }
  if (!(std::isfinite(wait) && wait >= 0.0))
    fail(*this, "wait = " + core::format_number(wait) + " must be >= 0");
  if (wait > 0.0 && !(wait > prior_theta + 5.0 * prior_tau)) {
    fail(*this, "wait = " + core::format_number(wait) +
                    " must exceed prior_theta + 5 prior_tau = " +
                    core::format_number(prior_theta + 5.0 * prior_tau));
  }
  if (actuators_per_test.empty()) {
    check_actuators(*this, actuators, "actuators");
  } else {
    if (static_cast<int>(actuators_per_test.size()) != tests) {
      fail(*this, "actuators_per_test has " + std::to_string(actuators_per_test.size()) +
                      " entries but tests = " + std::to_string(tests));
    }
    for (std::size_t i = 0; i < actuators_per_test.size(); ++i) {
      check_actuators(*this, actuators_per_test[i],
                      "actuators_per_test[" + std::to_string(i) + "]");
    }
  }
  if (scans < 1 || scans > wait_samples()) {
    fail(*this, "scans = " + std::to_string(scans) + " must be in 1.." +
                    std::to_string(wait_samples()) + " (the samples of the wait)");
  }
}

int BumpPlan::wait_samples() const {
  return static_cast<int>(std::ceil(wait_time() / sample_time - 1e-9));
}

const std::vector<int>& BumpPlan::actuators_of(int test) const {
  if (test < 0 || test >= tests) {
    throw std::out_of_range("bump plan '" + name + "': test " + std::to_string(test) +
                            " outside 0.." + std::to_string(tests - 1));
  }
  return actuators_per_test.empty() ? actuators
                                    : actuators_per_test[static_cast<std::size_t>(test)];
}

Eigen::VectorXd BumpPlan::pattern(int test) const {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(n);
  for (int a : actuators_of(test)) p(a) += 1.0;
  return p;
}

BumpPlan BumpPlan::paper_5x5() {
  BumpPlan plan;
  plan.name = "paper-5x5";
  plan.n = 5;
  plan.actuators = {2};
  plan.tests = 5;
  return plan;
}

BumpPlan BumpPlan::blown_film_45() {
  BumpPlan plan;
  plan.name = "blown-film-45";
  plan.n = 45;
  plan.actuators = {0, 15, 30};
  plan.tests = 5;
  return plan;
}

double largest_allowed_alpha(const BumpPlan& plan, const core::ConstraintSet& cs) {
  const double inf = std::numeric_limits<double>::infinity();
  double best = inf;
  for (int s = 0; s < plan.tests; ++s) {
    const Eigen::VectorXd p = plan.pattern(s);
    for (int i = 0; i < plan.n; ++i) {
      if (p(i) > 0.0) best = std::min(best, cs.u_max > 0.0 ? cs.u_max / p(i) : 0.0);
      if (p(i) < 0.0) best = std::min(best, cs.u_min < 0.0 ? cs.u_min / p(i) : 0.0);
    }
    const int rows = core::bending_row_count(plan.n, cs.periodic);
    for (int r = 0; r < rows; ++r) {
      const double b = std::abs(core::bending_moment(p, r, cs.periodic));
      if (b > 0.0) best = std::min(best, cs.bend_limit / b);
    }
  }
  return best;
}

void validate(const BumpPlan& plan, const core::ConstraintSet& cs) {
  plan.validate();
  cs.validate();
  if (!(cs.u_min <= 0.0 && 0.0 <= cs.u_max)) {
    fail(plan, "the return to u = 0 between tests leaves [u_min, u_max] = [" +
                   core::format_number(cs.u_min) + ", " + core::format_number(cs.u_max) +
                   "] of constraint set " + cs.name);
  }
  const double largest = largest_allowed_alpha(plan, cs);
  for (int s = 0; s < plan.tests; ++s) {
    const Eigen::VectorXd u = plan.input(s);
    const core::ConstraintCheck check = core::check_constraints(u, cs);
    if (check.satisfied()) continue;
    std::string what = "alpha = " + core::format_number(plan.alpha) + " in test " +
                       std::to_string(s) + " violates";
    if (check.minmax_violations > 0) {
      what += " the min-max limits [u_min, u_max] = [" + core::format_number(cs.u_min) + ", " +
              core::format_number(cs.u_max) +
              "] (largest |u| = " + core::format_number(check.max_abs_u) + ")";
    }
    if (check.bending_violations > 0) {
      if (check.minmax_violations > 0) what += " and";
      int worst_row = 0;
      double worst = 0.0;
      const int rows = core::bending_row_count(plan.n, cs.periodic);
      for (int r = 0; r < rows; ++r) {
        const double b = std::abs(core::bending_moment(u, r, cs.periodic));
        if (b > worst) {
          worst = b;
          worst_row = r;
        }
      }
      what += " the bending limit l_b = " + core::format_number(cs.bend_limit) +
              " (bending moment " + core::format_number(worst) + " in bending row " +
              std::to_string(worst_row) + ")";
    }
    what += " of constraint set " + cs.name + "; the largest allowed alpha is " +
            core::format_number(largest);
    fail(plan, what);
  }
}

}  // namespace cdlab::ident
