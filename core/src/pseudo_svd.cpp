#include "cdlab/core/pseudo_svd.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <string>

namespace cdlab::core {

namespace {

constexpr double kPi = 3.14159265358979323846;

void require_positive_n(int n, const char* where) {
  if (n < 1)
    throw std::invalid_argument(std::string(where) + ": n = " + std::to_string(n) + " < 1");
}

// FFTW's planner keeps global state; only fftw_execute is thread-safe.
std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

int distinct_gain_count(int n) {
  require_positive_n(n, "distinct_gain_count");
  return n / 2 + 1;
}

int frequency_of_column(int n, int column) {
  require_positive_n(n, "frequency_of_column");
  if (column < 0 || column >= n) {
    throw std::invalid_argument("frequency_of_column: column = " + std::to_string(column) +
                                " outside 0.." + std::to_string(n - 1));
  }
  // Columns 2k-1, 2k carry frequency k; for even n the last column (n-1) is k = n/2.
  return (column + 1) / 2;
}

int multiplicity_of_frequency(int n, int k) {
  require_positive_n(n, "multiplicity_of_frequency");
  if (k < 0 || k > n / 2) {
    throw std::invalid_argument("multiplicity_of_frequency: k = " + std::to_string(k) +
                                " outside 0.." + std::to_string(n / 2));
  }
  if (k == 0) return 1;
  if (n % 2 == 0 && k == n / 2) return 1;
  return 2;
}

Eigen::MatrixXd real_fourier_matrix(int n) {
  require_positive_n(n, "real_fourier_matrix");
  Eigen::MatrixXd r(n, n);
  const double a0 = 1.0 / std::sqrt(static_cast<double>(n));
  const double a = std::sqrt(2.0 / n);
  for (int i = 0; i < n; ++i) {
    r(i, 0) = a0;
    for (int col = 1; col < n; ++col) {
      const int k = (col + 1) / 2;
      if (n % 2 == 0 && col == n - 1) {
        r(i, col) = (i % 2 == 0 ? a0 : -a0);
        continue;
      }
      // Reduce k*i mod n before the trig call so large n stays accurate.
      const double phase = 2.0 * kPi * static_cast<double>((static_cast<long>(k) * i) % n) / n;
      r(i, col) = (col % 2 == 1) ? a * std::cos(phase) : a * std::sin(phase);
    }
  }
  return r;
}

Eigen::MatrixXd circulant_gain_map(int n, int m) {
  require_positive_n(n, "circulant_gain_map");
  if (m < 1 || m > n / 2 + 1) {
    throw std::invalid_argument("circulant_gain_map: m = " + std::to_string(m) +
                                " outside 1..n/2+1 = " + std::to_string(n / 2 + 1));
  }
  const int kc = distinct_gain_count(n);
  Eigen::MatrixXd f = Eigen::MatrixXd::Zero(kc, m);
  for (int k = 0; k < kc; ++k) {
    for (int d = 0; d < n; ++d) {
      const int j = std::min(d, n - d);
      if (j >= m) continue;
      const double phase = 2.0 * kPi * static_cast<double>((static_cast<long>(k) * d) % n) / n;
      f(k, j) += std::cos(phase);
    }
  }
  return f;
}

Eigen::VectorXd expand_gains(int n, const Eigen::VectorXd& distinct_gains) {
  require_positive_n(n, "expand_gains");
  if (distinct_gains.size() != distinct_gain_count(n)) {
    throw std::invalid_argument(
        "expand_gains: " + std::to_string(distinct_gains.size()) +
        " distinct gains, expected n/2+1 = " + std::to_string(distinct_gain_count(n)));
  }
  Eigen::VectorXd out(n);
  for (int col = 0; col < n; ++col) out(col) = distinct_gains((col + 1) / 2);
  return out;
}

PseudoSvd pseudo_svd(const Eigen::MatrixXd& g, double symmetry_tolerance) {
  if (g.rows() != g.cols() || g.rows() == 0) {
    throw std::invalid_argument("pseudo_svd: matrix is " + std::to_string(g.rows()) + " x " +
                                std::to_string(g.cols()) + ", expected square and non-empty");
  }
  if (!g.allFinite()) throw std::invalid_argument("pseudo_svd: matrix has non-finite entries");
  const Eigen::Index n = g.rows();
  const double scale = std::max(1.0, g.cwiseAbs().maxCoeff());
  const double asym = (g - g.transpose()).cwiseAbs().maxCoeff();
  PseudoSvd out;
  std::vector<Eigen::Index> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  if (asym <= symmetry_tolerance * scale) {
    // Symmetric: eigen-decomposition keeps the signs that an SVD would fold into U or V.
    const Eigen::MatrixXd sym = 0.5 * (g + g.transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(sym);
    const Eigen::VectorXd& ev = es.eigenvalues();
    std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) {
      return std::abs(ev(a)) > std::abs(ev(b));
    });
    out.u.resize(n, n);
    out.gains.resize(n);
    for (Eigen::Index c = 0; c < n; ++c) {
      const Eigen::Index src = order[static_cast<size_t>(c)];
      Eigen::VectorXd col = es.eigenvectors().col(src);
      // Fix the sign so the largest-magnitude entry is positive: deterministic directions.
      Eigen::Index imax = 0;
      col.cwiseAbs().maxCoeff(&imax);
      if (col(imax) < 0) col = -col;
      out.u.col(c) = col;
      out.gains(c) = ev(src);
    }
    out.v = out.u;
  } else {
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(g, Eigen::ComputeFullU | Eigen::ComputeFullV);
    out.u = svd.matrixU();
    out.v = svd.matrixV();
    out.gains = svd.singularValues();
  }
  return out;
}

// ---------------------------------------------------------------- RealFourierTransform

// Real-to-real half-complex plans (FFTW_R2HC / FFTW_HC2R) that may destroy their input (the
// input arrays are our own scratch copies): the r2c/c2r DFT plans, and r2r plans that must
// preserve their input, allocate scratch memory (memalign) inside fftw_execute for many sizes
// (27, 45, 135, 1000, 1001 were seen); these execute without allocating, which the control
// loop requires.
struct RealFourierTransform::Impl {
  int n = 0;
  double* real = nullptr;  // x
  double* hc = nullptr;    // half-complex spectrum r_0, r_1, ..., r_{n/2}, i_{(n+1)/2-1}, ..., i_1
  fftw_plan r2hc = nullptr;
  fftw_plan hc2r = nullptr;
  double a0 = 0.0;  // 1/sqrt(n)
  double a = 0.0;   // sqrt(2/n)

  explicit Impl(int size) : n(size) {
    a0 = 1.0 / std::sqrt(static_cast<double>(n));
    a = std::sqrt(2.0 / n);
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    real = fftw_alloc_real(static_cast<size_t>(n));
    hc = fftw_alloc_real(static_cast<size_t>(n));
    if (real == nullptr || hc == nullptr) {
      release_locked();
      throw std::bad_alloc();
    }
    // FFTW_ESTIMATE: the plan does not depend on timing, so results are reproducible.
    r2hc = fftw_plan_r2r_1d(n, real, hc, FFTW_R2HC, FFTW_ESTIMATE | FFTW_DESTROY_INPUT);
    hc2r = fftw_plan_r2r_1d(n, hc, real, FFTW_HC2R, FFTW_ESTIMATE | FFTW_DESTROY_INPUT);
    if (r2hc == nullptr || hc2r == nullptr) {
      release_locked();
      throw std::runtime_error("RealFourierTransform: FFTW could not plan n = " +
                               std::to_string(n));
    }
  }
  ~Impl() {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    release_locked();
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void release_locked() {
    if (r2hc != nullptr) fftw_destroy_plan(r2hc);
    if (hc2r != nullptr) fftw_destroy_plan(hc2r);
    if (real != nullptr) fftw_free(real);
    if (hc != nullptr) fftw_free(hc);
    r2hc = hc2r = nullptr;
    real = hc = nullptr;
  }
};

RealFourierTransform::RealFourierTransform(int n) : n_(n), impl_(nullptr) {
  require_positive_n(n, "RealFourierTransform");
  impl_ = new Impl(n);
}

RealFourierTransform::~RealFourierTransform() { delete impl_; }

RealFourierTransform::RealFourierTransform(RealFourierTransform&& other) noexcept
    : n_(other.n_), impl_(other.impl_) {
  other.impl_ = nullptr;
  other.n_ = 0;
}

RealFourierTransform& RealFourierTransform::operator=(RealFourierTransform&& other) noexcept {
  if (this != &other) {
    delete impl_;
    n_ = other.n_;
    impl_ = other.impl_;
    other.impl_ = nullptr;
    other.n_ = 0;
  }
  return *this;
}

// X_k = sum_i x_i e^{-2 pi i k i/n} = r_k + i i_k (half-complex: r_k = hc[k], i_k = hc[n-k]);
// sum x_i cos = r_k, sum x_i sin = -i_k.
void RealFourierTransform::forward(const Eigen::Ref<const Eigen::VectorXd>& in,
                                   Eigen::Ref<Eigen::VectorXd> out) {
  if (impl_ == nullptr || in.size() != n_ || out.size() != n_) {
    throw std::invalid_argument(
        "RealFourierTransform::forward: size mismatch (n = " + std::to_string(n_) + ")");
  }
  Impl& p = *impl_;
  for (int i = 0; i < n_; ++i) p.real[i] = in(i);
  fftw_execute(p.r2hc);
  out(0) = p.a0 * p.hc[0];
  for (int col = 1; col < n_; ++col) {
    const int k = (col + 1) / 2;
    if (n_ % 2 == 0 && col == n_ - 1) {
      out(col) = p.a0 * p.hc[n_ / 2];
    } else if (col % 2 == 1) {
      out(col) = p.a * p.hc[k];
    } else {
      out(col) = -p.a * p.hc[n_ - k];
    }
  }
}

// HC2R computes x_j = r_0 + 2 sum_k (r_k cos(2 pi j k/n) - i_k sin(2 pi j k/n))
// (+ r_{n/2} (-1)^j for even n), so r_k = a_{2k-1} sqrt(2/n)/2 and i_k = -a_{2k} sqrt(2/n)/2
// reproduce the cos/sin columns of R.
void RealFourierTransform::inverse(const Eigen::Ref<const Eigen::VectorXd>& in,
                                   Eigen::Ref<Eigen::VectorXd> out) {
  if (impl_ == nullptr || in.size() != n_ || out.size() != n_) {
    throw std::invalid_argument(
        "RealFourierTransform::inverse: size mismatch (n = " + std::to_string(n_) + ")");
  }
  Impl& p = *impl_;
  p.hc[0] = p.a0 * in(0);
  for (int k = 1; 2 * k < n_; ++k) {
    p.hc[k] = 0.5 * p.a * in(2 * k - 1);
    p.hc[n_ - k] = -0.5 * p.a * in(2 * k);
  }
  if (n_ % 2 == 0) p.hc[n_ / 2] = p.a0 * in(n_ - 1);
  fftw_execute(p.hc2r);
  for (int i = 0; i < n_; ++i) out(i) = p.real[i];
}

}  // namespace cdlab::core
