#pragma once
// Pseudo-SVD of CD processes (paper Eqs. 1-5).
//
// A circulant symmetric G is diagonalised by the real orthonormal Fourier matrix R,
//     G = R Lambda R^T,  Lambda = diag(R^T G R)  (signed gains, not sorted by size),
// with R known before any data. Columns of R are ordered by spatial frequency k:
//     column 0:            1/sqrt(n)                                   (k = 0)
//     columns 2k-1, 2k:    sqrt(2/n) cos(2 pi k i / n), sqrt(2/n) sin(2 pi k i / n)
//                          for k = 1 .. ceil(n/2)-1
//     column n-1 (n even): (-1)^i / sqrt(n)                            (k = n/2, Nyquist)
// i = 0..n-1 the actuator index. Only (n+1)/2 (n odd) or n/2+1 (n even) gains are distinct;
// the distinct gain of frequency k is linear in c: lambda_k = sum_j F_kj c_j with
//     F_kj = sum over offsets d in 0..n-1 with min(d, n-d) = j-1 of cos(2 pi k d / n).

#include <Eigen/Dense>
#include <complex>
#include <vector>

namespace cdlab::core {

/// Number of distinct gains of an n-point circulant: n/2 + 1 (integer division) for any n.
int distinct_gain_count(int n);

/// Spatial frequency k of column `column` of R (0 .. distinct_gain_count(n)-1).
int frequency_of_column(int n, int column);

/// How many columns of R share distinct gain k (1 for k = 0 and Nyquist, else 2).
int multiplicity_of_frequency(int n, int k);

/// The dense real Fourier matrix R (n x n, orthonormal), column order as above.
Eigen::MatrixXd real_fourier_matrix(int n);

/// F (distinct_gain_count(n) x m) with distinct gains = F c for a circulant with m parameters.
Eigen::MatrixXd circulant_gain_map(int n, int m);

/// The n diagonal entries of R^T G R from distinct gains (expands pairs).
Eigen::VectorXd expand_gains(int n, const Eigen::VectorXd& distinct_gains);

/// Signed pseudo-SVD of a general symmetric or nonsymmetric estimate: G = U diag(s) V^T.
/// For symmetric G, U = V = eigenvectors and s the signed eigenvalues (so signs are kept);
/// otherwise the ordinary SVD. Ordered by decreasing |s|. G counts as symmetric when
/// max|G - G^T| <= symmetry_tolerance * max(1, max|G|); eigenvector signs are fixed so each
/// column's largest-magnitude entry is positive (deterministic directions).
struct PseudoSvd {
  Eigen::MatrixXd u;
  Eigen::VectorXd gains;
  Eigen::MatrixXd v;
};
PseudoSvd pseudo_svd(const Eigen::MatrixXd& g, double symmetry_tolerance = 1e-12);

/// Applies R and R^T in O(n log n) through FFTW (packaged, so not hand-written).
/// Construct once (plans and work buffers are allocated here); apply() never allocates.
class RealFourierTransform {
 public:
  explicit RealFourierTransform(int n);
  ~RealFourierTransform();
  RealFourierTransform(const RealFourierTransform&) = delete;
  RealFourierTransform& operator=(const RealFourierTransform&) = delete;
  RealFourierTransform(RealFourierTransform&&) noexcept;
  RealFourierTransform& operator=(RealFourierTransform&&) noexcept;

  int size() const { return n_; }
  /// out = R^T in (modal coordinates of a profile). in and out may not alias.
  void forward(const Eigen::Ref<const Eigen::VectorXd>& in, Eigen::Ref<Eigen::VectorXd> out);
  /// out = R in (back to actuator/measurement space). in and out may not alias.
  void inverse(const Eigen::Ref<const Eigen::VectorXd>& in, Eigen::Ref<Eigen::VectorXd> out);

 private:
  struct Impl;
  int n_;
  Impl* impl_;
};

}  // namespace cdlab::core
