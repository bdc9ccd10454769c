#pragma once
// Settings of the loop-shaping controller: the keys of a scenario's [controllers.NAME] table
// of kind "loopshaping", one field per key with the same name. The rule they tune is
// described in loopshaping_controller.hpp.
//
// Units: times in the scenario's time unit; spatial frequencies nu in cycles per actuator
// spacing (0 = the mean, 0.5 = the Nyquist frequency of the actuator array); gains and
// ratios dimensionless.

#include <climits>

#include "cdlab/core/settings_table.hpp"

namespace cdlab::loopshaping {

// Each [controllers.NAME] setting of kind "loopshaping", declared once: settings_from() reads
// it through its declaration, the struct below takes its default, validate() its bounds, and
// docs/SCENARIO.md and `cdlab schema` print it.
// clang-format off
namespace keys {
using enum core::KeyType;
inline constexpr char kCycles[] = "cycles per actuator spacing";
inline constexpr core::KeyDecl lambda_factor{.path = "lambda_factor", .type = number,
    .doc = "Base closed-loop time constant lambda_0 = max(lambda_factor * theta, lambda_floor).",
    .default_number = 1.7, .lo = 0};
inline constexpr core::KeyDecl lambda_floor{.path = "lambda_floor", .type = number,
    .doc = "Lower bound on lambda_0 (for theta = 0); 0: one sample time.",
    .default_number = 0.0, .lo = 0, .unit = "time units"};
inline constexpr core::KeyDecl spatial_bandwidth{.path = "spatial_bandwidth", .type = number,
    .doc = "Spatial bandwidth nu_b: modes at or above it are left alone; 0: automatic.",
    .default_number = 0.0, .lo = 0, .hi = 1, .interval_message = true, .unit = kCycles};
inline constexpr core::KeyDecl rolloff_width{.path = "rolloff_width", .type = number,
    .doc = "Raised-cosine roll-off width as a fraction of nu_b.", .default_number = 0.5,
    .lo = 0, .hi = 1, .lo_open = true, .interval_message = true};
inline constexpr core::KeyDecl bandwidth_gain_ratio{.path = "bandwidth_gain_ratio",
    .type = number, .doc = "Automatic nu_b: where the gain first falls below this fraction of "
    "the largest.", .default_number = 0.02, .lo = 0, .hi = 1, .lo_open = true, .hi_open = true,
    .interval_message = true};
inline constexpr core::KeyDecl min_relative_gain{.path = "min_relative_gain", .type = number,
    .doc = "Modes with |gain| below this fraction of the largest are left alone.",
    .default_number = 1e-3, .lo = 0, .hi = 1, .hi_open = true, .interval_message = true};
inline constexpr core::KeyDecl gain_margin{.path = "gain_margin", .type = number,
    .doc = "Required gain margin of every controlled mode against |gain| + radius.",
    .default_number = 2.0, .lo = 1, .lo_open = true};
inline constexpr core::KeyDecl fourier_min_n{.path = "fourier_min_n", .type = integer,
    .doc = "A circulant model uses FFTW from this n on, dense products below it.",
    .default_number = 64, .lo = 1, .hi = INT_MAX, .unit = "lanes"};
}  // namespace keys
// clang-format on

/// Every setting of kind "loopshaping", in the order docs print them (the registry exposes
/// them).
core::KeyDecls settings_keys();

struct LoopShapingSettings {
  /// Base closed-loop time constant lambda_0 = max(lambda_factor * theta, floor): the fastest
  /// any mode is asked to be (Featherstone & Braatz's lambda >= 1.7 theta). >= 0.
  double lambda_factor = keys::lambda_factor.default_number;
  /// Absolute lower bound on lambda_0 (time units), for theta = 0; 0 means one sample time.
  double lambda_floor = keys::lambda_floor.default_number;
  /// Spatial bandwidth nu_b (cycles per actuator spacing): modes with nu >= nu_b are left
  /// alone. 0 = automatic (bandwidth_gain_ratio). In [0, 1].
  double spatial_bandwidth = keys::spatial_bandwidth.default_number;
  /// Width of the raised-cosine roll-off as a fraction of nu_b: the spatial filter is 1 up to
  /// (1 - rolloff_width) nu_b and falls smoothly to 0 at nu_b. In (0, 1].
  double rolloff_width = keys::rolloff_width.default_number;
  /// Automatic nu_b: the spatial frequency at which the model gain, relative to the largest
  /// |gain|, first falls below this ratio (interpolated in log gain). In (0, 1).
  double bandwidth_gain_ratio = keys::bandwidth_gain_ratio.default_number;
  /// Modes whose |gain| is below this fraction of the largest |gain| are left alone whatever
  /// the bandwidth (caps the controller's input amplification at 1 / (ratio * max|gain|)).
  /// In [0, 1).
  double min_relative_gain = keys::min_relative_gain.default_number;
  /// Required gain margin of every controlled mode against the upper end of its 95% gain
  /// interval, |gain| + radius. > 1.
  double gain_margin = keys::gain_margin.default_number;
  /// A circulant model uses FFTW (core::RealFourierTransform) from this n on and dense
  /// products with R below it (FFTW's plans for some small sizes allocate in execute). >= 1.
  int fourier_min_n = static_cast<int>(keys::fourier_min_n.default_number);

  /// Throws core::SettingError whose key() is the offending field's (= table key's) name.
  void validate() const;
};

/// Reads every field by its name from `t` with the in-class default as fallback, then
/// validate(). Keys it does not know are left unread (t.unread(); the registry refuses them).
LoopShapingSettings settings_from(const core::SettingsTable& t);

}  // namespace cdlab::loopshaping
