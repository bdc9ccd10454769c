#include "cdlab/core/fopdt.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cdlab::core {

std::complex<double> fopdt_response(double omega, double tau, double theta) {
  const std::complex<double> delay = std::polar(1.0, -omega * theta);
  return delay / std::complex<double>(1.0, omega * tau);
}

std::vector<double> logspace(double lo, double hi, int count) {
  if (count < 2) {
    throw std::invalid_argument("logspace: count = " + std::to_string(count) + " < 2");
  }
  if (!std::isfinite(lo) || !std::isfinite(hi)) {
    throw std::invalid_argument("logspace: bounds must be finite");
  }
  std::vector<double> out(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const double e = lo + (hi - lo) * static_cast<double>(i) / (count - 1);
    out[static_cast<size_t>(i)] = std::pow(10.0, e);
  }
  out.back() = std::pow(10.0, hi);
  return out;
}

}  // namespace cdlab::core
