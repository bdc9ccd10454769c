// Constraints (paper Eq. 15) on hand-computed vectors, periodic and flat, and the row form.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "cdlab/core/constraints.hpp"

namespace cdlab::core {
namespace {

Eigen::VectorXd hand_vector() {
  Eigen::VectorXd u(5);
  u << 1.5, 0.0, -0.5, 0.2, -1.2;
  return u;
}

TEST(CoreConstraints, PeriodicHandComputed) {
  // Bending rows centred on i = 0..4 with wrap-around:
  //  -1.2 - 3.0 + 0 = -4.2 | 1.5 - 0 - 0.5 = 1.0 | 0 + 1.0 + 0.2 = 1.2
  //  -0.5 - 0.4 - 1.2 = -2.1 | 0.2 + 2.4 + 1.5 = 4.1
  const Eigen::VectorXd u = hand_vector();
  ASSERT_EQ(bending_row_count(5, true), 5);
  const double expected[] = {-4.2, 1.0, 1.2, -2.1, 4.1};
  for (int r = 0; r < 5; ++r) EXPECT_NEAR(bending_moment(u, r, true), expected[r], 1e-14);
  const ConstraintCheck c = check_constraints(u, ConstraintSet::cs1(true));
  EXPECT_NEAR(c.worst_minmax, 0.5, 1e-14);  // 1.5 above u_max = 1
  EXPECT_EQ(c.minmax_violations, 2);        // 1.5 and -1.2
  EXPECT_NEAR(c.max_abs_u, 1.5, 1e-14);
  EXPECT_NEAR(c.worst_bending, 2.2, 1e-14);
  EXPECT_NEAR(c.max_abs_bending, 4.2, 1e-14);
  EXPECT_EQ(c.bending_violations, 3);  // 4.2, 2.1, 4.1 exceed l_b = 2
  EXPECT_FALSE(c.satisfied());
  EXPECT_TRUE(check_constraints(u, ConstraintSet::cs2(true)).satisfied());
}

TEST(CoreConstraints, FlatHandComputed) {
  const Eigen::VectorXd u = hand_vector();
  ASSERT_EQ(bending_row_count(5, false), 3);  // interior actuators 1, 2, 3 only
  EXPECT_NEAR(bending_moment(u, 0, false), 1.0, 1e-14);
  EXPECT_NEAR(bending_moment(u, 1, false), 1.2, 1e-14);
  EXPECT_NEAR(bending_moment(u, 2, false), -2.1, 1e-14);
  EXPECT_THROW(bending_moment(u, 3, false), std::invalid_argument);
  const ConstraintCheck c = check_constraints(u, ConstraintSet::cs1(false));
  EXPECT_NEAR(c.worst_bending, 0.1, 1e-14);
  EXPECT_NEAR(c.max_abs_bending, 2.1, 1e-14);
  EXPECT_EQ(c.bending_violations, 1);
  EXPECT_EQ(c.minmax_violations, 2);

  Eigen::VectorXd ok(4);
  ok << 1.0, -1.0, 1.0, -1.0;  // on the min-max limits; both bending rows are 4 > l_b = 2
  const ConstraintCheck d = check_constraints(ok, ConstraintSet::cs1(false));
  EXPECT_EQ(d.minmax_violations, 0);
  EXPECT_EQ(d.worst_minmax, 0.0);
  EXPECT_EQ(d.bending_violations, 2);
  EXPECT_NEAR(d.worst_bending, 2.0, 1e-14);
}

TEST(CoreConstraints, SmallNHasNoBendingRows) {
  EXPECT_EQ(bending_row_count(2, true), 0);
  EXPECT_EQ(bending_row_count(2, false), 0);
  EXPECT_EQ(bending_row_count(3, true), 3);
  EXPECT_EQ(bending_row_count(3, false), 1);
  const ConstraintRows rows = constraint_rows(2, ConstraintSet::cs1(true));
  EXPECT_EQ(rows.a.rows(), 4);
}

TEST(CoreConstraints, RowsAgreeWithCheck) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> uni(-2.0, 2.0);
  for (bool periodic : {true, false}) {
    for (int n : {3, 5, 6, 45}) {
      const ConstraintSet cs = ConstraintSet::cs1(periodic);
      const ConstraintRows rows = constraint_rows(n, cs);
      const int nb = bending_row_count(n, periodic);
      ASSERT_EQ(rows.a.rows(), 2 * n + 2 * nb);
      ASSERT_EQ(rows.a.cols(), n);
      ASSERT_EQ(rows.b.size(), 2 * n + 2 * nb);
      for (int trial = 0; trial < 20; ++trial) {
        Eigen::VectorXd u(n);
        for (int i = 0; i < n; ++i) u(i) = uni(rng);
        const Eigen::VectorXd slack = rows.a * u - rows.b;
        const ConstraintCheck c = check_constraints(u, cs);
        const Eigen::VectorXd mm = slack.head(2 * n).cwiseMax(0.0);
        const Eigen::VectorXd bd = slack.tail(2 * nb).cwiseMax(0.0);
        EXPECT_NEAR(mm.maxCoeff(), c.worst_minmax, 1e-14);
        EXPECT_EQ((mm.array() > 1e-9).count(), c.minmax_violations);
        if (nb > 0) {
          EXPECT_NEAR(bd.maxCoeff(), c.worst_bending, 1e-14);
          EXPECT_EQ((bd.array() > 1e-9).count(), c.bending_violations);
        }
        // Documented row order: u_i <= u_max at row i, -u_i <= -u_min at row n+i,
        // +bending_r at 2n+r, -bending_r at 2n+nb+r.
        for (int i = 0; i < n; ++i) {
          EXPECT_NEAR(slack(i), u(i) - cs.u_max, 1e-14);
          EXPECT_NEAR(slack(n + i), cs.u_min - u(i), 1e-14);
        }
        for (int r = 0; r < nb; ++r) {
          EXPECT_NEAR(slack(2 * n + r), bending_moment(u, r, periodic) - cs.bend_limit, 1e-13);
          EXPECT_NEAR(slack(2 * n + nb + r), -bending_moment(u, r, periodic) - cs.bend_limit,
                      1e-13);
        }
      }
    }
  }
  // The periodic row of actuator 0 reaches around to actuator n-1.
  const ConstraintRows rows = constraint_rows(5, ConstraintSet::cs1(true));
  EXPECT_EQ(rows.a.coeff(10, 4), 1.0);
  EXPECT_EQ(rows.a.coeff(10, 0), -2.0);
  EXPECT_EQ(rows.a.coeff(10, 1), 1.0);
  EXPECT_EQ(rows.a.row(10).nonZeros(), 3);
}

TEST(CoreConstraints, ValidateNamesTheField) {
  EXPECT_NO_THROW(ConstraintSet::cs1().validate());
  EXPECT_NO_THROW(ConstraintSet::cs2(false).validate());
  EXPECT_EQ(ConstraintSet::cs2().u_max, 10.0);
  EXPECT_EQ(ConstraintSet::cs2().bend_limit, 10.0);
  ConstraintSet cs;
  cs.u_min = 2.0;
  try {
    cs.validate();
    FAIL() << "u_min > u_max accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("u_min"), std::string::npos);
  }
  cs = ConstraintSet{};
  cs.bend_limit = -1.0;
  EXPECT_THROW(cs.validate(), std::invalid_argument);
  cs = ConstraintSet{};
  cs.u_max = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(cs.validate(), std::invalid_argument);
}

// Limits at the overflow threshold made the limiter apply NaN (fuzz_command); a non-finite or
// astronomically large limit is refused, naming the field, and kMaxLimit itself is accepted.
TEST(CoreConstraints, ValidateRefusesNonFiniteAndHugeLimits) {
  const double inf = std::numeric_limits<double>::infinity();
  const double big = std::numeric_limits<double>::max();
  struct Case {
    double u_min, u_max, bend_limit;
    const char* field;
  };
  for (const Case& c : {Case{-big, 1.0, 2.0, "u_min"}, Case{-1.0, big, 2.0, "u_max"},
                        Case{-1.0, 1.0, 1e101, "bend_limit"}, Case{-inf, 1.0, 2.0, "u_min"},
                        Case{-1.0, inf, 2.0, "u_max"}, Case{-1.0, 1.0, inf, "bend_limit"},
                        Case{inf, inf, 2.0, "u_min"}}) {
    ConstraintSet cs;
    cs.u_min = c.u_min;
    cs.u_max = c.u_max;
    cs.bend_limit = c.bend_limit;
    try {
      cs.validate();
      ADD_FAILURE() << "accepted u_min = " << c.u_min << ", u_max = " << c.u_max
                    << ", bend_limit = " << c.bend_limit;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("CS-1.") + c.field), std::string::npos)
          << e.what();
    }
  }
  ConstraintSet edge;
  edge.u_min = -ConstraintSet::kMaxLimit;
  edge.u_max = ConstraintSet::kMaxLimit;
  edge.bend_limit = ConstraintSet::kMaxLimit;
  EXPECT_NO_THROW(edge.validate());
}

}  // namespace
}  // namespace cdlab::core
