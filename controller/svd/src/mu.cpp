#include "cdlab/svd/mu.hpp"

#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cdlab::svd {

namespace {

double sigma_max_2x2(double frob2, double abs_det) {
  const double disc = std::max(0.0, frob2 * frob2 - 4.0 * abs_det * abs_det);
  return std::sqrt(std::max(0.0, 0.5 * (frob2 + std::sqrt(disc))));
}

}  // namespace

double mu_two_scalar(const Eigen::Matrix2cd& m) {
  const double a11 = std::abs(m(0, 0));
  const double a22 = std::abs(m(1, 1));
  const double cross = std::abs(m(0, 1)) * std::abs(m(1, 0));
  const double frob2 = a11 * a11 + a22 * a22 + 2.0 * cross;
  const double abs_det = std::abs(m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0));
  return sigma_max_2x2(frob2, abs_det);
}

double scaled_sigma_max(const Eigen::Matrix2cd& m, double d) {
  const double a11 = std::abs(m(0, 0));
  const double a22 = std::abs(m(1, 1));
  const double a12 = d * std::abs(m(0, 1));
  const double a21 = std::abs(m(1, 0)) / d;
  const double frob2 = a11 * a11 + a22 * a22 + a12 * a12 + a21 * a21;
  const double abs_det = std::abs(m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0));
  return sigma_max_2x2(frob2, abs_det);
}

ScalingMinimum mu_two_scalar_brent(const Eigen::Matrix2cd& m) {
  ScalingMinimum out;
  auto f = [&](double x) {
    ++out.evaluations;
    return scaled_sigma_max(m, std::exp(x));
  };
  constexpr double kCap = 60.0;
  // Bracket: walk downhill from x = 0 with growing steps until the function rises.
  double xa = -1.0, xb = 0.0, xc = 1.0;
  double fa = f(xa), fb = f(xb), fc = f(xc);
  double step = 1.0;
  while (!(fb <= fa && fb <= fc)) {
    step *= 1.618;
    if (fa < fc) {  // minimum to the left
      xc = xb;
      fc = fb;
      xb = xa;
      fb = fa;
      xa = std::max(-kCap, xb - step);
      fa = f(xa);
      if (xa <= -kCap) break;
    } else {
      xa = xb;
      fa = fb;
      xb = xc;
      fb = fc;
      xc = std::min(kCap, xb + step);
      fc = f(xc);
      if (xc >= kCap) break;
    }
  }
  std::uintmax_t max_iter = 200;
  const auto r = boost::math::tools::brent_find_minima(
      f, xa, xc, std::numeric_limits<double>::digits / 2, max_iter);
  out.d = std::exp(r.first);
  out.mu = std::min({r.second, fa, fb, fc});
  return out;
}

}  // namespace cdlab::svd
