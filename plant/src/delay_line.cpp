#include "cdlab/plant/delay_line.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cdlab::plant {

DelayLine::DelayLine(int n, double theta, double ts) : theta_(theta) {
  if (n < 1) throw std::invalid_argument("DelayLine: n must be >= 1, got " + std::to_string(n));
  if (!(theta >= 0.0) || !std::isfinite(theta)) {
    throw std::invalid_argument("DelayLine: theta must be finite and >= 0, got " +
                                std::to_string(theta));
  }
  if (!(ts > 0.0) || !std::isfinite(ts)) {
    throw std::invalid_argument("DelayLine: ts must be finite and > 0, got " + std::to_string(ts));
  }
  const double ratio = std::ceil(theta / ts);
  if (ratio > 1e7) {
    throw std::invalid_argument("DelayLine: theta/ts too large (" + std::to_string(ratio) + ")");
  }
  const int cap = static_cast<int>(ratio) + 2;
  buffer_ = Eigen::MatrixXd::Zero(n, cap);
  starts_ = Eigen::VectorXd::Zero(cap);
  reset();
}

void DelayLine::reset() {
  buffer_.col(0).setZero();
  starts_(0) = -std::numeric_limits<double>::infinity();
  newest_ = 0;
  count_ = 1;
}

void DelayLine::reset(const Eigen::Ref<const Eigen::VectorXd>& u_initial) {
  if (u_initial.size() != buffer_.rows()) {
    throw std::invalid_argument("DelayLine::reset: input length " +
                                std::to_string(u_initial.size()) + ", expected " +
                                std::to_string(buffer_.rows()));
  }
  reset();
  buffer_.col(0) = u_initial;
}

int DelayLine::slot(int age) const {
  const int cap = capacity();
  return ((newest_ - age) % cap + cap) % cap;
}

void DelayLine::push(double t_start, const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (u.size() != buffer_.rows()) {
    throw std::invalid_argument("DelayLine::push: input length " + std::to_string(u.size()) +
                                ", expected " + std::to_string(buffer_.rows()));
  }
  if (!(t_start > starts_(newest_))) {
    throw std::invalid_argument("DelayLine::push: start time " + std::to_string(t_start) +
                                " does not follow the previous start " +
                                std::to_string(starts_(newest_)));
  }
  newest_ = (newest_ + 1) % capacity();
  buffer_.col(newest_) = u;
  starts_(newest_) = t_start;
  if (count_ < capacity()) ++count_;
}

Eigen::Map<const Eigen::VectorXd> DelayLine::delayed_at(double t) const {
  for (int age = 0; age < count_; ++age) {
    const int s = slot(age);
    if (starts_(s) + theta_ <= t) return {buffer_.col(s).data(), buffer_.rows()};
  }
  throw std::logic_error("DelayLine::delayed_at: the input active at t - theta = " +
                         std::to_string(t - theta_) + " is no longer stored");
}

double DelayLine::next_breakpoint_after(double t) const {
  double best = std::numeric_limits<double>::infinity();
  for (int age = 0; age < count_; ++age) {
    const double b = starts_(slot(age)) + theta_;
    if (b > t) {
      best = b;  // entries are visited newest first, so breakpoints decrease
    } else {
      break;
    }
  }
  return best;
}

}  // namespace cdlab::plant
