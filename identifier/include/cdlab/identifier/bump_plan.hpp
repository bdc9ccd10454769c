#pragma once
// Bump-test plans (docs/DESIGN.md §4, paper Eqs. 13-16).
//
// Test i steps the actuators of the plan by alpha (u = alpha sum_{a in A_i} e_a, actuator
// units), holds the step for the wait time, takes the measured profile as steady-state scan(s)
// (paper Eq. 13: y_ss = G u + v), then returns the input to zero for the same wait so the next
// test starts from steady state. The wait must exceed theta + 5 tau (docs/DESIGN.md §4); the
// default theta + 8 tau leaves a relative transient of e^-8 = 3.4e-4, well under the noise.

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "cdlab/core/constraints.hpp"

namespace cdlab::ident {

struct BumpPlan {
  std::string name = "custom";
  int n = 5;                      ///< actuators = measurement points
  std::vector<int> actuators{2};  ///< 0-based actuators stepped in every test
  /// Optional per-test override (empty: every test steps `actuators`); when set its size is
  /// the number of tests and `tests` must equal it.
  std::vector<std::vector<int>> actuators_per_test;
  double alpha = 1.0;        ///< bump amplitude, actuator units, > 0
  int tests = 5;             ///< number of bump tests (repeats)
  int scans = 1;             ///< steady-state scans per test: the last `scans` samples of the wait
  double sample_time = 0.1;  ///< Ts, time units
  double prior_tau = 1.0;    ///< a-priori time constant used only to size the wait
  double prior_theta = 1.0;  ///< a-priori dead time used only to size the wait
  double settle_taus = 8.0;  ///< wait = prior_theta + settle_taus * prior_tau; must be > 5
  /// Explicit wait per test (time units); 0 = prior_theta + settle_taus * prior_tau. When set
  /// it must exceed prior_theta + 5 prior_tau.
  double wait = 0.0;

  /// Throws std::invalid_argument naming the field and value (n < 1, actuator out of range or
  /// repeated, alpha <= 0 or not finite, tests < 1, scans < 1 or more than the wait's samples,
  /// Ts <= 0, settle_taus <= 5, ...).
  void validate() const;

  /// Wait per test (and per return to zero), time units.
  double wait_time() const { return wait > 0.0 ? wait : prior_theta + settle_taus * prior_tau; }
  /// Samples the step is held: ceil(wait_time / Ts) (rounding guards against 8.9999...).
  int wait_samples() const;
  /// Actuators stepped in test i.
  const std::vector<int>& actuators_of(int test) const;
  /// Unit pattern p_i (sum of e_a over the test's actuators); the test input is alpha p_i.
  Eigen::VectorXd pattern(int test) const;
  Eigen::VectorXd input(int test) const { return alpha * pattern(test); }

  /// Paper 5x5 example: n = 5, centre actuator 2 (0-based, the paper's e_1 of Eq. 14),
  /// 5 tests, alpha = 1.
  static BumpPlan paper_5x5();
  /// Blown film (docs/DESIGN.md §7): n = 45, actuators {0, 15, 30} (15 apart, so the 13-point
  /// responses of a 7-parameter circulant do not overlap on the circular die; as in
  /// scenarios/blown-film-45.toml), 5 tests, alpha = 1.
  static BumpPlan blown_film_45();
};

/// Largest alpha for which every test input alpha p_i and the return to zero satisfy the
/// constraint set: min over tests of min(u_max / max_i p_i (over p_i > 0),
/// u_min / min_i p_i (over p_i < 0), l_b / max_r |bending_r(p)|). A single bump has bending 2
/// at its centre and 1 at its neighbours, so CS-1 (u_max = 1, l_b = 2) gives 1, CS-2 gives 5.
double largest_allowed_alpha(const BumpPlan& plan, const core::ConstraintSet& cs);

/// plan.validate(), cs.validate(), the plan size against n, and every test input (and zero)
/// against the limits; throws std::invalid_argument naming alpha, the violated limit, the test
/// and the actuator, and the largest allowed alpha.
void validate(const BumpPlan& plan, const core::ConstraintSet& cs);

}  // namespace cdlab::ident
