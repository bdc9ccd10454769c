#include <gtest/gtest.h>

#include <cmath>

#include "cdlab/experiment/metrics.hpp"

namespace cdlab::experiment {
namespace {

// A long arm keeps a bounded, uniform subsample of its series, while the metrics still see
// every sample: sigma_final over the last window equals the closed form of the ramp.
TEST(ArmRecorder, LongArmKeepsBoundedUniformSeriesAndExactMetrics) {
  const long samples = 5 * static_cast<long>(ArmRecorder::kMaxSeriesSamples) + 123;
  const double dt = 0.1;
  const double duration = static_cast<double>(samples) * dt;
  const double window = 10.0 * dt;  // the last 10 samples (t >= duration - window)
  ArmRecorder rec("arm", "ctl", core::ConstraintSet::cs1(true), Eigen::VectorXd::Zero(2),
                  duration, window, true);
  Eigen::VectorXd y(2), u = Eigen::VectorXd::Zero(2);
  double sum_sq = 0.0;
  long count = 0;
  for (long k = 0; k <= samples; ++k) {
    const double t = static_cast<double>(k) * dt;
    y << static_cast<double>(k), -static_cast<double>(k);
    rec.add(k, t, y, u, u);
    if (t >= duration - window - 1e-9) {
      sum_sq += 2.0 * static_cast<double>(k) * static_cast<double>(k);
      count += 2;
    }
  }
  ASSERT_LE(rec.times().size(), ArmRecorder::kMaxSeriesSamples);
  ASSERT_GE(rec.times().size(), ArmRecorder::kMaxSeriesSamples / 2);
  const long stride = rec.series_stride();
  EXPECT_EQ(stride, 8);  // 5 * cap samples: the cap halves three times (2, 4, 8)
  for (std::size_t i = 0; i < rec.times().size(); ++i) {
    const double k = static_cast<double>(i) * static_cast<double>(stride);
    ASSERT_NEAR(rec.times()[i], k * dt, 1e-9) << "kept sample " << i;
    ASSERT_DOUBLE_EQ(rec.outputs()[i](0), k);
  }
  EXPECT_NEAR(rec.metrics().sigma_final, std::sqrt(sum_sq / static_cast<double>(count)), 1e-9);
  EXPECT_DOUBLE_EQ(rec.final_output()(0), static_cast<double>(samples));
}

TEST(ArmRecorder, ShortArmKeepsEverySample) {
  ArmRecorder rec("arm", "ctl", core::ConstraintSet::cs1(true), Eigen::VectorXd::Zero(2), 60.0,
                  10.0, true);
  Eigen::VectorXd y = Eigen::VectorXd::Ones(2);
  for (long k = 0; k < 601; ++k) rec.add(k, 0.1 * static_cast<double>(k), y, y, y);
  EXPECT_EQ(rec.times().size(), 601u);
  EXPECT_EQ(rec.series_stride(), 1);
}

}  // namespace
}  // namespace cdlab::experiment
