#include "cdlab/qpf/settings.hpp"

#include <climits>
#include <string>

namespace cdlab::qpf {

void QpfSettings::validate() const {
  core::require_positive("beta", beta);
  core::require_positive("initial_weight", initial_weight);
  core::require_non_negative("violation_tolerance", violation_tolerance);
  core::require_greater("weight_growth", weight_growth, 1.0);
  core::require_finite("weight_cap", weight_cap);
  if (weight_cap < initial_weight)
    throw core::SettingError("weight_cap",
                             "must be >= initial_weight = " + core::format_number(initial_weight) +
                                 ", got " + core::format_number(weight_cap));
  core::require_at_least("max_resolves", max_resolves, 0);
  core::require_at_least("max_newton_iterations", max_newton_iterations, 1);
  core::require_non_negative("boundary_tolerance", boundary_tolerance);
  core::require_positive("sample_time", sample_time);
  core::require_non_negative("lambda_factor", lambda_factor);
  if (alpha && !(*alpha > 0.0 && *alpha <= 1.0))
    throw core::SettingError("alpha", "must be in (0, 1], got " + core::format_number(*alpha));
}

QpfSettings settings_from(const core::SettingsTable& t, double sample_time) {
  auto read_int = [&t](const char* key, int fallback) {
    return static_cast<int>(t.integer(key, fallback, INT_MIN, INT_MAX));
  };
  QpfSettings s;
  s.beta = t.number("beta", s.beta);
  s.initial_weight = t.number("initial_weight", s.initial_weight);
  s.violation_tolerance = t.number("violation_tolerance", s.violation_tolerance);
  s.weight_growth = t.number("weight_growth", s.weight_growth);
  s.weight_cap = t.number("weight_cap", s.weight_cap);
  s.max_resolves = read_int("max_resolves", s.max_resolves);
  s.max_newton_iterations = read_int("max_newton_iterations", s.max_newton_iterations);
  s.boundary_tolerance = t.number("boundary_tolerance", s.boundary_tolerance);
  s.sample_time = sample_time;
  s.lambda_factor = t.number("lambda_factor", s.lambda_factor);
  if (t.has("alpha")) s.alpha = t.number("alpha", 0.0);
  s.validate();
  return s;
}

}  // namespace cdlab::qpf
