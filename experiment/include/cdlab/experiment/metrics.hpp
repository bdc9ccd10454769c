#pragma once
// Figures of merit of one closed-loop arm (docs/DESIGN.md §7, the paper's Tables 2 and 3).
//   sigma(y) = sqrt(mean_i y_i^2)
//   sigma_initial = sigma(d), the disturbance
//   sigma_final   = RMS of the noise-free output x + d over the last settle window before
//                   the arm's end (sqrt of the mean of y_i(t_k)^2 over i and k)
//   settled       = the steady-state rule (docs/DESIGN.md "Steady state"): in whole samples,
//                   with W = window, checks after c = min, min + W, ... samples and after
//                   max, each once two whole windows exist (c >= 2W):
//                   |sigma[c-W, c) - sigma[c-2W, c-W)| <= tolerance * sigma[c-2W, c-W);
//                   the arm ends at the first check that holds, or at max (unsettled unless
//                   the check there holds)
//   sigma_window_min/max = min/max over the last window's samples of sigma(y(t_k))
//   max_abs_u, max_bending: over the applied inputs of the arm
//   constraint_violations: samples whose COMMAND (before the plant enforced anything)
//                   broke a min-max or bending row by more than 1e-4

#include <Eigen/Dense>
#include <cstddef>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/constraints.hpp"

namespace cdlab::experiment {

double profile_sigma(const Eigen::VectorXd& y);

/// What ArmRecorder needs of core::check_constraints, with the same arithmetic (so the same
/// bits) in one pass and without its per-row range check and modulo: it runs twice per sample
/// of every arm, and was 6% of a Monte Carlo run's CPU. max_abs_u and max_abs_bending are
/// check_constraints' fields; satisfied is its satisfied() at `tolerance` (a NaN fails).
struct ConstraintExtent {
  double max_abs_u = 0.0;
  double max_abs_bending = 0.0;
  bool satisfied = true;
};
ConstraintExtent constraint_extent(const Eigen::VectorXd& u, const core::ConstraintSet& cs,
                                   double tolerance = 0.0);

struct ArmMetrics {
  std::string name;
  std::string controller;
  std::string constraint_set;
  double sigma_initial = 0.0;
  double sigma_final = 0.0;
  /// 2-sigma, the figure mills quote: 2 * sigma_initial, 2 * sigma_final.
  double two_sigma_initial = 0.0;
  double two_sigma_final = 0.0;
  /// Steady state (docs/DESIGN.md): whether the arm ended settled, the time it ran, and the
  /// range of the per-sample profile sigma over its last settle window.
  bool settled = true;
  double duration = 0.0;
  double sigma_window_min = 0.0;
  double sigma_window_max = 0.0;
  std::string model = "identified";  ///< the model its controllers designed for
  double max_abs_u = 0.0;
  double max_bending = 0.0;
  int constraint_violations = 0;
  /// Samples the arm ran, and of those the ones whose applied input was a command (not the
  /// held input the plant applies when it refused a command or had none): 0 commanded is an
  /// arm that never closed the loop (verdict.hpp).
  long long samples = 0;
  long long commanded = 0;
};

struct Event {
  long k = 0;
  double t = 0.0;
  std::string kind;  ///< "swap", "fault", ...
  std::string detail;
  /// "swap": the controller instance that drives the plant from sample k on (scheduled or
  /// live, whichever path recorded it), so reports need not read `detail`.
  std::string to;
};

/// How long an arm runs, in whole samples (config::min_arm_samples and friends).
struct SettleRule {
  long long min_samples = 1;     ///< the arm runs at least this many samples
  long long max_samples = 1;     ///< and at most this many
  long long window_samples = 1;  ///< W, in 1..min_samples
  double tolerance = 0.0;        ///< relative change of sigma allowed, >= 0
  double sample_time = 1.0;      ///< Ts: ArmMetrics::duration = samples run x Ts
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// The rule of a scenario's [run] section.
SettleRule settle_rule(const config::Scenario& s);

/// Accumulates one arm's samples; keeps the time series when asked (reports, figures).
///
/// The kept series is bounded: once it holds kMaxSeriesSamples samples, every other one is
/// dropped and only every 2nd (then 4th, ...) further sample is kept, so a 10^6-sample soak
/// keeps its figures (at a coarser time step) in bounded memory. The metrics always use every
/// sample.
class ArmRecorder {
 public:
  static constexpr std::size_t kMaxSeriesSamples = 16384;

  /// Throws std::invalid_argument for a rule that does not validate.
  ArmRecorder(std::string name, std::string controller, core::ConstraintSet cs,
              Eigen::VectorXd disturbance, const SettleRule& rule, bool keep_series);
  /// Sample k (the arm's samples come in order 0, 1, ...): noise-free output at t_k, the
  /// command answering k and the input applied on [t_k, t_{k+1}). Ignored once done(): a
  /// sample after the arm's end never enters its metrics. `commanded`: the applied input was
  /// a command (false: the plant held the input, AppliedInput with an empty command).
  void add(long k, double t, const Eigen::VectorXd& y_clean, const Eigen::VectorXd& command,
           const Eigen::VectorXd& applied, bool commanded = true);
  /// The arm is over: it settled at a check, or ran max_samples.
  bool done() const { return settled_ || count_ >= rule_.max_samples; }
  bool settled() const { return settled_; }
  /// Samples added (the arm's length once done()).
  long long samples() const { return count_; }
  const std::string& name() const { return m_.name; }
  void event(Event e) { events_.push_back(std::move(e)); }
  ArmMetrics metrics() const;

  /// Kept samples are every series_stride()-th sample of the arm.
  long series_stride() const { return stride_; }
  const std::vector<double>& times() const { return t_; }
  const std::vector<Eigen::VectorXd>& outputs() const { return y_; }
  const std::vector<Eigen::VectorXd>& inputs() const { return u_; }
  const std::vector<Event>& events() const { return events_; }
  const Eigen::VectorXd& disturbance() const { return d_; }
  const Eigen::VectorXd& final_output() const { return last_y_; }

 private:
  /// Sum of y^2 over a run of samples, its value count and the range of per-sample sigma.
  struct Window {
    double sum_sq = 0.0;
    long long values = 0;
    long long samples = 0;
    double sigma_min = 0.0, sigma_max = 0.0;
    void add(double sq, long long n, double sigma);
    double sigma() const;
  };
  void thin_series();
  /// The settle rule for the window [c - W, c) against [c - 2W, c - W).
  bool steady(const Window& before, const Window& last) const;

  ArmMetrics m_;
  core::ConstraintSet cs_;
  Eigen::VectorXd d_;
  SettleRule rule_;
  long long count_ = 0;
  long long commanded_ = 0;
  bool settled_ = false;
  // Windows on the check grid (they end at min_samples + j W): the one filling, the last two
  // complete ones.
  Window filling_, grid_last_, grid_before_;
  long long grid_complete_ = 0;  // complete grid windows so far
  // The two windows before max_samples, [max - 2W, max - W) and [max - W, max): the final
  // check when max is off the grid, and the final window of an arm that ran to max.
  Window tail_before_, tail_last_;
  bool keep_;
  long stride_ = 1;
  long seen_ = 0;  // samples added (kept or not)
  std::vector<double> t_;
  std::vector<Eigen::VectorXd> y_, u_;
  std::vector<Event> events_;
  Eigen::VectorXd last_y_;
};

}  // namespace cdlab::experiment
