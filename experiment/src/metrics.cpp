#include "cdlab/experiment/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cdlab::experiment {

ConstraintExtent constraint_extent(const Eigen::VectorXd& u, const core::ConstraintSet& cs,
                                   double tolerance) {
  ConstraintExtent out;
  const int n = static_cast<int>(u.size());
  for (int i = 0; i < n; ++i) {
    const double excess = std::max({0.0, u(i) - cs.u_max, cs.u_min - u(i)});
    out.max_abs_u = std::max(out.max_abs_u, std::abs(u(i)));
    if (excess > tolerance || std::isnan(u(i))) out.satisfied = false;
  }
  const int rows = core::bending_row_count(n, cs.periodic);
  // Row r is centred on actuator r (periodic) or r + 1 (flat: interior actuators only), with
  // the moment u(left) - 2 u(i) + u(right) as core::bending_moment forms it.
  const int first = cs.periodic ? 0 : 1;
  for (int r = 0; r < rows; ++r) {
    const int i = first + r;
    const int left = i == 0 ? n - 1 : i - 1;
    const int right = i == n - 1 ? 0 : i + 1;
    const double b = std::abs(u(left) - 2.0 * u(i) + u(right));
    const double excess = std::max(0.0, b - cs.bend_limit);
    out.max_abs_bending = std::max(out.max_abs_bending, b);
    if (excess > tolerance || std::isnan(b)) out.satisfied = false;
  }
  return out;
}

double profile_sigma(const Eigen::VectorXd& y) {
  return y.size() == 0 ? 0.0 : std::sqrt(y.squaredNorm() / static_cast<double>(y.size()));
}

void SettleRule::validate() const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("SettleRule: " + what);
  };
  if (min_samples < 1) fail("min_samples must be >= 1, got " + std::to_string(min_samples));
  if (max_samples < min_samples)
    fail("max_samples must be >= min_samples (" + std::to_string(min_samples) + "), got " +
         std::to_string(max_samples));
  if (window_samples < 1 || window_samples > min_samples)
    fail("window_samples must be in 1..min_samples (" + std::to_string(min_samples) + "), got " +
         std::to_string(window_samples));
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
    fail("tolerance must be finite and >= 0, got " + std::to_string(tolerance));
  if (!(sample_time > 0.0) || !std::isfinite(sample_time))
    fail("sample_time must be finite and > 0, got " + std::to_string(sample_time));
}

SettleRule settle_rule(const config::Scenario& s) {
  SettleRule r;
  r.min_samples = config::min_arm_samples(s);
  r.max_samples = config::arm_samples(s);
  r.window_samples = config::settle_window_samples(s);
  r.tolerance = s.run.settle_tolerance;
  r.sample_time = s.plant.sample_time;
  return r;
}

void ArmRecorder::Window::add(double sq, long long n, double sigma) {
  sum_sq += sq;
  values += n;
  sigma_min = samples == 0 ? sigma : std::min(sigma_min, sigma);
  sigma_max = samples == 0 ? sigma : std::max(sigma_max, sigma);
  ++samples;
}

double ArmRecorder::Window::sigma() const {
  return values > 0 ? std::sqrt(sum_sq / static_cast<double>(values)) : 0.0;
}

ArmRecorder::ArmRecorder(std::string name, std::string controller, core::ConstraintSet cs,
                         Eigen::VectorXd disturbance, const SettleRule& rule, bool keep_series)
    : cs_(std::move(cs)), d_(std::move(disturbance)), rule_(rule), keep_(keep_series) {
  rule_.validate();
  m_.name = std::move(name);
  m_.controller = std::move(controller);
  m_.constraint_set = cs_.name;
  m_.sigma_initial = profile_sigma(d_);
}

bool ArmRecorder::steady(const Window& before, const Window& last) const {
  const double prev = before.sigma();
  return std::abs(last.sigma() - prev) <= rule_.tolerance * prev;
}

void ArmRecorder::add(long k, double t, const Eigen::VectorXd& y_clean,
                      const Eigen::VectorXd& command, const Eigen::VectorXd& applied,
                      bool commanded) {
  (void)k;
  if (done()) return;
  commanded_ += commanded ? 1 : 0;
  const double sq = y_clean.squaredNorm();
  const auto n = static_cast<long long>(y_clean.size());
  const double sigma = n > 0 ? std::sqrt(sq / static_cast<double>(n)) : 0.0;
  ++count_;  // sample k is the count_-th
  const long long w = rule_.window_samples;
  // Grid windows end at min_samples + j W, i.e. at counts = min_samples (mod W); the samples
  // before the first such window's start belong to none.
  const long long offset = rule_.min_samples % w;
  if (count_ > offset) {
    filling_.add(sq, n, sigma);
    if ((count_ - offset) % w == 0) {
      grid_before_ = grid_last_;
      grid_last_ = filling_;
      filling_ = Window{};
      ++grid_complete_;
      if (count_ >= rule_.min_samples && count_ < rule_.max_samples && grid_complete_ >= 2 &&
          steady(grid_before_, grid_last_))
        settled_ = true;
    }
  }
  const long long to_end = rule_.max_samples - count_;  // samples after this one, at most
  if (to_end < w)
    tail_last_.add(sq, n, sigma);
  else if (to_end < 2 * w)
    tail_before_.add(sq, n, sigma);
  if (count_ == rule_.max_samples && rule_.max_samples >= 2 * w)
    settled_ = steady(tail_before_, tail_last_);

  const ConstraintExtent check = constraint_extent(applied, cs_);
  m_.max_abs_u = std::max(m_.max_abs_u, check.max_abs_u);
  m_.max_bending = std::max(m_.max_bending, check.max_abs_bending);
  if (command.size() == applied.size() && !constraint_extent(command, cs_, 1e-4).satisfied)
    ++m_.constraint_violations;
  last_y_ = y_clean;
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
  // The window before the end: the grid window the arm settled on, the tail when it ran to
  // its maximum; an arm cut short (an error) reports its last complete grid window.
  const Window& last = count_ >= rule_.max_samples ? tail_last_
                       : grid_complete_ > 0        ? grid_last_
                                                   : filling_;
  m.sigma_final = last.sigma();
  m.sigma_window_min = last.sigma_min;
  m.sigma_window_max = last.sigma_max;
  m.two_sigma_initial = 2.0 * m.sigma_initial;
  m.two_sigma_final = 2.0 * m.sigma_final;
  m.settled = settled_;
  m.duration = static_cast<double>(count_) * rule_.sample_time;
  m.samples = count_;
  m.commanded = commanded_;
  return m;
}

}  // namespace cdlab::experiment
