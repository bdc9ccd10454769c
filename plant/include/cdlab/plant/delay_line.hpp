#pragma once
// Transport delay of a zero-order-held input (docs/DESIGN.md §3).
//
// The applied input is piecewise constant: u(t) = u_j for t_j <= t < t_{j+1}, where t_j is the
// time input j started to be applied. Delayed by theta, it is again piecewise constant,
//
//     u(t - theta) = u_j   for  t_j + theta <= t < t_{j+1} + theta,
//
// with breakpoints t_j + theta. Integrating segment by segment between consecutive breakpoints
// makes the response exact for any theta >= 0, whether or not it is a multiple of Ts.
//
// Before the first pushed input the history is a constant initial input (default zero), as
// if applied since t = -infinity.
//
// Storage is a ring of capacity ceil(theta/Ts) + 2 columns, fixed at construction: with inputs
// pushed every Ts, an interval [t_k, t_k + Ts] of the delayed input needs the entries started in
// [t_k - theta - Ts, t_k], at most ceil(theta/Ts) + 1 of them; one spare absorbs rounding.
// Pushing overwrites the oldest entry and never allocates.

#include <Eigen/Dense>
#include <limits>

namespace cdlab::plant {

class DelayLine {
 public:
  /// n >= 1 inputs, delay theta >= 0, nominal push interval ts > 0 (sizes the ring).
  DelayLine(int n, double theta, double ts);

  int size() const { return static_cast<int>(buffer_.rows()); }
  int capacity() const { return static_cast<int>(buffer_.cols()); }
  double theta() const { return theta_; }

  /// Empties the history; the delayed input is u_initial for every t until the first
  /// breakpoint. Allocation-free.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& u_initial);
  void reset();  ///< reset to a zero initial input

  /// Records that u starts to be applied at t_start. t_start must exceed the previous start
  /// (std::invalid_argument otherwise); u must have length size(). Allocation-free.
  void push(double t_start, const Eigen::Ref<const Eigen::VectorXd>& u);

  /// u(t - theta): the newest entry whose breakpoint t_j + theta <= t. Throws std::logic_error
  /// if that entry has already been overwritten (t too far in the past for the capacity).
  Eigen::Map<const Eigen::VectorXd> delayed_at(double t) const;

  /// Smallest breakpoint t_j + theta strictly greater than t, or +infinity if none.
  double next_breakpoint_after(double t) const;

 private:
  int slot(int age) const;  ///< ring index of the entry `age` pushes old (0 = newest)

  Eigen::MatrixXd buffer_;  // n x capacity, one input per column
  Eigen::VectorXd starts_;  // start time of each slot
  double theta_;
  int newest_ = 0;  // ring index of the newest entry
  int count_ = 0;   // valid entries (the initial input is one)
};

}  // namespace cdlab::plant
