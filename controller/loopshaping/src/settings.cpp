#include "cdlab/loopshaping/settings.hpp"

#include <climits>

namespace cdlab::loopshaping {

namespace {

void require_below(const char* key, double value, double bound) {
  if (value >= bound)
    throw core::SettingError(
        key, "must be < " + core::format_number(bound) + ", got " + core::format_number(value));
}

}  // namespace

void LoopShapingSettings::validate() const {
  core::require_non_negative("lambda_factor", lambda_factor);
  core::require_non_negative("lambda_floor", lambda_floor);
  core::require_in("spatial_bandwidth", spatial_bandwidth, 0.0, 1.0);
  core::require_in("rolloff_width", rolloff_width, 0.0, 1.0);
  core::require_greater("rolloff_width", rolloff_width, 0.0);
  core::require_greater("bandwidth_gain_ratio", bandwidth_gain_ratio, 0.0);
  require_below("bandwidth_gain_ratio", bandwidth_gain_ratio, 1.0);
  core::require_non_negative("min_relative_gain", min_relative_gain);
  require_below("min_relative_gain", min_relative_gain, 1.0);
  core::require_greater("gain_margin", gain_margin, 1.0);
  core::require_at_least("fourier_min_n", fourier_min_n, 1);
}

LoopShapingSettings settings_from(const core::SettingsTable& t) {
  LoopShapingSettings s;
  s.lambda_factor = t.number("lambda_factor", s.lambda_factor);
  s.lambda_floor = t.number("lambda_floor", s.lambda_floor);
  s.spatial_bandwidth = t.number("spatial_bandwidth", s.spatial_bandwidth);
  s.rolloff_width = t.number("rolloff_width", s.rolloff_width);
  s.bandwidth_gain_ratio = t.number("bandwidth_gain_ratio", s.bandwidth_gain_ratio);
  s.min_relative_gain = t.number("min_relative_gain", s.min_relative_gain);
  s.gain_margin = t.number("gain_margin", s.gain_margin);
  s.fourier_min_n = static_cast<int>(t.integer("fourier_min_n", s.fourier_min_n, INT_MIN, INT_MAX));
  s.validate();
  return s;
}

}  // namespace cdlab::loopshaping
