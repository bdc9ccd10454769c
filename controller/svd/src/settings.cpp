#include "cdlab/svd/settings.hpp"

#include <string>

namespace cdlab::svd {

namespace {

using core::format_number;
using core::SettingError;

constexpr const core::KeyDecl* kKeys[] = {
    &keys::lambda_min_factor, &keys::lambda_floor,      &keys::lambda_max_factor,
    &keys::lambda_rel_tol,    &keys::mu_target,         &keys::mu_margin,
    &keys::input_weight_k,    &keys::input_weight_a,    &keys::input_weight_b,
    &keys::input_weight_c,    &keys::gain_path,         &keys::omega_min,
    &keys::omega_max,         &keys::points_per_decade, &keys::omega_rel_tol,
    &keys::anti_windup,       &keys::tracking_time,     &keys::fourier_min_n};

int read_int(const core::SettingsTable& t, const core::KeyDecl& k) {
  return static_cast<int>(t.integer(k));  // the declaration bounds it to int
}

}  // namespace

core::KeyDecls settings_keys() { return kKeys; }

void SvdSettings::validate() const {
  core::require_positive("sample_time", sample_time);
  core::check_setting(keys::lambda_min_factor, lambda_min_factor);
  core::check_setting(keys::lambda_floor, lambda_floor);
  core::check_setting(keys::lambda_max_factor, lambda_max_factor);
  core::check_setting(keys::lambda_rel_tol, lambda_rel_tol);
  core::check_setting(keys::mu_target, mu_target);
  core::check_setting(keys::mu_margin, mu_margin);
  if (mu_margin >= mu_target)
    throw SettingError("mu_margin", "must be < mu_target = " + format_number(mu_target) + ", got " +
                                        format_number(mu_margin));
  core::check_setting(keys::input_weight_k, input_weight.k);
  core::check_setting(keys::input_weight_a, input_weight.a);
  core::check_setting(keys::input_weight_b, input_weight.b);
  core::check_setting(keys::input_weight_c, input_weight.c);
  core::check_setting(keys::omega_min, omega_min);
  core::check_setting(keys::omega_max, omega_max);
  if (omega_max <= omega_min)
    throw SettingError("omega_max", "must be > omega_min = " + format_number(omega_min) + ", got " +
                                        format_number(omega_max));
  core::check_setting(keys::points_per_decade, std::int64_t{points_per_decade});
  core::check_setting(keys::omega_rel_tol, omega_rel_tol);
  core::check_setting(keys::fourier_min_n, std::int64_t{fourier_min_n});
  core::check_setting(keys::tracking_time, tracking_time);
  if (!setpoint.allFinite())
    throw SettingError("setpoint",
                       "has non-finite entries (length " + std::to_string(setpoint.size()) + ")");
}

SvdSettings settings_from(const core::SettingsTable& t, double sample_time) {
  SvdSettings s;
  s.sample_time = sample_time;
  s.lambda_min_factor = t.number(keys::lambda_min_factor);
  s.lambda_floor = t.number(keys::lambda_floor);
  s.lambda_max_factor = t.number(keys::lambda_max_factor);
  s.lambda_rel_tol = t.number(keys::lambda_rel_tol);
  s.mu_target = t.number(keys::mu_target);
  s.mu_margin = t.number(keys::mu_margin);
  s.input_weight.k = t.number(keys::input_weight_k);
  s.input_weight.a = t.number(keys::input_weight_a);
  s.input_weight.b = t.number(keys::input_weight_b);
  s.input_weight.c = t.number(keys::input_weight_c);
  s.gain_path = gain_path_of(t.text(keys::gain_path));
  s.omega_min = t.number(keys::omega_min);
  s.omega_max = t.number(keys::omega_max);
  s.points_per_decade = read_int(t, keys::points_per_decade);
  s.omega_rel_tol = t.number(keys::omega_rel_tol);
  s.anti_windup = anti_windup_of(t.text(keys::anti_windup));
  s.tracking_time = t.number(keys::tracking_time);
  s.fourier_min_n = read_int(t, keys::fourier_min_n);
  s.validate();
  return s;
}

}  // namespace cdlab::svd
