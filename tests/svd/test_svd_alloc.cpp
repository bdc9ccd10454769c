// The SVD controller of a large circulant die stays on the FFT path (pseudo-SVD:
// U = V = R, applied through FFTW) and its step() allocates nothing in steady state, at
// n = 1000 and 2000. 2000 = 2^4 * 5^3 is not a power of two, so FFTW takes a mixed-radix plan
// there (docs/DESIGN.md §5 notes that FFTW's plans for some sizes allocate inside
// fftw_execute; this checks it does not for these sizes).
//
// Unlike test_controller.cpp's StepDoesNotAllocate (constant y), every sample here gets a new
// profile (a seeded AR(1) disturbance drawn before the counted loop) and the limited flags
// change from sample to sample, so the anti-windup transform runs on some samples and not on
// others.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "alloc_counter.hpp"
#include "cdlab/core/modal_basis.hpp"
#include "cdlab/svd/svd_controller.hpp"
#include "closed_loop.hpp"
#include "controller_checks.hpp"

namespace cdlab::svd {
namespace {

// The blown-film spread c_j = exp(-(j-1)^2/8), j = 1..7.
Eigen::VectorXd blown_film_parameters() {
  Eigen::VectorXd c(7);
  for (int j = 0; j < 7; ++j) c(j) = std::exp(-(j * j) / 8.0);
  return c;
}

struct Counted {
  long allocations = 0;
  int limited_samples = 0;  // samples that ran the anti-windup transform
};

/// `warmup` then `counted` samples of the controller on a moving profile; only the counted
/// ones' allocations are summed. Inputs are made before the loop, so the loop itself only
/// calls step() and copies into preallocated vectors.
Counted run(SvdController& c, int n, int warmup, int counted, std::uint64_t seed) {
  const int total = warmup + counted;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.1);
  Eigen::MatrixXd y(n, total);
  y.col(0) = Eigen::VectorXd::NullaryExpr(n, [&] { return noise(rng); });
  for (int k = 1; k < total; ++k)
    y.col(k) = 0.9 * y.col(k - 1) + Eigen::VectorXd::NullaryExpr(n, [&] { return noise(rng); });
  Eigen::VectorXd u(n), yk(n), ua = Eigen::VectorXd::Zero(n);
  Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(n, false);
  Counted out;
  c.start(ua);
  for (int k = 0; k < total; ++k) {
    // Every third sample reports actuator k mod n clipped: anti-windup on and off.
    limited.setConstant(false);
    if (k % 3 == 0) limited(k % n) = true;
    yk = y.col(k);  // step() takes a VectorXd: copied into one that exists already
    const long before = test::allocation_count();
    c.step(yk, ua, limited, u);
    if (k >= warmup) {
      out.allocations += test::allocation_count() - before;
      if (k % 3 == 0) ++out.limited_samples;
    }
    ua = u;  // the plant applied the command as sent
  }
  EXPECT_TRUE(u.allFinite());
  return out;
}

class SvdLargeAlloc : public ::testing::TestWithParam<int> {};

TEST_P(SvdLargeAlloc, FourierPathStepDoesNotAllocate) {
  if (!test::allocation_counting_available()) GTEST_SKIP() << "off under AddressSanitizer";
  test::expect_counter_sees_allocations();
  const int n = GetParam();
  const core::ProcessModel model = test::circulant_model(n, blown_film_parameters(), 0.05);
  // The controller's basis: the same model and the controller's default fourier_min_n.
  ASSERT_TRUE(core::ModalBasis(model, SvdSettings{}.fourier_min_n).uses_fourier_transform())
      << "n = " << n << " would not take the FFT path";
  SvdController c;
  c.set_model(model);
  const Counted r = run(c, n, 20, 300, 15);
  std::printf("[svd] n = %d: %ld allocations in 300 steps (%d with anti-windup)\n", n,
              r.allocations, r.limited_samples);
  EXPECT_EQ(r.allocations, 0) << "n = " << n;
  EXPECT_GT(r.limited_samples, 0);
}

// The pseudo-SVD transforms themselves (R^T and R through FFTW), which every circulant
// controller's step uses.
TEST_P(SvdLargeAlloc, FourierTransformsDoNotAllocate) {
  if (!test::allocation_counting_available()) GTEST_SKIP() << "off under AddressSanitizer";
  const int n = GetParam();
  const core::ProcessModel model = test::circulant_model(n, blown_film_parameters(), 0.05);
  core::ModalBasis basis(model);
  ASSERT_TRUE(basis.uses_fourier_transform());
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::VectorXd x = Eigen::VectorXd::NullaryExpr(n, [&] { return noise(rng); });
  Eigen::VectorXd m(n), back(n);
  const long before = test::allocation_count();
  for (int k = 0; k < 100; ++k) {
    basis.to_modal_output(x, m);
    basis.to_modal_input(x, m);
    basis.from_modal_input(m, back);
  }
  EXPECT_EQ(test::allocation_count() - before, 0) << "n = " << n;
  // R is orthonormal: V (V^T x) = x, so the FFT path computed the transform, not garbage.
  EXPECT_LT((back - x).cwiseAbs().maxCoeff(), 1e-9 * x.cwiseAbs().maxCoeff());
}

INSTANTIATE_TEST_SUITE_P(Circulant, SvdLargeAlloc, ::testing::Values(1000, 2000),
                         [](const ::testing::TestParamInfo<int>& p) {
                           std::string name =
                               "n";  // not "n" + ...: GCC 12 warns falsely (-Wrestrict)
                           name += std::to_string(p.param);
                           return name;
                         });

}  // namespace
}  // namespace cdlab::svd
