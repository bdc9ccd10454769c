#include "cdlab/experiment/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace cdlab::experiment {

double profile_sigma(const Eigen::VectorXd& y) {
  return y.size() == 0 ? 0.0 : std::sqrt(y.squaredNorm() / static_cast<double>(y.size()));
}

ArmRecorder::ArmRecorder(std::string name, std::string controller, core::ConstraintSet cs,
                         Eigen::VectorXd disturbance, double duration, double settle_window,
                         bool keep_series)
    : cs_(std::move(cs)),
      d_(std::move(disturbance)),
      window_start_(duration - settle_window),
      keep_(keep_series) {
  m_.name = std::move(name);
  m_.controller = std::move(controller);
  m_.constraint_set = cs_.name;
  m_.sigma_initial = profile_sigma(d_);
}

void ArmRecorder::add(long k, double t, const Eigen::VectorXd& y_clean,
                      const Eigen::VectorXd& command, const Eigen::VectorXd& applied) {
  (void)k;
  // A small tolerance keeps a sample that lands on the window edge by rounding inside it.
  if (t >= window_start_ - 1e-9) {
    sum_sq_ += y_clean.squaredNorm();
    count_ += y_clean.size();
  }
  const auto check = core::check_constraints(applied, cs_);
  m_.max_abs_u = std::max(m_.max_abs_u, check.max_abs_u);
  m_.max_bending = std::max(m_.max_bending, check.max_abs_bending);
  if (command.size() == applied.size() && !core::check_constraints(command, cs_, 1e-4).satisfied())
    ++m_.constraint_violations;
  last_y_ = y_clean;
  last_u_ = applied;
  if (keep_ && seen_++ % stride_ == 0) {
    if (t_.size() == kMaxSeriesSamples) thin_series();
    if ((seen_ - 1) % stride_ == 0) {
      t_.push_back(t);
      y_.push_back(y_clean);
      u_.push_back(applied);
    }
  }
}

// Keeps the even-numbered kept samples (samples 0, 2*stride, 4*stride, ... of the arm) and
// doubles the stride, so the series stays a uniform subsample of the arm.
void ArmRecorder::thin_series() {
  std::size_t j = 0;
  for (std::size_t i = 0; i < t_.size(); i += 2, ++j) {
    t_[j] = t_[i];
    y_[j] = std::move(y_[i]);
    u_[j] = std::move(u_[i]);
  }
  t_.resize(j);
  y_.resize(j);
  u_.resize(j);
  stride_ *= 2;
}

ArmMetrics ArmRecorder::metrics() const {
  ArmMetrics m = m_;
  m.sigma_final = count_ > 0 ? std::sqrt(sum_sq_ / static_cast<double>(count_)) : 0.0;
  return m;
}

}  // namespace cdlab::experiment
