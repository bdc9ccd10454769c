#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "alloc_counter.hpp"
#include "cdlab/experiment/metrics.hpp"

namespace cdlab::experiment {
namespace {

SettleRule rule(long long min, long long max, long long window, double tolerance, double ts = 0.1) {
  SettleRule r;
  r.min_samples = min;
  r.max_samples = max;
  r.window_samples = window;
  r.tolerance = tolerance;
  r.sample_time = ts;
  return r;
}

ArmRecorder recorder(const SettleRule& r, bool keep = false) {
  return ArmRecorder("arm", "ctl", core::ConstraintSet::cs1(true), Eigen::VectorXd::Zero(2), r,
                     keep);
}

/// Feeds sample k with the two-lane profile (v_k, -v_k), whose sigma is |v_k|, until the
/// recorder is done or the values run out; returns the samples fed.
long feed(ArmRecorder& rec, const std::vector<double>& v) {
  Eigen::VectorXd y(2), u = Eigen::VectorXd::Zero(2);
  long k = 0;
  for (; k < static_cast<long>(v.size()) && !rec.done(); ++k) {
    y << v[static_cast<std::size_t>(k)], -v[static_cast<std::size_t>(k)];
    rec.add(k, 0.1 * static_cast<double>(k), y, u, u);
  }
  return k;
}

/// `per_window[j]` for the W samples of window j (windows from sample 0).
std::vector<double> windows(const std::vector<double>& per_window, long long w) {
  std::vector<double> v;
  for (const double x : per_window)
    for (long long i = 0; i < w; ++i) v.push_back(x);
  return v;
}

// A long arm keeps a bounded, uniform subsample of its series, while the metrics still see
// every sample: with a fixed clock (min = max) sigma_final over the last window equals the
// closed form of the ramp.
TEST(ArmRecorder, LongArmKeepsBoundedUniformSeriesAndExactMetrics) {
  const long samples = 5 * static_cast<long>(ArmRecorder::kMaxSeriesSamples) + 123;
  const double dt = 0.1;
  const long window = 10;  // the last 10 samples, k = samples - 10 .. samples - 1
  ArmRecorder rec("arm", "ctl", core::ConstraintSet::cs1(true), Eigen::VectorXd::Zero(2),
                  rule(samples, samples, window, 0.02, dt), true);
  Eigen::VectorXd y(2), u = Eigen::VectorXd::Zero(2);
  double sum_sq = 0.0;
  long count = 0;
  for (long k = 0; k < samples; ++k) {
    ASSERT_FALSE(rec.done()) << k;
    y << static_cast<double>(k), -static_cast<double>(k);
    rec.add(k, static_cast<double>(k) * dt, y, u, u);
    if (k >= samples - window) {
      sum_sq += 2.0 * static_cast<double>(k) * static_cast<double>(k);
      count += 2;
    }
  }
  ASSERT_TRUE(rec.done());
  ASSERT_LE(rec.times().size(), ArmRecorder::kMaxSeriesSamples);
  ASSERT_GE(rec.times().size(), ArmRecorder::kMaxSeriesSamples / 2);
  const long stride = rec.series_stride();
  EXPECT_EQ(stride, 8);  // 5 * cap samples: the cap halves three times (2, 4, 8)
  for (std::size_t i = 0; i < rec.times().size(); ++i) {
    const double k = static_cast<double>(i) * static_cast<double>(stride);
    ASSERT_NEAR(rec.times()[i], k * dt, 1e-9) << "kept sample " << i;
    ASSERT_DOUBLE_EQ(rec.outputs()[i](0), k);
  }
  const ArmMetrics m = rec.metrics();
  EXPECT_NEAR(m.sigma_final, std::sqrt(sum_sq / static_cast<double>(count)), 1e-9);
  EXPECT_DOUBLE_EQ(m.two_sigma_final, 2.0 * m.sigma_final);
  // The ramp's last two windows (centred on samples - 15 and samples - 5) differ by about
  // 10 / 82 000 = 1.2e-4 relative, inside the 2% tolerance: settled at the end.
  EXPECT_TRUE(m.settled);
  EXPECT_DOUBLE_EQ(m.sigma_window_min, static_cast<double>(samples - window));
  EXPECT_DOUBLE_EQ(m.sigma_window_max, static_cast<double>(samples - 1));
  EXPECT_NEAR(m.duration, static_cast<double>(samples) * dt, 1e-9);
  EXPECT_DOUBLE_EQ(rec.final_output()(0), static_cast<double>(samples - 1));
}

TEST(ArmRecorder, ShortArmKeepsEverySample) {
  ArmRecorder rec = recorder(rule(601, 601, 100, 0.02), true);
  Eigen::VectorXd y = Eigen::VectorXd::Ones(2);
  for (long k = 0; k < 601; ++k) rec.add(k, 0.1 * static_cast<double>(k), y, y, y);
  EXPECT_EQ(rec.times().size(), 601u);
  EXPECT_EQ(rec.series_stride(), 1);
}

// A flat profile: both windows have the same sigma, so the arm ends at its minimum.
TEST(ArmRecorder, FlatProfileSettlesAtTheMinimum) {
  ArmRecorder rec = recorder(rule(20, 100, 5, 0.02, 0.5));
  EXPECT_EQ(feed(rec, std::vector<double>(100, 3.0)), 20);
  EXPECT_TRUE(rec.done());
  const ArmMetrics m = rec.metrics();
  EXPECT_TRUE(m.settled);
  EXPECT_EQ(rec.samples(), 20);
  EXPECT_DOUBLE_EQ(m.duration, 10.0);  // 20 samples of 0.5
  EXPECT_DOUBLE_EQ(m.sigma_final, 3.0);
  EXPECT_DOUBLE_EQ(m.two_sigma_final, 6.0);
  EXPECT_DOUBLE_EQ(m.sigma_window_min, 3.0);
  EXPECT_DOUBLE_EQ(m.sigma_window_max, 3.0);
}

// Windows of W = 4 with sigmas 8, 4, 2, 1.5, 1.49, ...: checks at 8 (|4 - 8| = 4 > 0.16),
// 12 (|2 - 4| > 0.08), 16 (|1.5 - 2| = 0.5 > 0.04) fail; at 20 |1.49 - 1.5| = 0.01 <= 0.03.
TEST(ArmRecorder, SettlesAtTheFirstCheckWithinTolerance) {
  ArmRecorder rec = recorder(rule(8, 40, 4, 0.02));
  const auto v = windows({8, 4, 2, 1.5, 1.49, 1.0, 1.0, 1.0, 1.0, 1.0}, 4);
  EXPECT_EQ(feed(rec, v), 20);
  const ArmMetrics m = rec.metrics();
  EXPECT_TRUE(m.settled);
  EXPECT_EQ(rec.samples(), 20);
  EXPECT_NEAR(m.duration, 2.0, 1e-12);
  EXPECT_NEAR(m.sigma_final, 1.49, 1e-12);
  // Samples after the end never enter the metrics.
  Eigen::VectorXd big = Eigen::VectorXd::Constant(2, 1e6);
  rec.add(20, 2.0, big, big, big);
  EXPECT_EQ(rec.samples(), 20);
  EXPECT_EQ(rec.metrics().sigma_final, m.sigma_final);
  EXPECT_EQ(rec.metrics().max_abs_u, m.max_abs_u);
}

// |1.5 - 2| = 0.5 = 0.25 * 2 exactly (all in binary): the rule's <= counts it as settled;
// a tolerance one step below does not.
TEST(ArmRecorder, ToleranceBoundaryIsInclusive) {
  const auto v = windows({2, 1.5, 1.5, 1.5}, 4);
  ArmRecorder at = recorder(rule(8, 16, 4, 0.25));
  EXPECT_EQ(feed(at, v), 8);
  EXPECT_TRUE(at.settled());
  ArmRecorder below = recorder(rule(8, 16, 4, std::nextafter(0.25, 0.0)));
  EXPECT_EQ(feed(below, v), 12);  // at 12: 1.5 against 1.5
  EXPECT_TRUE(below.settled());
}

// Tolerance 0: settled only when the two windows' sigmas are exactly equal.
TEST(ArmRecorder, ZeroToleranceNeedsExactlyEqualWindows) {
  ArmRecorder equal = recorder(rule(8, 16, 4, 0.0));
  EXPECT_EQ(feed(equal, std::vector<double>(16, 0.7)), 8);
  EXPECT_TRUE(equal.settled());
  ArmRecorder zero = recorder(rule(8, 16, 4, 0.0));  // a profile at 0 is settled at 0
  EXPECT_EQ(feed(zero, std::vector<double>(16, 0.0)), 8);
  EXPECT_TRUE(zero.settled());
  ArmRecorder off = recorder(rule(8, 16, 4, 0.0));
  EXPECT_EQ(feed(off, windows({1.0, std::nextafter(1.0, 2.0), 1.0, std::nextafter(1.0, 2.0)}, 4)),
            16);
  EXPECT_FALSE(off.settled());
}

// Windows alternating 1, 2 never settle on the grid. max = 32 is on the grid: the last
// check compares [24, 28) = 1 with [28, 32) = 2: unsettled, sigma_final = 2.
TEST(ArmRecorder, OscillationRunsToTheMaximumUnsettled) {
  ArmRecorder rec = recorder(rule(8, 32, 4, 0.02));
  EXPECT_EQ(feed(rec, windows({1, 2, 1, 2, 1, 2, 1, 2, 1, 2}, 4)), 32);
  const ArmMetrics m = rec.metrics();
  EXPECT_FALSE(m.settled);
  EXPECT_TRUE(rec.done());
  EXPECT_DOUBLE_EQ(m.sigma_final, 2.0);
  EXPECT_NEAR(m.duration, 3.2, 1e-12);
}

// max = 30 is off the grid (8, 12, ..., 28): the final check at 30 compares [22, 26) (two
// samples of 2, two of 1) with [26, 30) (two of 1, two of 2): equal, so the arm ends settled,
// and its last window [26, 30) has sigma sqrt((1 + 1 + 4 + 4) / 4) and the range 1..2.
TEST(ArmRecorder, FinalCheckAtAnOffGridMaximum) {
  ArmRecorder rec = recorder(rule(8, 30, 4, 0.02));
  EXPECT_EQ(feed(rec, windows({1, 2, 1, 2, 1, 2, 1, 2, 1, 2}, 4)), 30);
  const ArmMetrics m = rec.metrics();
  EXPECT_TRUE(m.settled);
  EXPECT_DOUBLE_EQ(m.sigma_final, std::sqrt(2.5));
  EXPECT_DOUBLE_EQ(m.sigma_window_min, 1.0);
  EXPECT_DOUBLE_EQ(m.sigma_window_max, 2.0);
}

// min = 10, W = 4: checks at 10, 14, ...; the first compares [2, 6) with [6, 10), so the two
// large samples 0 and 1 are in neither window and the arm settles at 10.
TEST(ArmRecorder, GridStartsFromTheMinimumNotFromZero) {
  std::vector<double> v(40, 1.0);
  v[0] = v[1] = 5.0;
  ArmRecorder rec = recorder(rule(10, 40, 4, 0.0));
  EXPECT_EQ(feed(rec, v), 10);
  EXPECT_TRUE(rec.settled());
  EXPECT_DOUBLE_EQ(rec.metrics().sigma_final, 1.0);
}

// min = W: a check needs two whole windows, so the first one is at 2 W.
TEST(ArmRecorder, FirstCheckNeedsTwoWindows) {
  ArmRecorder rec = recorder(rule(4, 40, 4, 0.02));
  EXPECT_EQ(feed(rec, std::vector<double>(40, 1.0)), 8);
  EXPECT_TRUE(rec.settled());
  // A fixed clock shorter than two windows has nothing to compare: unsettled.
  ArmRecorder short_arm = recorder(rule(6, 6, 4, 0.02));
  EXPECT_EQ(feed(short_arm, std::vector<double>(40, 1.0)), 6);
  EXPECT_FALSE(short_arm.settled());
  EXPECT_DOUBLE_EQ(short_arm.metrics().sigma_final, 1.0);
}

// sigma_window_min/max are over per-sample sigmas, not the window's RMS.
TEST(ArmRecorder, WindowRangeIsPerSampleSigma) {
  ArmRecorder rec = recorder(rule(8, 8, 4, 0.02));
  EXPECT_EQ(feed(rec, {9, 9, 9, 9, 3, 1, 2, 4}), 8);
  const ArmMetrics m = rec.metrics();
  EXPECT_DOUBLE_EQ(m.sigma_window_min, 1.0);
  EXPECT_DOUBLE_EQ(m.sigma_window_max, 4.0);
  EXPECT_DOUBLE_EQ(m.sigma_final, std::sqrt((9.0 + 1.0 + 4.0 + 16.0) / 4.0));
  EXPECT_FALSE(m.settled);  // 9 against 2.74
}

TEST(ArmRecorder, RuleIsValidated) {
  EXPECT_THROW(recorder(rule(0, 10, 1, 0.0)), std::invalid_argument);
  EXPECT_THROW(recorder(rule(10, 9, 1, 0.0)), std::invalid_argument);
  EXPECT_THROW(recorder(rule(10, 20, 11, 0.0)), std::invalid_argument);
  EXPECT_THROW(recorder(rule(10, 20, 0, 0.0)), std::invalid_argument);
  EXPECT_THROW(recorder(rule(10, 20, 5, -0.1)), std::invalid_argument);
  EXPECT_THROW(recorder(rule(10, 20, 5, std::nan(""))), std::invalid_argument);
  EXPECT_THROW(recorder(rule(10, 20, 5, 0.1, 0.0)), std::invalid_argument);
}

// Without series keeping, add() allocates nothing once the first sample sized its buffers.
TEST(ArmRecorder, AddDoesNotAllocateWithoutSeries) {
  if (!test::allocation_counting_available()) GTEST_SKIP() << "allocation counter compiled out";
  ArmRecorder rec = recorder(rule(1000, 5000, 50, 0.0));
  Eigen::VectorXd y(2), u = Eigen::VectorXd::Zero(2);
  y << 1.0, 2.0;
  rec.add(0, 0.0, y, u, u);
  const long before = test::allocation_count();
  for (long k = 1; k < 4000; ++k) {
    y(0) = static_cast<double>(k);  // a ramp: never settles at tolerance 0
    rec.add(k, 0.1 * static_cast<double>(k), y, u, u);
  }
  EXPECT_EQ(test::allocation_count() - before, 0);
  EXPECT_FALSE(rec.done());
}

}  // namespace
}  // namespace cdlab::experiment

// The recorder's one-pass constraint check against core::check_constraints, the reference it
// replaces: the same bits for max |u| and max |bending|, the same verdict, on random profiles
// (seeded) near the limits, with NaNs, flat and periodic, down to the n = 1 and 2 edge cases.
TEST(ConstraintExtent, EqualsCoreCheckConstraints) {
  std::mt19937_64 rng(15);
  std::normal_distribution<double> normal(0.0, 0.6);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int unsatisfied = 0, satisfied = 0;
  for (bool periodic : {false, true}) {
    for (int n : {1, 2, 3, 4, 7, 45}) {
      cdlab::core::ConstraintSet cs = cdlab::core::ConstraintSet::cs1(periodic);
      for (int trial = 0; trial < 300; ++trial) {
        Eigen::VectorXd u(n);
        for (int i = 0; i < n; ++i) u(i) = normal(rng) * (trial % 3 == 0 ? 0.2 : 1.0);
        if (trial % 17 == 0) u(static_cast<int>(unit(rng) * n) % n) = std::nan("");
        for (double tol : {0.0, 1e-4}) {
          const auto ref = cdlab::core::check_constraints(u, cs, tol);
          const auto got = cdlab::experiment::constraint_extent(u, cs, tol);
          EXPECT_EQ(std::memcmp(&got.max_abs_u, &ref.max_abs_u, sizeof(double)), 0) << n;
          EXPECT_EQ(std::memcmp(&got.max_abs_bending, &ref.max_abs_bending, sizeof(double)), 0)
              << n;
          EXPECT_EQ(got.satisfied, ref.satisfied()) << n << " periodic " << periodic;
          (ref.satisfied() ? satisfied : unsatisfied) += 1;
        }
      }
    }
  }
  // Both verdicts were exercised.
  EXPECT_GT(satisfied, 100);
  EXPECT_GT(unsatisfied, 100);
}
