#pragma once
// Settings of the loop-shaping controller: the keys of a scenario's [controllers.NAME] table
// of kind "loopshaping", one field per key with the same name. The rule they tune is
// described in loopshaping_controller.hpp.
//
// Units: times in the scenario's time unit; spatial frequencies nu in cycles per actuator
// spacing (0 = the mean, 0.5 = the Nyquist frequency of the actuator array); gains and
// ratios dimensionless.

#include "cdlab/core/settings_table.hpp"

namespace cdlab::loopshaping {

struct LoopShapingSettings {
  /// Base closed-loop time constant lambda_0 = max(lambda_factor * theta, floor): the fastest
  /// any mode is asked to be (Featherstone & Braatz's lambda >= 1.7 theta). >= 0.
  double lambda_factor = 1.7;
  /// Absolute lower bound on lambda_0 (time units), for theta = 0; 0 means one sample time.
  double lambda_floor = 0.0;
  /// Spatial bandwidth nu_b (cycles per actuator spacing): modes with nu >= nu_b are left
  /// alone. 0 = automatic (bandwidth_gain_ratio). In [0, 1].
  double spatial_bandwidth = 0.0;
  /// Width of the raised-cosine roll-off as a fraction of nu_b: the spatial filter is 1 up to
  /// (1 - rolloff_width) nu_b and falls smoothly to 0 at nu_b. In (0, 1].
  double rolloff_width = 0.5;
  /// Automatic nu_b: the spatial frequency at which the model gain, relative to the largest
  /// |gain|, first falls below this ratio (interpolated in log gain). In (0, 1).
  double bandwidth_gain_ratio = 0.02;
  /// Modes whose |gain| is below this fraction of the largest |gain| are left alone whatever
  /// the bandwidth (caps the controller's input amplification at 1 / (ratio * max|gain|)).
  /// In [0, 1).
  double min_relative_gain = 1e-3;
  /// Required gain margin of every controlled mode against the upper end of its 95% gain
  /// interval, |gain| + radius. > 1.
  double gain_margin = 2.0;
  /// A circulant model uses FFTW (core::RealFourierTransform) from this n on and dense
  /// products with R below it (FFTW's plans for some small sizes allocate in execute). >= 1.
  int fourier_min_n = 64;

  /// Throws core::SettingError whose key() is the offending field's (= table key's) name.
  void validate() const;
};

/// Reads every field by its name from `t` with the in-class default as fallback, then
/// validate(). Keys it does not know are left unread (t.unread(); the registry refuses them).
LoopShapingSettings settings_from(const core::SettingsTable& t);

}  // namespace cdlab::loopshaping
