#include "cdlab/identifier/bump_test_runner.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace cdlab::ident {

const char* to_string(BumpPhase phase) {
  switch (phase) {
    case BumpPhase::bumping:
      return "bumping";
    case BumpPhase::returning:
      return "returning";
    case BumpPhase::done:
      return "done";
  }
  return "unknown";
}

BumpTestRunner::BumpTestRunner(BumpPlan plan) : plan_(std::move(plan)) {
  plan_.validate();
  wait_ = plan_.wait_samples();
  command_ = Eigen::VectorXd::Zero(plan_.n);
  zero_ = Eigen::VectorXd::Zero(plan_.n);
  data_.scans.resize(static_cast<std::size_t>(plan_.tests * plan_.scans));
  data_.responses.resize(static_cast<std::size_t>(plan_.tests));
  for (int s = 0; s < plan_.tests; ++s) {
    StepResponse& r = data_.responses[static_cast<std::size_t>(s)];
    r.test = s;
    r.u = plan_.input(s);
    r.time = Eigen::VectorXd::LinSpaced(wait_ + 1, 0.0, wait_ * plan_.sample_time);
    r.y = Eigen::MatrixXd::Zero(wait_ + 1, plan_.n);
    for (int q = 0; q < plan_.scans; ++q) {
      SteadyStateScan& sc = data_.scans[static_cast<std::size_t>(s * plan_.scans + q)];
      sc.test = s;
      sc.u = r.u;
      sc.y = Eigen::VectorXd::Zero(plan_.n);
    }
  }
  reset();
}

void BumpTestRunner::reset() {
  phase_ = BumpPhase::bumping;
  test_ = 0;
  j_ = 0;
  started_ = false;
  last_k_ = 0;
  scans_recorded_ = 0;
  command_.setZero();
}

std::int64_t BumpTestRunner::samples_to_done() const {
  return static_cast<std::int64_t>(2 * plan_.tests - 1) * wait_ + 1;
}

const Eigen::VectorXd& BumpTestRunner::on_sample(std::int64_t k, double t_k,
                                                 const Eigen::VectorXd& y_k) {
  if (y_k.size() != plan_.n) {
    throw std::invalid_argument("BumpTestRunner: profile has " + std::to_string(y_k.size()) +
                                " points, the plan has n = " + std::to_string(plan_.n));
  }
  if (!y_k.allFinite()) {
    throw std::invalid_argument("BumpTestRunner: profile at k = " + std::to_string(k) +
                                " has a non-finite entry");
  }
  if (started_ && k != last_k_ + 1) {
    throw std::invalid_argument("BumpTestRunner: sample k = " + std::to_string(k) +
                                " does not follow k = " + std::to_string(last_k_));
  }
  const bool first = !started_;
  started_ = true;
  last_k_ = k;

  if (phase_ == BumpPhase::done) return zero_;

  if (phase_ == BumpPhase::returning) {
    ++j_;
    if (j_ < wait_) return zero_;
    // The W-th sample at zero starts the next test.
    phase_ = BumpPhase::bumping;
    ++test_;
    j_ = 0;
  } else if (!first) {
    ++j_;
  }

  StepResponse& r = data_.responses[static_cast<std::size_t>(test_)];
  if (j_ == 0) r.t_step = t_k;
  r.y.row(j_) = y_k.transpose();
  if (j_ > wait_ - plan_.scans) {
    SteadyStateScan& sc = data_.scans[static_cast<std::size_t>(scans_recorded_)];
    sc.k = k;
    sc.y = y_k;
    ++scans_recorded_;
  }
  if (j_ < wait_) {
    command_ = r.u;
    return command_;
  }
  // End of the wait: scans taken, back to zero.
  r.t_return = t_k;
  command_.setZero();
  if (test_ + 1 == plan_.tests) {
    phase_ = BumpPhase::done;
  } else {
    phase_ = BumpPhase::returning;
    j_ = 0;
  }
  return command_;
}

BumpData BumpTestRunner::data() const {
  BumpData out;
  out.scans.assign(data_.scans.begin(), data_.scans.begin() + scans_recorded_);
  const int complete = done() ? plan_.tests : test_;
  out.responses.assign(data_.responses.begin(), data_.responses.begin() + complete);
  return out;
}

}  // namespace cdlab::ident
