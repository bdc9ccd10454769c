#include "cdlab/loopshaping/settings.hpp"

namespace cdlab::loopshaping {

namespace {

constexpr const core::KeyDecl* kKeys[] = {&keys::lambda_factor,        &keys::lambda_floor,
                                          &keys::spatial_bandwidth,    &keys::rolloff_width,
                                          &keys::bandwidth_gain_ratio, &keys::min_relative_gain,
                                          &keys::gain_margin,          &keys::fourier_min_n};

}  // namespace

core::KeyDecls settings_keys() { return kKeys; }

void LoopShapingSettings::validate() const {
  core::check_setting(keys::lambda_factor, lambda_factor);
  core::check_setting(keys::lambda_floor, lambda_floor);
  core::check_setting(keys::spatial_bandwidth, spatial_bandwidth);
  core::check_setting(keys::rolloff_width, rolloff_width);
  core::check_setting(keys::bandwidth_gain_ratio, bandwidth_gain_ratio);
  core::check_setting(keys::min_relative_gain, min_relative_gain);
  core::check_setting(keys::gain_margin, gain_margin);
  core::check_setting(keys::fourier_min_n, std::int64_t{fourier_min_n});
}

LoopShapingSettings settings_from(const core::SettingsTable& t) {
  LoopShapingSettings s;
  s.lambda_factor = t.number(keys::lambda_factor);
  s.lambda_floor = t.number(keys::lambda_floor);
  s.spatial_bandwidth = t.number(keys::spatial_bandwidth);
  s.rolloff_width = t.number(keys::rolloff_width);
  s.bandwidth_gain_ratio = t.number(keys::bandwidth_gain_ratio);
  s.min_relative_gain = t.number(keys::min_relative_gain);
  s.gain_margin = t.number(keys::gain_margin);
  // The declaration bounds it to int.
  s.fourier_min_n = static_cast<int>(t.integer(keys::fourier_min_n));
  s.validate();
  return s;
}

}  // namespace cdlab::loopshaping
