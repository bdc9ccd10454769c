// Pseudo-SVD (paper Eqs. 1-5): the paper's 5x5 numbers, blown-film-45 gains, orthonormality
// of R, diagonalisation of random circulants, F c, the FFTW path against the dense path.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <random>
#include <thread>
#include <vector>

#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/structure.hpp"

// The shared counter (tests/support) sees malloc and the aligned allocators FFTW's scratch
// buffers come from, to show that RealFourierTransform::forward/inverse do not allocate.
#include "alloc_counter.hpp"

namespace cdlab::core {
namespace {

Eigen::VectorXd random_vector(int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = uni(rng);
  return v;
}

Eigen::VectorXd sorted(Eigen::VectorXd v) {
  std::sort(v.data(), v.data() + v.size());
  return v;
}

TEST(CorePseudoSvd, Paper5x5EigenvaluesAndConditionNumber) {
  const Eigen::MatrixXd g = CirculantStructure(5, 3).matrix(Eigen::Vector3d(1.0, 0.9, 0.7));
  // Independent route: a general symmetric eigen-solver.
  const Eigen::VectorXd ev =
      sorted(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(g).eigenvalues());
  Eigen::VectorXd expected(5);
  expected << -0.0236, -0.0236, 0.4236, 0.4236, 4.2;  // paper / docs/DESIGN.md §7
  EXPECT_LT((ev - expected).cwiseAbs().maxCoeff(), 1e-4);

  // The same gains through R: diag(R^T G R), and through F c.
  const Eigen::MatrixXd r = real_fourier_matrix(5);
  const Eigen::VectorXd diag = (r.transpose() * g * r).diagonal();
  EXPECT_LT((sorted(diag) - expected).cwiseAbs().maxCoeff(), 1e-4);
  const Eigen::VectorXd lambda = circulant_gain_map(5, 3) * Eigen::Vector3d(1.0, 0.9, 0.7);
  ASSERT_EQ(lambda.size(), 3);
  EXPECT_NEAR(lambda(0), 4.2, 1e-4);
  EXPECT_NEAR(lambda(1), 0.4236, 1e-4);
  EXPECT_NEAR(lambda(2), -0.0236, 1e-4);

  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(g).singularValues();
  EXPECT_NEAR(sv(0) / sv(4), 177.9, 0.05);
}

TEST(CorePseudoSvd, Table1ModelGains) {
  // Table 1: c = (1.0900, 0.9013, 0.6878). 1.09 + 2*0.9013 + 2*0.6878 = 4.2682 exactly; the
  // paper prints 4.2683 and 0.0568 (rounding of its unrounded c).
  const Eigen::VectorXd lambda = circulant_gain_map(5, 3) * Eigen::Vector3d(1.09, 0.9013, 0.6878);
  EXPECT_NEAR(lambda(0), 4.2682, 1e-4);
  EXPECT_NEAR(lambda(1), 0.5342, 1e-4);
  EXPECT_NEAR(lambda(2), 0.0567, 1e-4);
}

TEST(CorePseudoSvd, BlownFilm45Gains) {
  Eigen::VectorXd c(7);
  for (int j = 1; j <= 7; ++j) c(j - 1) = std::exp(-(j - 1) * (j - 1) / 8.0);
  EXPECT_EQ(distinct_gain_count(45), 23);
  const Eigen::VectorXd lambda = circulant_gain_map(45, 7) * c;
  ASSERT_EQ(lambda.size(), 23);
  EXPECT_NEAR(lambda.maxCoeff(), 5.0081, 1e-4);
  EXPECT_NEAR(lambda(0), 5.0081, 1e-4);  // the uniform direction carries the largest gain
}

TEST(CorePseudoSvd, ColumnFrequenciesAndMultiplicities) {
  for (int n : {1, 2, 3, 4, 5, 6, 45, 1000}) {
    const int kc = distinct_gain_count(n);
    EXPECT_EQ(kc, n % 2 == 1 ? (n + 1) / 2 : n / 2 + 1) << n;
    int total = 0;
    for (int k = 0; k < kc; ++k) total += multiplicity_of_frequency(n, k);
    EXPECT_EQ(total, n) << n;
    std::vector<int> count(static_cast<size_t>(kc), 0);
    int previous = 0;
    for (int col = 0; col < n; ++col) {
      const int k = frequency_of_column(n, col);
      EXPECT_GE(k, previous);  // ordered by spatial frequency
      previous = k;
      ++count[static_cast<size_t>(k)];
    }
    for (int k = 0; k < kc; ++k)
      EXPECT_EQ(count[static_cast<size_t>(k)], multiplicity_of_frequency(n, k));
  }
  EXPECT_EQ(frequency_of_column(6, 5), 3);  // Nyquist column of even n
}

TEST(CorePseudoSvd, FourierMatrixOrthonormalAndDiagonalisesCirculants) {
  std::mt19937_64 rng(11);
  for (int n : {5, 6, 45, 1000}) {
    const Eigen::MatrixXd r = real_fourier_matrix(n);
    const double orth = (r.transpose() * r - Eigen::MatrixXd::Identity(n, n)).cwiseAbs().maxCoeff();
    EXPECT_LT(orth, 1e-12) << "n=" << n;
    const int m = n / 2 + 1;
    const Eigen::VectorXd c = random_vector(m, rng);
    const Eigen::MatrixXd g = CirculantStructure(n, m).matrix(c);
    Eigen::MatrixXd d = r.transpose() * g * r;
    const Eigen::VectorXd diag = d.diagonal();
    d.diagonal().setZero();
    EXPECT_LT(d.cwiseAbs().maxCoeff(), 1e-10) << "n=" << n;
    const Eigen::VectorXd expanded = expand_gains(n, circulant_gain_map(n, m) * c);
    EXPECT_LT((expanded - diag).cwiseAbs().maxCoeff(), 1e-10) << "n=" << n;
  }
}

TEST(CorePseudoSvd, GainMapMatchesDiagonalForAllParameterCounts) {
  std::mt19937_64 rng(12);
  for (int n : {1, 2, 3, 4, 7, 8, 10, 45}) {
    const Eigen::MatrixXd r = real_fourier_matrix(n);
    for (int m = 1; m <= n / 2 + 1; ++m) {
      const Eigen::VectorXd c = random_vector(m, rng);
      const Eigen::MatrixXd g = CirculantStructure(n, m).matrix(c);
      const Eigen::VectorXd diag = (r.transpose() * g * r).diagonal();
      const Eigen::VectorXd lambda = circulant_gain_map(n, m) * c;
      EXPECT_LT((expand_gains(n, lambda) - diag).cwiseAbs().maxCoeff(), 1e-12)
          << "n=" << n << " m=" << m;
      // G = R diag(Lambda) R^T reconstructs the matrix.
      const Eigen::MatrixXd back = r * expand_gains(n, lambda).asDiagonal() * r.transpose();
      EXPECT_LT((back - g).cwiseAbs().maxCoeff(), 1e-12) << "n=" << n << " m=" << m;
    }
  }
  EXPECT_THROW(circulant_gain_map(5, 4), std::invalid_argument);
  EXPECT_THROW(expand_gains(5, Eigen::VectorXd::Zero(2)), std::invalid_argument);
}

TEST(CorePseudoSvd, FftPathEqualsDensePath) {
  std::mt19937_64 rng(13);
  for (int n : {1, 2, 3, 4, 5, 6, 7, 8, 45, 64, 1000, 1001}) {
    const Eigen::MatrixXd r = real_fourier_matrix(n);
    RealFourierTransform rft(n);
    ASSERT_EQ(rft.size(), n);
    const Eigen::VectorXd x = random_vector(n, rng);
    Eigen::VectorXd out(n);
    rft.forward(x, out);
    EXPECT_LT((out - r.transpose() * x).cwiseAbs().maxCoeff(), 1e-10) << "forward n=" << n;
    rft.inverse(x, out);
    EXPECT_LT((out - r * x).cwiseAbs().maxCoeff(), 1e-10) << "inverse n=" << n;
    Eigen::VectorXd back(n);
    rft.forward(out, back);
    EXPECT_LT((back - x).cwiseAbs().maxCoeff(), 1e-10) << "round trip n=" << n;
  }
}

TEST(CorePseudoSvd, FftDoesNotAllocateAndIsMovable) {
  if (!cdlab::test::allocation_counting_available())
    GTEST_SKIP() << "allocation counter disabled under AddressSanitizer";
  // Sizes for which FFTW's r2c/c2r plans were seen to allocate inside fftw_execute.
  std::mt19937_64 rng(14);
  for (const int size : {27, 45, 135, 1000, 1001}) {
    RealFourierTransform t(size);
    const Eigen::VectorXd xs = random_vector(size, rng);
    Eigen::VectorXd ys(size), zs(size);
    const long before = cdlab::test::allocation_count();
    for (int rep = 0; rep < 3; ++rep) {
      t.forward(xs, ys);
      t.inverse(ys, zs);
    }
    EXPECT_EQ(cdlab::test::allocation_count() - before, 0) << "n = " << size;
  }
  const int n = 45;
  RealFourierTransform a(n);
  const Eigen::VectorXd x = random_vector(n, rng);
  Eigen::VectorXd y(n), z(n);
  a.forward(x, y);
  a.inverse(y, z);
  // The counter itself works (otherwise the check above could not fail).
  const long before = cdlab::test::allocation_count();
  Eigen::VectorXd* volatile tmp = new Eigen::VectorXd(100);
  const long seen = cdlab::test::allocation_count() - before;
  delete tmp;
  EXPECT_GE(seen, 1);

  RealFourierTransform b(std::move(a));
  Eigen::VectorXd y2(n);
  b.forward(x, y2);
  EXPECT_EQ((y2 - y).cwiseAbs().maxCoeff(), 0.0);  // FFTW_ESTIMATE plans: deterministic
  RealFourierTransform c(7);
  c = std::move(b);
  c.forward(x, y2);
  EXPECT_EQ((y2 - y).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_THROW(c.forward(Eigen::VectorXd::Zero(4), y2), std::invalid_argument);
}

TEST(CorePseudoSvd, FftPlansCanBeCreatedFromSeveralThreads) {
  const int n = 100;
  std::mt19937_64 rng(15);
  const Eigen::VectorXd x = random_vector(n, rng);
  const Eigen::VectorXd expected = real_fourier_matrix(n).transpose() * x;
  std::vector<double> worst(4, 1.0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      double w = 0.0;
      for (int rep = 0; rep < 50; ++rep) {
        RealFourierTransform rft(n + (rep % 3));
        if (rft.size() != n) continue;
        Eigen::VectorXd out(n);
        rft.forward(x, out);
        w = std::max(w, (out - expected).cwiseAbs().maxCoeff());
      }
      worst[static_cast<size_t>(t)] = w;
    });
  }
  for (auto& th : threads) th.join();
  for (double w : worst) EXPECT_LT(w, 1e-10);
}

TEST(CorePseudoSvd, SignedDecompositionOfSymmetricEstimate) {
  // A Toeplitz (flat-web) matrix with a negative eigenvalue: signs must survive.
  const Eigen::MatrixXd g = ToeplitzStructure(6, 3).matrix(Eigen::Vector3d(1.0, 0.9, 0.7));
  const PseudoSvd p = pseudo_svd(g);
  ASSERT_EQ(p.gains.size(), 6);
  EXPECT_LT((p.u - p.v).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((p.u * p.gains.asDiagonal() * p.v.transpose() - g).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((p.u.transpose() * p.u - Eigen::MatrixXd::Identity(6, 6)).cwiseAbs().maxCoeff(), 1e-12);
  const Eigen::VectorXd ev =
      sorted(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(g).eigenvalues());
  ASSERT_LT(ev(0), 0.0);  // the example is meaningful only with a negative gain
  EXPECT_LT((sorted(p.gains) - ev).cwiseAbs().maxCoeff(), 1e-12);
  for (int i = 1; i < 6; ++i) EXPECT_GE(std::abs(p.gains(i - 1)), std::abs(p.gains(i)));

  // Nonsymmetric: ordinary SVD, nonnegative decreasing singular values.
  Eigen::MatrixXd h = g;
  h(0, 5) += 0.3;
  const PseudoSvd q = pseudo_svd(h);
  EXPECT_LT((q.u * q.gains.asDiagonal() * q.v.transpose() - h).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GE(q.gains.minCoeff(), 0.0);
  for (int i = 1; i < 6; ++i) EXPECT_GE(q.gains(i - 1), q.gains(i));
  EXPECT_THROW(pseudo_svd(Eigen::MatrixXd::Zero(2, 3)), std::invalid_argument);
}

}  // namespace
}  // namespace cdlab::core
