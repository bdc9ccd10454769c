#include "cdlab/qpf/settings.hpp"

#include <string>

namespace cdlab::qpf {

namespace {

constexpr const core::KeyDecl* kKeys[] = {&keys::beta,
                                          &keys::initial_weight,
                                          &keys::violation_tolerance,
                                          &keys::weight_growth,
                                          &keys::weight_cap,
                                          &keys::max_resolves,
                                          &keys::max_newton_iterations,
                                          &keys::boundary_tolerance,
                                          &keys::lambda_factor,
                                          &keys::alpha};

}  // namespace

core::KeyDecls settings_keys() { return kKeys; }

void QpfSettings::validate() const {
  core::check_setting(keys::beta, beta);
  core::check_setting(keys::initial_weight, initial_weight);
  core::check_setting(keys::violation_tolerance, violation_tolerance);
  core::check_setting(keys::weight_growth, weight_growth);
  core::check_setting(keys::weight_cap, weight_cap);
  if (weight_cap < initial_weight)
    throw core::SettingError("weight_cap",
                             "must be >= initial_weight = " + core::format_number(initial_weight) +
                                 ", got " + core::format_number(weight_cap));
  core::check_setting(keys::max_resolves, std::int64_t{max_resolves});
  core::check_setting(keys::max_newton_iterations, std::int64_t{max_newton_iterations});
  core::check_setting(keys::boundary_tolerance, boundary_tolerance);
  core::require_positive("sample_time", sample_time);
  core::check_setting(keys::lambda_factor, lambda_factor);
  if (alpha) core::check_setting(keys::alpha, *alpha);
}

QpfSettings settings_from(const core::SettingsTable& t, double sample_time) {
  // Each declaration bounds its integer to int.
  auto read_int = [&t](const core::KeyDecl& k) { return static_cast<int>(t.integer(k)); };
  QpfSettings s;
  s.beta = t.number(keys::beta);
  s.initial_weight = t.number(keys::initial_weight);
  s.violation_tolerance = t.number(keys::violation_tolerance);
  s.weight_growth = t.number(keys::weight_growth);
  s.weight_cap = t.number(keys::weight_cap);
  s.max_resolves = read_int(keys::max_resolves);
  s.max_newton_iterations = read_int(keys::max_newton_iterations);
  s.boundary_tolerance = t.number(keys::boundary_tolerance);
  s.sample_time = sample_time;
  s.lambda_factor = t.number(keys::lambda_factor);
  if (t.has(std::string(keys::alpha.leaf()))) s.alpha = t.number(keys::alpha);
  s.validate();
  return s;
}

}  // namespace cdlab::qpf
