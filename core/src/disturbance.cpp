#include "cdlab/core/disturbance.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "cdlab/core/pseudo_svd.hpp"

namespace cdlab::core {

namespace {

constexpr double kPi = 3.14159265358979323846;

void check_ar1(int n, double rho, double sigma, const char* where) {
  if (n < 1)
    throw std::invalid_argument(std::string(where) + ": n = " + std::to_string(n) + " < 1");
  if (!(std::abs(rho) < 1.0)) {
    throw std::invalid_argument(std::string(where) + ": rho = " + std::to_string(rho) +
                                " must satisfy |rho| < 1");
  }
  if (!(sigma >= 0.0) || !std::isfinite(sigma)) {
    throw std::invalid_argument(std::string(where) + ": sigma = " + std::to_string(sigma) +
                                " must be finite and >= 0");
  }
}

}  // namespace

Eigen::VectorXd periodic_ar1_spectrum(int n, double rho) {
  check_ar1(n, rho, 0.0, "periodic_ar1_spectrum");
  Eigen::VectorXd s(n);
  for (int col = 0; col < n; ++col) {
    const int k = frequency_of_column(n, col);
    const double w = 2.0 * kPi * k / n;
    s(col) = (1.0 - rho * rho) / (1.0 - 2.0 * rho * std::cos(w) + rho * rho);
  }
  // diag(R S R^T) = mean(S) at every point, so dividing by the mean gives unit variance.
  s /= s.mean();
  return s;
}

Eigen::VectorXd periodic_ar1(int n, double rho, double sigma, Rng& rng) {
  check_ar1(n, rho, sigma, "periodic_ar1");
  const Eigen::VectorXd sqrt_s = periodic_ar1_spectrum(n, rho).cwiseSqrt();
  Eigen::VectorXd w(n);
  gaussian_noise(rng, 1.0, w);
  const Eigen::VectorXd modal = sqrt_s.cwiseProduct(w);
  Eigen::VectorXd d(n);
  RealFourierTransform rft(n);
  rft.inverse(modal, d);
  return sigma * d;
}

Eigen::VectorXd flat_ar1(int n, double rho, double sigma, Rng& rng) {
  check_ar1(n, rho, sigma, "flat_ar1");
  Eigen::VectorXd e(n);
  gaussian_noise(rng, 1.0, e);
  Eigen::VectorXd d(n);
  d(0) = e(0);
  const double innov = std::sqrt(1.0 - rho * rho);
  for (int i = 1; i < n; ++i) d(i) = rho * d(i - 1) + innov * e(i);
  return sigma * d;
}

// std::normal_distribution's algorithm is library-specific: the draws for a given seed are
// reproducible with libstdc++ (the toolchain cdlab is built with), not across libraries.
// A fresh distribution per call, so no cached second variate leaks between calls.
void gaussian_noise(Rng& rng, double sigma, Eigen::Ref<Eigen::VectorXd> out) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (Eigen::Index i = 0; i < out.size(); ++i) out(i) = sigma * normal(rng);
}

}  // namespace cdlab::core
