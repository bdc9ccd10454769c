#include "cdlab/svd/settings.hpp"

#include <climits>
#include <string>

namespace cdlab::svd {

namespace {

using core::format_number;
using core::SettingError;

int read_int(const core::SettingsTable& t, const char* key, int fallback) {
  return static_cast<int>(t.integer(key, fallback, INT_MIN, INT_MAX));
}

GainPathDynamics read_gain_path(const core::SettingsTable& t, GainPathDynamics fallback) {
  const std::string v = t.text(
      "gain_path", fallback == GainPathDynamics::static_gain ? "static_gain" : "process_dynamics");
  if (v == "process_dynamics") return GainPathDynamics::process_dynamics;
  if (v == "static_gain") return GainPathDynamics::static_gain;
  throw SettingError("gain_path",
                     "must be \"process_dynamics\" or \"static_gain\", got \"" + v + "\"");
}

AntiWindup read_anti_windup(const core::SettingsTable& t, AntiWindup fallback) {
  const std::string v =
      t.text("anti_windup", fallback == AntiWindup::none ? "none" : "back_calculation");
  if (v == "back_calculation") return AntiWindup::back_calculation;
  if (v == "none") return AntiWindup::none;
  throw SettingError("anti_windup", "must be \"back_calculation\" or \"none\", got \"" + v + "\"");
}

}  // namespace

void SvdSettings::validate() const {
  core::require_positive("sample_time", sample_time);
  core::require_non_negative("lambda_min_factor", lambda_min_factor);
  core::require_positive("lambda_floor", lambda_floor);
  core::require_positive("lambda_max_factor", lambda_max_factor);
  core::require_positive("lambda_rel_tol", lambda_rel_tol);
  if (lambda_rel_tol >= 1.0)
    throw SettingError("lambda_rel_tol", "must be in (0, 1), got " + format_number(lambda_rel_tol));
  core::require_positive("mu_target", mu_target);
  core::require_non_negative("mu_margin", mu_margin);
  if (mu_margin >= mu_target)
    throw SettingError("mu_margin", "must be < mu_target = " + format_number(mu_target) + ", got " +
                                        format_number(mu_margin));
  core::require_non_negative("input_weight_k", input_weight.k);
  core::require_non_negative("input_weight_a", input_weight.a);
  core::require_non_negative("input_weight_b", input_weight.b);
  core::require_positive("input_weight_c", input_weight.c);
  core::require_positive("omega_min", omega_min);
  core::require_positive("omega_max", omega_max);
  if (omega_max <= omega_min)
    throw SettingError("omega_max", "must be > omega_min = " + format_number(omega_min) + ", got " +
                                        format_number(omega_max));
  core::require_at_least("points_per_decade", points_per_decade, 2);
  core::require_positive("omega_rel_tol", omega_rel_tol);
  if (omega_rel_tol > 0.1)
    throw SettingError("omega_rel_tol", "must be in (0, 0.1], got " + format_number(omega_rel_tol));
  core::require_at_least("fourier_min_n", fourier_min_n, 1);
  core::require_finite("tracking_time", tracking_time);
  if (!setpoint.allFinite())
    throw SettingError("setpoint",
                       "has non-finite entries (length " + std::to_string(setpoint.size()) + ")");
}

SvdSettings settings_from(const core::SettingsTable& t, double sample_time) {
  SvdSettings s;
  s.sample_time = sample_time;
  s.lambda_min_factor = t.number("lambda_min_factor", s.lambda_min_factor);
  s.lambda_floor = t.number("lambda_floor", s.lambda_floor);
  s.lambda_max_factor = t.number("lambda_max_factor", s.lambda_max_factor);
  s.lambda_rel_tol = t.number("lambda_rel_tol", s.lambda_rel_tol);
  s.mu_target = t.number("mu_target", s.mu_target);
  s.mu_margin = t.number("mu_margin", s.mu_margin);
  s.input_weight.k = t.number("input_weight_k", s.input_weight.k);
  s.input_weight.a = t.number("input_weight_a", s.input_weight.a);
  s.input_weight.b = t.number("input_weight_b", s.input_weight.b);
  s.input_weight.c = t.number("input_weight_c", s.input_weight.c);
  s.gain_path = read_gain_path(t, s.gain_path);
  s.omega_min = t.number("omega_min", s.omega_min);
  s.omega_max = t.number("omega_max", s.omega_max);
  s.points_per_decade = read_int(t, "points_per_decade", s.points_per_decade);
  s.omega_rel_tol = t.number("omega_rel_tol", s.omega_rel_tol);
  s.anti_windup = read_anti_windup(t, s.anti_windup);
  s.tracking_time = t.number("tracking_time", s.tracking_time);
  s.fourier_min_n = read_int(t, "fourier_min_n", s.fourier_min_n);
  s.validate();
  return s;
}

}  // namespace cdlab::svd
