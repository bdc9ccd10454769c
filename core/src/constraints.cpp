#include "cdlab/core/constraints.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "cdlab/core/text_format.hpp"

namespace cdlab::core {

void ConstraintSet::validate() const {
  if (std::isnan(u_min)) throw std::invalid_argument("constraints." + name + ".u_min is NaN");
  if (std::isnan(u_max)) throw std::invalid_argument("constraints." + name + ".u_max is NaN");
  if (std::isnan(bend_limit)) {
    throw std::invalid_argument("constraints." + name + ".bend_limit is NaN");
  }
  // Limits near the overflow threshold made the limiter's bending moments infinite and its
  // applied input NaN (found by fuzz_command).
  for (const auto& [field, value] : {std::pair{"u_min", u_min}, std::pair{"u_max", u_max},
                                     std::pair{"bend_limit", bend_limit}}) {
    if (!(std::abs(value) <= kMaxLimit)) {
      std::ostringstream os;  // %g-style: to_string would print 1e300 with 300 digits
      os << "constraints." << name << "." << field << " = " << value
         << " must be finite and within +-" << kMaxLimit;
      throw std::invalid_argument(os.str());
    }
  }
  if (u_min > u_max) {
    throw std::invalid_argument("constraints." + name + ".u_min = " + format_number(u_min) +
                                " exceeds u_max = " + format_number(u_max));
  }
  if (bend_limit < 0.0) {
    throw std::invalid_argument("constraints." + name +
                                ".bend_limit = " + format_number(bend_limit) + " < 0");
  }
}

ConstraintSet ConstraintSet::cs1(bool periodic) {
  ConstraintSet cs;
  cs.name = "CS-1";
  cs.u_min = -1.0;
  cs.u_max = 1.0;
  cs.bend_limit = 2.0;
  cs.periodic = periodic;
  return cs;
}

ConstraintSet ConstraintSet::cs2(bool periodic) {
  ConstraintSet cs;
  cs.name = "CS-2";
  cs.u_min = -10.0;
  cs.u_max = 10.0;
  cs.bend_limit = 10.0;
  cs.periodic = periodic;
  return cs;
}

int bending_row_count(int n, bool periodic) {
  if (n < 3) return 0;
  return periodic ? n : n - 2;
}

// Row r is centred on actuator i = r (periodic) or i = r + 1 (flat, interior actuators only).
double bending_moment(const Eigen::VectorXd& u, int row, bool periodic) {
  const int n = static_cast<int>(u.size());
  const int rows = bending_row_count(n, periodic);
  if (row < 0 || row >= rows) {
    throw std::invalid_argument("bending_moment: row = " + std::to_string(row) + " outside 0.." +
                                std::to_string(rows - 1) + " for n = " + std::to_string(n));
  }
  const int i = periodic ? row : row + 1;
  const int left = (i - 1 + n) % n;
  const int right = (i + 1) % n;
  return u(left) - 2.0 * u(i) + u(right);
}

ConstraintCheck check_constraints(const Eigen::VectorXd& u, const ConstraintSet& cs,
                                  double tolerance) {
  ConstraintCheck out;
  const int n = static_cast<int>(u.size());
  for (int i = 0; i < n; ++i) {
    const double excess = std::max({0.0, u(i) - cs.u_max, cs.u_min - u(i)});
    out.worst_minmax = std::max(out.worst_minmax, excess);
    out.max_abs_u = std::max(out.max_abs_u, std::abs(u(i)));
    if (excess > tolerance || std::isnan(u(i))) ++out.minmax_violations;
  }
  const int rows = bending_row_count(n, cs.periodic);
  for (int r = 0; r < rows; ++r) {
    const double b = std::abs(bending_moment(u, r, cs.periodic));
    const double excess = std::max(0.0, b - cs.bend_limit);
    out.worst_bending = std::max(out.worst_bending, excess);
    out.max_abs_bending = std::max(out.max_abs_bending, b);
    if (excess > tolerance || std::isnan(b)) ++out.bending_violations;
  }
  return out;
}

ConstraintRows constraint_rows(int n, const ConstraintSet& cs) {
  if (n < 1) throw std::invalid_argument("constraint_rows: n = " + std::to_string(n) + " < 1");
  cs.validate();
  const int nb = bending_row_count(n, cs.periodic);
  const int total = 2 * n + 2 * nb;
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<size_t>(2 * n + 6 * nb));
  ConstraintRows out;
  out.b.resize(total);
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, 1.0);
    out.b(i) = cs.u_max;
    t.emplace_back(n + i, i, -1.0);
    out.b(n + i) = -cs.u_min;
  }
  for (int r = 0; r < nb; ++r) {
    const int i = cs.periodic ? r : r + 1;
    const int left = (i - 1 + n) % n;
    const int right = (i + 1) % n;
    const int up = 2 * n + r;
    const int down = 2 * n + nb + r;
    for (const auto& [row, sign] : {std::pair{up, 1.0}, std::pair{down, -1.0}}) {
      t.emplace_back(row, left, sign);
      t.emplace_back(row, i, -2.0 * sign);
      t.emplace_back(row, right, sign);
      out.b(row) = cs.bend_limit;
    }
  }
  out.a.resize(total, n);
  out.a.setFromTriplets(t.begin(), t.end());
  out.a.makeCompressed();
  return out;
}

}  // namespace cdlab::core
