#pragma once
// Figures of merit of one closed-loop arm (docs/DESIGN.md §7, the paper's Tables 2 and 3).
//   sigma(y) = sqrt(mean_i y_i^2)
//   sigma_initial = sigma(d), the disturbance
//   sigma_final   = RMS of the noise-free output x + d over the samples of the last
//                   settle_window time units (sqrt of the mean of y_i(t_k)^2 over i and k)
//   max_abs_u, max_bending: over the applied inputs of the arm
//   constraint_violations: samples whose COMMAND (before the plant enforced anything)
//                   broke a min-max or bending row by more than 1e-4

#include <Eigen/Dense>
#include <cstddef>
#include <string>
#include <vector>

#include "cdlab/core/constraints.hpp"

namespace cdlab::experiment {

double profile_sigma(const Eigen::VectorXd& y);

struct ArmMetrics {
  std::string name;
  std::string controller;
  std::string constraint_set;
  double sigma_initial = 0.0;
  double sigma_final = 0.0;
  double max_abs_u = 0.0;
  double max_bending = 0.0;
  int constraint_violations = 0;
};

struct Event {
  long k = 0;
  double t = 0.0;
  std::string kind;  ///< "swap", "fault", ...
  std::string detail;
};

/// Accumulates one arm's samples; keeps the time series when asked (reports, figures).
///
/// The kept series is bounded: once it holds kMaxSeriesSamples samples, every other one is
/// dropped and only every 2nd (then 4th, ...) further sample is kept, so a 10^6-sample soak
/// keeps its figures (at a coarser time step) in bounded memory. The metrics always use every
/// sample.
class ArmRecorder {
 public:
  static constexpr std::size_t kMaxSeriesSamples = 16384;

  ArmRecorder(std::string name, std::string controller, core::ConstraintSet cs,
              Eigen::VectorXd disturbance, double duration, double settle_window, bool keep_series);
  /// Sample k: noise-free output at t_k, the command answering k and the input applied on
  /// [t_k, t_{k+1}).
  void add(long k, double t, const Eigen::VectorXd& y_clean, const Eigen::VectorXd& command,
           const Eigen::VectorXd& applied);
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
  const Eigen::VectorXd& final_input() const { return last_u_; }

 private:
  void thin_series();

  ArmMetrics m_;
  core::ConstraintSet cs_;
  Eigen::VectorXd d_;
  double window_start_;
  double sum_sq_ = 0.0;
  long count_ = 0;
  bool keep_;
  long stride_ = 1;
  long seen_ = 0;  // samples added (kept or not)
  std::vector<double> t_;
  std::vector<Eigen::VectorXd> y_, u_;
  std::vector<Event> events_;
  Eigen::VectorXd last_y_, last_u_;
};

}  // namespace cdlab::experiment
