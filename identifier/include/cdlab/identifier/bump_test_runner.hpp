#pragma once
// The bump-test sequence as a sample-driven state machine (docs/DESIGN.md §2 lockstep, §4).
//
// The DDS node and the in-process Monte Carlo drive it the same way: for every profile
// y_k measured at t_k, on_sample() returns the input u_k to hold on [t_k, t_{k+1}).
// Per test (wait W = plan.wait_samples() samples):
//   bumping:   the sample that starts the test returns alpha p_i; that sample (j = 0) and the
//              next W samples j = 1..W are recorded as the step response y(t_k) with
//              t_k - t_step = j Ts; samples j = W - scans + 1 .. W are the steady-state scans.
//              At j = W the command goes back to zero.
//   returning: W samples at zero (the W-th starts the next test), so each test starts from
//              steady state (the plant is reset without disturbance: y_ss = G u + v, Eq. 13).
//   done:      after the last test's scans; the command stays zero.
// Sample indices and times come from the caller (no clock is read). Storage for all scans and
// responses is allocated in the constructor; on_sample() does not allocate.

#include <Eigen/Dense>
#include <cstdint>
#include <limits>
#include <vector>

#include "cdlab/identifier/bump_plan.hpp"

namespace cdlab::ident {

enum class BumpPhase { bumping, returning, done };
const char* to_string(BumpPhase phase);

/// One steady-state scan: the input held during the test and the profile measured.
struct SteadyStateScan {
  int test = 0;
  std::int64_t k = 0;  ///< sample index of the scan
  Eigen::VectorXd u;   ///< test input (actuator units)
  Eigen::VectorXd y;   ///< measured profile
};

/// Sampled response to one test's step up (input 0 -> u at t_step).
struct StepResponse {
  int test = 0;
  double t_step = 0.0;  ///< time the step was commanded
  /// Time the input went back to zero (infinity: not within the record). Earlier tests'
  /// steps up and down still decay during later ones; the dynamics fit superposes them.
  double t_return = std::numeric_limits<double>::infinity();
  Eigen::VectorXd u;     ///< step size
  Eigen::VectorXd time;  ///< t_k - t_step, j = 0..W (length W + 1)
  Eigen::MatrixXd y;     ///< (W + 1) x n measured profiles
};

/// What the runner collected; input to the least-squares and dynamics fits.
struct BumpData {
  std::vector<SteadyStateScan> scans;
  std::vector<StepResponse> responses;
};

class BumpTestRunner {
 public:
  /// Validates the plan (BumpPlan::validate); validate(plan, cs) against the constraint set
  /// is the caller's job before any move (the node does it when the scenario is loaded).
  explicit BumpTestRunner(BumpPlan plan);

  /// One sample. k must increase by one per call (std::invalid_argument otherwise, and for a
  /// profile of the wrong size or with a non-finite entry). Returns u_k; the reference stays
  /// valid until the next call.
  const Eigen::VectorXd& on_sample(std::int64_t k, double t_k, const Eigen::VectorXd& y_k);

  BumpPhase phase() const { return phase_; }
  bool done() const { return phase_ == BumpPhase::done; }
  /// Calls from the first (which starts test 0) to the one that records the last scan and
  /// sets done, inclusive: test i starts at call 2 W i, so (2 tests - 1) W + 1.
  std::int64_t samples_to_done() const;
  const BumpPlan& plan() const { return plan_; }
  /// Steady-state scans and step responses recorded so far (only completed entries; copies,
  /// so call it once at the end rather than per sample).
  BumpData data() const;
  int recorded_scans() const { return scans_recorded_; }
  /// Back to the start (same plan), keeping the storage.
  void reset();

 private:
  BumpPlan plan_;
  int wait_ = 0;
  BumpPhase phase_ = BumpPhase::bumping;
  int test_ = 0;
  int j_ = 0;  ///< samples since the test's step (bumping) or since the return (returning)
  bool started_ = false;
  std::int64_t last_k_ = 0;
  int scans_recorded_ = 0;
  Eigen::VectorXd command_;
  Eigen::VectorXd zero_;
  BumpData data_;
};

}  // namespace cdlab::ident
