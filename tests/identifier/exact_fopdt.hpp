#pragma once
// Test-only exact plant: tau dx/dt = -x + G u(t - theta), y = x (+ noise by the caller), for
// a zero-order-held input. Between breakpoints t_j + theta the delayed input is constant, so
//     x(t + h) = G w + (x(t) - G w) exp(-h / tau)
// is exact; advance() splits each sample interval at those breakpoints (theta need not be a
// multiple of Ts). Kept here so identifier tests do not depend on the plant library.

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace cdlab::ident::test {

class ExactFopdt {
 public:
  ExactFopdt(Eigen::MatrixXd g, double tau, double theta, double ts)
      : g_(std::move(g)), tau_(tau), theta_(theta), ts_(ts), x_(Eigen::VectorXd::Zero(g_.rows())) {}

  const Eigen::VectorXd& x() const { return x_; }
  double time() const { return static_cast<double>(k_) * ts_; }
  std::int64_t k() const { return k_; }

  /// Holds u on [t_k, t_{k+1}) and integrates to t_{k+1}.
  void step(const Eigen::VectorXd& u) {
    gu_.push_back(g_ * u);
    const double a = static_cast<double>(k_) * ts_;
    const double b = static_cast<double>(k_ + 1) * ts_;
    std::vector<double> cuts{a};
    // Breakpoints j Ts + theta strictly inside (a, b).
    const auto j0 = static_cast<std::int64_t>(std::floor((a - theta_) / ts_));
    for (std::int64_t j = j0; j <= j0 + 2; ++j) {
      const double bp = static_cast<double>(j) * ts_ + theta_;
      if (bp > a && bp < b) cuts.push_back(bp);
    }
    cuts.push_back(b);
    for (std::size_t p = 0; p + 1 < cuts.size(); ++p) {
      const double mid = 0.5 * (cuts[p] + cuts[p + 1]);
      const double s = mid - theta_;
      Eigen::VectorXd w = Eigen::VectorXd::Zero(x_.size());
      if (s >= 0.0) w = gu_[static_cast<std::size_t>(std::floor(s / ts_))];
      x_ = w + (x_ - w) * std::exp(-(cuts[p + 1] - cuts[p]) / tau_);
    }
    ++k_;
  }

 private:
  Eigen::MatrixXd g_;
  double tau_, theta_, ts_;
  Eigen::VectorXd x_;
  std::int64_t k_ = 0;
  std::vector<Eigen::VectorXd> gu_;
};

}  // namespace cdlab::ident::test
