#include "cdlab/report/spectrum.hpp"

#include <stdexcept>
#include <string>

#include "cdlab/core/pseudo_svd.hpp"

namespace cdlab::orchestrator {

SpectralBasis fourier_basis(int n) {
  if (n < 1) throw std::invalid_argument("fourier_basis: n = " + std::to_string(n) + " < 1");
  SpectralBasis b;
  b.directions = core::real_fourier_matrix(n);
  b.components = core::distinct_gain_count(n);
  b.fourier = true;
  for (int j = 0; j < n; ++j) b.component.push_back(core::frequency_of_column(n, j));
  return b;
}

SpectralBasis direction_basis(const Eigen::MatrixXd& u) {
  if (u.rows() < 1 || u.rows() != u.cols())
    throw std::invalid_argument("direction_basis: directions are " + std::to_string(u.rows()) +
                                " x " + std::to_string(u.cols()) + ", expected n x n, n >= 1");
  SpectralBasis b;
  b.directions = u;
  b.components = static_cast<int>(u.cols());
  for (int j = 0; j < b.components; ++j) b.component.push_back(j);
  return b;
}

namespace {

void check_basis(const SpectralBasis& basis) {
  const Eigen::Index n = basis.directions.rows();
  if (n < 1 || basis.directions.cols() != n ||
      static_cast<Eigen::Index>(basis.component.size()) != n)
    throw std::invalid_argument("spatial_spectrum: basis is " + std::to_string(n) + " x " +
                                std::to_string(basis.directions.cols()) + " with " +
                                std::to_string(basis.component.size()) +
                                " component entries, expected n x n and n entries, n >= 1");
  for (const int c : basis.component)
    if (c < 0 || c >= basis.components)
      throw std::invalid_argument("spatial_spectrum: component " + std::to_string(c) +
                                  " outside 0.." + std::to_string(basis.components - 1));
}

/// The power per component and the total; `band`, when given, adds the two band powers of
/// one profile from its coefficients b = B^T y.
template <class Band>
SpatialSpectrum accumulate(const std::vector<Eigen::VectorXd>& profiles, const SpectralBasis& basis,
                           SpatialSpectrum out, Band band) {
  const Eigen::Index n = basis.directions.rows();
  out.power = Eigen::VectorXd::Zero(basis.components);
  if (profiles.empty()) return out;
  const double dn = static_cast<double>(n);
  Eigen::VectorXd coeff(n);
  for (const Eigen::VectorXd& y : profiles) {
    if (y.size() != n)
      throw std::invalid_argument("spatial_spectrum: a profile has length " +
                                  std::to_string(y.size()) + ", expected n = " + std::to_string(n));
    coeff.noalias() = basis.directions.transpose() * y;
    for (Eigen::Index j = 0; j < n; ++j)
      out.power(basis.component[static_cast<std::size_t>(j)]) += coeff(j) * coeff(j) / dn;
    out.total += y.squaredNorm() / dn;
    band(y, coeff, out);
  }
  const double k = static_cast<double>(profiles.size());
  out.samples = static_cast<long>(profiles.size());
  out.power /= k;
  out.total /= k;
  out.manipulated /= k;
  out.left_alone /= k;
  return out;
}

}  // namespace

SpatialSpectrum spatial_spectrum(const std::vector<Eigen::VectorXd>& profiles,
                                 const SpectralBasis& basis) {
  check_basis(basis);
  return accumulate(profiles, basis, SpatialSpectrum{},
                    [](const Eigen::VectorXd&, const Eigen::VectorXd&, SpatialSpectrum&) {});
}

SpatialSpectrum spatial_spectrum(const std::vector<Eigen::VectorXd>& profiles,
                                 const SpectralBasis& basis, const std::vector<bool>& manipulated) {
  check_basis(basis);
  const Eigen::Index n = basis.directions.rows();
  if (static_cast<Eigen::Index>(manipulated.size()) != n)
    throw std::invalid_argument("spatial_spectrum: manipulated mask has " +
                                std::to_string(manipulated.size()) +
                                " entries, expected n = " + std::to_string(n));
  SpatialSpectrum out;
  out.band_known = true;
  out.manipulated_share = Eigen::VectorXd::Zero(basis.components);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(basis.components);
  for (Eigen::Index j = 0; j < n; ++j) {
    const int c = basis.component[static_cast<std::size_t>(j)];
    out.manipulated_share(c) += manipulated[static_cast<std::size_t>(j)] ? 1.0 : 0.0;
    count(c) += 1.0;
  }
  for (int c = 0; c < basis.components; ++c)
    if (count(c) > 0) out.manipulated_share(c) /= count(c);
  const double dn = static_cast<double>(n);
  return accumulate(
      profiles, basis, std::move(out),
      [&](const Eigen::VectorXd& y, const Eigen::VectorXd& coeff, SpatialSpectrum& o) {
        double in = 0.0;
        Eigen::VectorXd rest = y;
        for (Eigen::Index j = 0; j < n; ++j)
          if (manipulated[static_cast<std::size_t>(j)]) {
            in += coeff(j) * coeff(j);
            rest -= coeff(j) * basis.directions.col(j);
          }
        o.manipulated += in / dn;
        o.left_alone += rest.squaredNorm() / dn;
      });
}

SpatialSpectrum spatial_spectrum(const std::vector<Eigen::VectorXd>& profiles,
                                 const SpectralBasis& basis, const Eigen::MatrixXd& manipulated) {
  check_basis(basis);
  const Eigen::Index n = basis.directions.rows();
  if (manipulated.rows() != n)
    throw std::invalid_argument("spatial_spectrum: manipulated directions have " +
                                std::to_string(manipulated.rows()) +
                                " rows, expected n = " + std::to_string(n));
  SpatialSpectrum out;
  out.band_known = true;
  out.manipulated_share = Eigen::VectorXd::Zero(basis.components);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(basis.components);
  const Eigen::MatrixXd overlap = manipulated.transpose() * basis.directions;  // m x n
  for (Eigen::Index j = 0; j < n; ++j) {
    const int c = basis.component[static_cast<std::size_t>(j)];
    out.manipulated_share(c) += overlap.col(j).squaredNorm();
    count(c) += 1.0;
  }
  for (int c = 0; c < basis.components; ++c)
    if (count(c) > 0) out.manipulated_share(c) /= count(c);
  const double dn = static_cast<double>(n);
  return accumulate(profiles, basis, std::move(out),
                    [&](const Eigen::VectorXd& y, const Eigen::VectorXd&, SpatialSpectrum& o) {
                      const Eigen::VectorXd in = manipulated.transpose() * y;
                      o.manipulated += in.squaredNorm() / dn;
                      o.left_alone += (y - manipulated * in).squaredNorm() / dn;
                    });
}

}  // namespace cdlab::orchestrator
