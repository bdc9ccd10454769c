#include "cdlab/qpf/settings.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace cdlab::qpf {

namespace {

template <typename T>
[[noreturn]] void reject(const char* field, T value, const char* rule) {
  std::ostringstream msg;
  msg.precision(17);
  msg << "qpf." << field << " = " << value << ": " << rule;
  throw std::invalid_argument(msg.str());
}

void require_positive(const char* field, double value) {
  if (!std::isfinite(value) || value <= 0.0) reject(field, value, "must be finite and > 0");
}

}  // namespace

void QpfSettings::validate() const {
  require_positive("beta", beta);
  require_positive("initial_weight", initial_weight);
  if (!std::isfinite(violation_tolerance) || violation_tolerance < 0.0) {
    reject("violation_tolerance", violation_tolerance, "must be finite and >= 0");
  }
  if (!std::isfinite(weight_growth) || weight_growth <= 1.0) {
    reject("weight_growth", weight_growth, "must be finite and > 1");
  }
  if (!std::isfinite(weight_cap) || weight_cap < initial_weight) {
    reject("weight_cap", weight_cap, "must be finite and >= initial_weight");
  }
  if (max_resolves < 0) reject("max_resolves", max_resolves, "must be >= 0");
  if (max_newton_iterations < 1) {
    reject("max_newton_iterations", max_newton_iterations, "must be >= 1");
  }
  if (!std::isfinite(boundary_tolerance) || boundary_tolerance < 0.0) {
    reject("boundary_tolerance", boundary_tolerance, "must be finite and >= 0");
  }
  require_positive("sample_time", sample_time);
  if (!std::isfinite(lambda_factor) || lambda_factor < 0.0) {
    reject("lambda_factor", lambda_factor, "must be finite and >= 0");
  }
  if (alpha && !(*alpha > 0.0 && *alpha <= 1.0)) reject("alpha", *alpha, "must be in (0, 1]");
}

}  // namespace cdlab::qpf
