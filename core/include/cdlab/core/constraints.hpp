#pragma once
// Actuator constraints of sheet and film processes (paper Eq. 15):
//     u_min <= u_i <= u_max                               (min-max)
//     |u_{i-1} - 2 u_i + u_{i+1}| <= bend_limit           (second-order bending moment)
// On a circular die (periodic) the neighbours wrap around: n bending rows. On a flat web the
// edge actuators have one neighbour; the bending rows are the n-2 interior ones (one-sided at
// the edges: no row pretends a missing neighbour exists).

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <string>

namespace cdlab::core {

struct ConstraintSet {
  std::string name = "CS-1";
  double u_min = -1.0;      ///< lower actuator limit (actuator units)
  double u_max = 1.0;       ///< upper actuator limit
  double bend_limit = 2.0;  ///< l_b, bound on |u_{i-1} - 2u_i + u_{i+1}|
  bool periodic = true;     ///< circular die (true) or flat web (false)

  /// Throws std::invalid_argument naming the field when u_min > u_max, a limit is not finite or
  /// larger in magnitude than kMaxLimit, or bend_limit < 0.
  void validate() const;
  /// Largest |limit| accepted: far beyond any actuator, and far enough below the overflow of a
  /// double that bending moments and projections of values inside the box stay finite.
  static constexpr double kMaxLimit = 1e100;
  static ConstraintSet cs1(bool periodic = true);  ///< -1 <= u <= 1, l_b = 2
  static ConstraintSet cs2(bool periodic = true);  ///< -10 <= u <= 10, l_b = 10
};

/// Number of bending rows for n actuators (n periodic, n-2 flat; 0 when n < 3).
int bending_row_count(int n, bool periodic);

/// Bending moment of row r: u_{i-1} - 2 u_i + u_{i+1} centred on actuator i(r).
double bending_moment(const Eigen::VectorXd& u, int row, bool periodic);

struct ConstraintCheck {
  double worst_minmax = 0.0;   ///< largest amount by which any u_i leaves [u_min, u_max], >= 0
  double worst_bending = 0.0;  ///< largest amount by which any |bending| exceeds l_b, >= 0
  double max_abs_u = 0.0;
  double max_abs_bending = 0.0;
  int minmax_violations = 0;  ///< rows violated by more than the tolerance
  int bending_violations = 0;
  bool satisfied() const { return minmax_violations == 0 && bending_violations == 0; }
};
ConstraintCheck check_constraints(const Eigen::VectorXd& u, const ConstraintSet& cs,
                                  double tolerance = 1e-9);

/// Row form A u <= b of every constraint: 2n min-max rows (u_i <= u_max, then -u_i <= -u_min,
/// in actuator order), then 2 * bending_row_count rows (+bending <= l_b, -bending <= l_b).
/// Block order: row i is u_i <= u_max, row n+i is -u_i <= -u_min; with nb bending rows, row
/// 2n+r is +bending_r <= l_b and row 2n+nb+r is -bending_r <= l_b (r as in bending_moment).
struct ConstraintRows {
  Eigen::SparseMatrix<double, Eigen::RowMajor> a;
  Eigen::VectorXd b;
};
ConstraintRows constraint_rows(int n, const ConstraintSet& cs);

}  // namespace cdlab::core
