#pragma once
// The spatial power spectrum of CD profiles (report.md "Spatial spectrum", summary.json
// arms[].spectrum; docs/DESIGN.md §10.1).
//
// A profile y (length n) is projected on orthonormal spatial directions b_j (the columns of
// B: the real Fourier matrix R of core/pseudo_svd.hpp for a circulant plant, the plant's
// pseudo-SVD output directions otherwise). Directions are grouped into components (for R:
// the spatial frequency k, columns 2k-1 and 2k together; otherwise one direction each).
// Normalisation, averaged over the profiles y_1..y_K given (the samples of a window):
//     power_c = (1/K) sum_k sum_{j in c} (b_j^T y_k)^2 / n
// in profile units squared, so by Parseval (B orthonormal)
//     sum_c power_c = total = (1/K) sum_k sigma(y_k)^2,   sigma(y) = sqrt(mean_i y_i^2),
// the mean square of the profile: sigma_final^2 when the profiles are every sample of the
// last settle window. A band's 2-sigma is 2 sqrt(power of the band).
//
// The band split: C (n x m, orthonormal columns) spans the profile directions a controller
// manipulates. manipulated = (1/K) sum_k |C^T y_k|^2 / n and left_alone = (1/K) sum_k
// |y_k - C C^T y_k|^2 / n, computed independently; they sum to total up to rounding.
// manipulated_share_c = mean over the directions j of component c of |C^T b_j|^2, in [0, 1]
// (0 or 1 exactly when C is made of columns of B, as for a circulant).

#include <Eigen/Dense>
#include <vector>

namespace cdlab::orchestrator {

/// Orthonormal spatial directions and the component each belongs to.
struct SpectralBasis {
  Eigen::MatrixXd directions;  ///< B, n x n, orthonormal columns
  std::vector<int> component;  ///< per column of B: its component, 0..components-1
  int components = 0;          ///< number of components
  bool fourier = false;        ///< components are spatial frequencies k = 0..n/2
};

/// R with components = spatial frequency (core::frequency_of_column). Throws
/// std::invalid_argument when n < 1.
SpectralBasis fourier_basis(int n);
/// The columns of `u` (n x n), one component each. Throws std::invalid_argument unless u is
/// square and non-empty.
SpectralBasis direction_basis(const Eigen::MatrixXd& u);

struct SpatialSpectrum {
  Eigen::VectorXd power;              ///< per component, profile units^2
  double total = 0.0;                 ///< mean of sigma(y_k)^2 over the profiles
  long samples = 0;                   ///< K, profiles averaged
  bool band_known = false;            ///< a manipulated subspace was given
  double manipulated = 0.0;           ///< power in span(C) (0 when !band_known)
  double left_alone = 0.0;            ///< power orthogonal to span(C)
  Eigen::VectorXd manipulated_share;  ///< per component (empty when !band_known)
};

/// The spectrum of `profiles` on `basis`, band unknown. Profiles of another length than n, or
/// a basis whose component table does not match its columns, throw std::invalid_argument
/// naming the problem. No profiles: every power 0, samples 0.
SpatialSpectrum spatial_spectrum(const std::vector<Eigen::VectorXd>& profiles,
                                 const SpectralBasis& basis);
/// The same, split by the columns of B marked in `manipulated` (length n): C = those columns.
/// O(K n^2), the form for a circulant plant.
SpatialSpectrum spatial_spectrum(const std::vector<Eigen::VectorXd>& profiles,
                                 const SpectralBasis& basis, const std::vector<bool>& manipulated);
/// The same, split by the subspace spanned by the orthonormal columns of `manipulated` (C,
/// n x m, m = 0: nothing manipulated). O(K n^2 + m n^2).
SpatialSpectrum spatial_spectrum(const std::vector<Eigen::VectorXd>& profiles,
                                 const SpectralBasis& basis, const Eigen::MatrixXd& manipulated);

}  // namespace cdlab::orchestrator
