// Quantiles against tabulated values; FOPDT against its closed form; logspace grids.
#include <gtest/gtest.h>

#include <cmath>

#include "cdlab/core/fopdt.hpp"
#include "cdlab/core/statistics.hpp"

namespace cdlab::core {
namespace {

TEST(CoreStatistics, TabulatedQuantiles) {
  EXPECT_NEAR(normal_quantile(0.975), 1.959964, 1e-6);
  EXPECT_NEAR(normal_quantile(0.025), -1.959964, 1e-6);
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(student_t_quantile(0.975, 4), 2.776445, 1e-6);
  EXPECT_NEAR(student_t_quantile(0.975, 1e6), 1.959964, 1e-5);  // tends to the normal
  EXPECT_THROW(normal_quantile(0.0), std::invalid_argument);
  EXPECT_THROW(normal_quantile(1.0), std::invalid_argument);
  EXPECT_THROW(student_t_quantile(0.9, 0.0), std::invalid_argument);
}

TEST(CoreFopdt, ClosedForm) {
  EXPECT_NEAR(std::abs(fopdt_response(0.0, 1.0, 1.0) - 1.0), 0.0, 1e-15);
  for (double w : {0.01, 0.3, 1.0, 7.0}) {
    const double tau = 2.0, theta = 0.5;
    const std::complex<double> g = fopdt_response(w, tau, theta);
    EXPECT_NEAR(std::abs(g), 1.0 / std::sqrt(1.0 + w * w * tau * tau), 1e-14);
    const std::complex<double> expected =
        std::polar(1.0 / std::sqrt(1.0 + w * w * tau * tau), -w * theta - std::atan(w * tau));
    EXPECT_NEAR(std::abs(g - expected), 0.0, 1e-14);
  }
}

TEST(CoreFopdt, Logspace) {
  const std::vector<double> w = logspace(-2.0, 2.0, 5);
  ASSERT_EQ(w.size(), 5u);
  const double expected[] = {0.01, 0.1, 1.0, 10.0, 100.0};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(w[static_cast<size_t>(i)] / expected[i], 1.0, 1e-14);
  EXPECT_THROW(logspace(0.0, 1.0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace cdlab::core
