#include "cdlab/svd/settings.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace cdlab::svd {

namespace {

[[noreturn]] void fail(const char* field, double value, const char* requirement) {
  std::ostringstream os;
  os << "SvdSettings." << field << " = " << value << ": " << requirement;
  throw std::invalid_argument(os.str());
}

void require_positive(const char* field, double value) {
  if (!std::isfinite(value) || value <= 0.0) fail(field, value, "must be finite and > 0");
}

}  // namespace

void SvdSettings::validate() const {
  require_positive("sample_time", sample_time);
  if (!std::isfinite(lambda_min_factor) || lambda_min_factor < 0.0)
    fail("lambda_min_factor", lambda_min_factor, "must be finite and >= 0");
  require_positive("lambda_floor", lambda_floor);
  require_positive("lambda_max_factor", lambda_max_factor);
  if (!std::isfinite(lambda_rel_tol) || lambda_rel_tol <= 0.0 || lambda_rel_tol >= 1.0)
    fail("lambda_rel_tol", lambda_rel_tol, "must be in (0, 1)");
  require_positive("mu_target", mu_target);
  if (!std::isfinite(mu_margin) || mu_margin < 0.0 || mu_margin >= mu_target)
    fail("mu_margin", mu_margin, "must be in [0, mu_target)");
  if (!std::isfinite(input_weight.k) || input_weight.k < 0.0)
    fail("input_weight.k", input_weight.k, "must be finite and >= 0");
  if (!std::isfinite(input_weight.a) || input_weight.a < 0.0)
    fail("input_weight.a", input_weight.a, "must be finite and >= 0");
  if (!std::isfinite(input_weight.b) || input_weight.b < 0.0)
    fail("input_weight.b", input_weight.b, "must be finite and >= 0");
  require_positive("input_weight.c", input_weight.c);
  require_positive("omega_min", omega_min);
  require_positive("omega_max", omega_max);
  if (omega_max <= omega_min) fail("omega_max", omega_max, "must be > omega_min");
  if (points_per_decade < 2) fail("points_per_decade", points_per_decade, "must be >= 2");
  if (!std::isfinite(omega_rel_tol) || omega_rel_tol <= 0.0 || omega_rel_tol > 0.1)
    fail("omega_rel_tol", omega_rel_tol, "must be in (0, 0.1]");
  if (fourier_min_n < 1) fail("fourier_min_n", fourier_min_n, "must be >= 1");
  if (!std::isfinite(tracking_time)) fail("tracking_time", tracking_time, "must be finite");
  if (!setpoint.allFinite()) fail("setpoint", setpoint.size(), "has non-finite entries (size)");
}

}  // namespace cdlab::svd
