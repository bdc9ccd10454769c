// The per-sample path (apply + advance + measure) must not allocate once warmed up
// (docs/DESIGN.md §3). The shared counter (tests/support) replaces the C allocation functions, so
// it also sees allocations made inside SUNDIALS, which is C and calls malloc directly, and C++'s
// operator new, which goes through malloc.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iostream>

#include "alloc_counter.hpp"
#include "cdlab/plant/exact_discrete_plant.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "plant_test_util.hpp"

namespace cdlab::plant {
namespace {

template <class F>
long count_during(F&& f) {
  const long before = cdlab::test::allocation_count();
  f();
  return cdlab::test::allocation_count() - before;
}

// A command that moves every sample and regularly violates CS-1's bending limit, so the
// Dykstra projection and mid-interval breakpoints (theta = 0.37) are both exercised.
void command(int k, Eigen::VectorXd& u) {
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    u(i) = 1.5 * std::sin(0.3 * k + 2.1 * static_cast<double>(i));
  }
}

PlantSettings settings45(CvodeMethod method, CvodeIteration iteration) {
  PlantSettings s;
  s.n = 45;
  s.g = Eigen::MatrixXd::Zero(45, 45);
  for (int i = 0; i < 45; ++i) {
    for (int j = 0; j < 45; ++j) {
      const int d = std::min(std::abs(i - j), 45 - std::abs(i - j));
      if (d < 7) s.g(i, j) = std::exp(-d * d / 8.0);
    }
  }
  s.theta = 0.37;
  s.noise_on = true;
  s.cvode.method = method;
  s.cvode.iteration = iteration;
  return s;
}

class PlantAllocation : public ::testing::TestWithParam<std::pair<CvodeMethod, CvodeIteration>> {};

TEST_P(PlantAllocation, CvodeStepDoesNotAllocate) {
  if (!cdlab::test::allocation_counting_available())
    GTEST_SKIP() << "counter off under AddressSanitizer";
  PlantSimulator plant(settings45(GetParam().first, GetParam().second));
  Eigen::VectorXd u(45);
  int k = 0;
  for (; k < 20; ++k) {  // warm-up
    command(k, u);
    plant.apply(u);
    plant.advance();
  }
  long projected = 0;
  double sink = 0.0;
  const long allocs = count_during([&] {
    for (int j = 0; j < 100; ++j, ++k) {
      command(k, u);
      projected += plant.apply(u).info.bending_enforced ? 1 : 0;
      plant.advance();
      sink += plant.measure()(0);
    }
  });
  EXPECT_EQ(allocs, 0);
  EXPECT_GT(projected, 0);  // the bending projection was on the measured path
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_GE(plant.integrator_stats().reinits, 100);
  std::cout << "[ info ] " << to_string(GetParam().first) << "/" << to_string(GetParam().second)
            << ": allocations " << allocs << ", CVodeReInit calls "
            << plant.integrator_stats().reinits << ", bending projections " << projected << "\n";
}

INSTANTIATE_TEST_SUITE_P(
    Methods, PlantAllocation,
    ::testing::Values(std::make_pair(CvodeMethod::adams, CvodeIteration::fixed_point),
                      std::make_pair(CvodeMethod::bdf, CvodeIteration::newton_diag)));

TEST(PlantAllocationExact, ExactStepDoesNotAllocate) {
  if (!cdlab::test::allocation_counting_available())
    GTEST_SKIP() << "counter off under AddressSanitizer";
  const PlantSettings s = settings45(CvodeMethod::adams, CvodeIteration::fixed_point);
  ExactDiscretePlant exact(s.g, 1.0, 0.1, 10);
  Eigen::VectorXd u(45);
  for (int k = 0; k < 20; ++k) {
    command(k, u);
    exact.step(u);
  }
  const long allocs = count_during([&] {
    for (int k = 0; k < 100; ++k) {
      command(k, u);
      exact.step(u);
    }
  });
  EXPECT_EQ(allocs, 0);
}

TEST(PlantAllocationExact, CounterSeesAnAllocation) {
  if (!cdlab::test::allocation_counting_available())
    GTEST_SKIP() << "counter off under AddressSanitizer";
  // The counter must be live, or the zero expectations above could not fail: it sees C++
  // allocations and C ones (as SUNDIALS makes them).
  const long cxx = count_during([] {
    Eigen::VectorXd* volatile v = new Eigen::VectorXd(100);
    delete v;
  });
  EXPECT_GE(cxx, 2);  // the object and Eigen's storage
  const long c = count_during([] {
    void* volatile p = std::malloc(64);
    std::free(p);
  });
  EXPECT_EQ(c, 1);
}

}  // namespace
}  // namespace cdlab::plant

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
