#pragma once
// Settings of the SVD controller (docs/DESIGN.md §5, paper Eqs. 10, 18). Plain struct with the
// defaults of the paper's study; validate() once before use.
//
// The settings of a scenario's [controllers.NAME] table (kind "svd") are declared once in
// svd::keys below (name, type, default, bounds or choices, unit, doc): settings_from() reads
// each field through its declaration (InputWeight flattened to input_weight_k, _a, _b, _c),
// the struct takes its defaults from it, validate() checks its bounds, and docs/SCENARIO.md
// and `cdlab schema` print it. sample_time comes from the plant; setpoint is no table setting.
//
// Units: times (sample_time, lambda_floor, tracking_time) in the time unit of the scenario,
// frequencies in rad per time unit. lambda is the IMC filter time constant of Eq. 10.

#include <Eigen/Dense>
#include <climits>
#include <string_view>

#include "cdlab/core/settings_table.hpp"

namespace cdlab::svd {

// clang-format off
namespace keys {
using enum core::KeyType;
inline constexpr std::string_view kGainPaths[] = {"process_dynamics", "static_gain"};
inline constexpr std::string_view kAntiWindups[] = {"back_calculation", "none"};
inline constexpr char kTime[] = "time units";
inline constexpr char kFrequency[] = "rad per time unit";

inline constexpr core::KeyDecl lambda_min_factor{.path = "lambda_min_factor", .type = number,
    .doc = "Lower bound lambda >= lambda_min_factor * theta (Morari-Zafiriou).",
    .default_number = 1.7, .lo = 0};
inline constexpr core::KeyDecl lambda_floor{.path = "lambda_floor", .type = number,
    .doc = "Absolute lower bound on lambda (matters when theta = 0).", .default_number = 1e-3,
    .lo = 0, .lo_open = true, .unit = kTime};
inline constexpr core::KeyDecl lambda_max_factor{.path = "lambda_max_factor", .type = number,
    .doc = "The design gives up when lambda > lambda_max_factor * (tau + theta).",
    .default_number = 1e3, .lo = 0, .lo_open = true};
inline constexpr core::KeyDecl lambda_rel_tol{.path = "lambda_rel_tol", .type = number,
    .doc = "The bisection on lambda stops when (hi - lo) <= lambda_rel_tol * hi.",
    .default_number = 1e-4, .lo = 0, .hi = 1, .lo_open = true, .hi_open = true,
    .interval_message = true};
inline constexpr core::KeyDecl mu_target{.path = "mu_target", .type = number,
    .doc = "Robust stability: sup_w mu_i(w) <= mu_target - mu_margin.", .default_number = 1.0,
    .lo = 0, .lo_open = true};
inline constexpr core::KeyDecl mu_margin{.path = "mu_margin", .type = number,
    .doc = "Margin below mu_target that stays clear of rounding (< mu_target).",
    .default_number = 1e-6, .lo = 0};
inline constexpr core::KeyDecl input_weight_k{.path = "input_weight_k", .type = number,
    .doc = "Input uncertainty weight W_I(s) = k (a s + 1) / (b s + c): k.", .default_number = 0.3,
    .lo = 0};
inline constexpr core::KeyDecl input_weight_a{.path = "input_weight_a", .type = number,
    .doc = "W_I(s): a.", .default_number = 0.1, .lo = 0, .unit = kTime};
inline constexpr core::KeyDecl input_weight_b{.path = "input_weight_b", .type = number,
    .doc = "W_I(s): b.", .default_number = 0.02, .lo = 0, .unit = kTime};
inline constexpr core::KeyDecl input_weight_c{.path = "input_weight_c", .type = number,
    .doc = "W_I(s): c.", .default_number = 3.0, .lo = 0, .lo_open = true};
inline constexpr core::KeyDecl gain_path{.path = "gain_path", .type = string,
    .doc = "Where Eq. 18's gain uncertainty sits: through the process dynamics, or static.",
    .default_text = "\"process_dynamics\"", .choices = kGainPaths};
inline constexpr core::KeyDecl omega_min{.path = "omega_min", .type = number,
    .doc = "Lowest frequency of the sup_w grid.", .default_number = 1e-4, .lo = 0,
    .lo_open = true, .unit = kFrequency};
inline constexpr core::KeyDecl omega_max{.path = "omega_max", .type = number,
    .doc = "Highest frequency of the sup_w grid (> omega_min).", .default_number = 1e4, .lo = 0,
    .lo_open = true, .unit = kFrequency};
inline constexpr core::KeyDecl points_per_decade{.path = "points_per_decade", .type = integer,
    .doc = "Log-spaced grid points per decade of frequency.", .default_number = 40, .lo = 2,
    .hi = INT_MAX};
inline constexpr core::KeyDecl omega_rel_tol{.path = "omega_rel_tol", .type = number,
    .doc = "Golden-section refinement tolerance on log10(omega) around the grid's peak.",
    .default_number = 1e-7, .lo = 0, .hi = 0.1, .lo_open = true, .interval_message = true};
inline constexpr core::KeyDecl anti_windup{.path = "anti_windup", .type = string,
    .doc = "Modal anti-windup on limited samples: back-calculation, or none (tests of windup).",
    .default_text = "\"back_calculation\"", .choices = kAntiWindups};
inline constexpr core::KeyDecl tracking_time{.path = "tracking_time", .type = number,
    .doc = "Back-calculation tracking time T_t; <= 0: sqrt(tau_I tau_D), never below Ts.",
    .default_number = 0.0, .unit = kTime};
inline constexpr core::KeyDecl fourier_min_n{.path = "fourier_min_n", .type = integer,
    .doc = "A circulant model uses FFTW from this n on, dense products below it.",
    .default_number = 64, .lo = 1, .hi = INT_MAX, .unit = "lanes"};
}  // namespace keys
// clang-format on

/// Every setting of kind "svd", in the order docs print them (the registry exposes them).
core::KeyDecls settings_keys();

/// Actuator (input) uncertainty weight W_I(s) = k (a s + 1) / (b s + c) (paper: 0.3 (0.1 s + 1)
/// / (0.02 s + 3), i.e. 10% at steady state, 150% at high frequency).
struct InputWeight {
  double k = keys::input_weight_k.default_number;
  double a = keys::input_weight_a.default_number;
  double b = keys::input_weight_b.default_number;
  double c = keys::input_weight_c.default_number;
};

/// Where the gain uncertainty of Eq. 18 sits. process_dynamics (docs/DESIGN.md §5): the perturbed
/// gain passes through the process dynamics, Lambda_t(s) = g(s) (Lambda_m(0) + W_Lambda
/// delta). static_gain: Eq. 18 read literally (a 1 in N^i(3,2): the perturbation adds to y
/// without dynamics). Both are kept so the two readings can be compared.
enum class GainPathDynamics { process_dynamics, static_gain };
/// A choice of keys::gain_path (the declaration's order: process_dynamics, static_gain).
constexpr GainPathDynamics gain_path_of(std::string_view v) {
  return v == keys::kGainPaths[1] ? GainPathDynamics::static_gain
                                  : GainPathDynamics::process_dynamics;
}

/// Anti-windup in modal coordinates, used on samples where the plant reports a limited
/// actuator. back_calculation: the integral state of each controlled direction is moved by
/// (Ts / T_t) (m_applied - m_commanded), m = V^T u, so it tracks what the actuators really
/// did. none: integrate regardless (for tests of windup).
enum class AntiWindup { back_calculation, none };
/// A choice of keys::anti_windup (the declaration's order: back_calculation, none).
constexpr AntiWindup anti_windup_of(std::string_view v) {
  return v == keys::kAntiWindups[1] ? AntiWindup::none : AntiWindup::back_calculation;
}

struct SvdSettings {
  double sample_time = 0.1;  ///< Ts, time units
  double lambda_min_factor = keys::lambda_min_factor.default_number;
  double lambda_floor = keys::lambda_floor.default_number;
  double lambda_max_factor = keys::lambda_max_factor.default_number;
  double lambda_rel_tol = keys::lambda_rel_tol.default_number;
  /// Robust stability test: sup_w mu_i(w) <= mu_target - mu_margin (strict "< 1" with a
  /// margin that stays clear of rounding).
  double mu_target = keys::mu_target.default_number;
  double mu_margin = keys::mu_margin.default_number;
  InputWeight input_weight{};
  GainPathDynamics gain_path = gain_path_of(core::default_string(keys::gain_path));
  /// Frequency grid for sup_w: log-spaced, then a golden-section refinement around the
  /// largest grid value.
  double omega_min = keys::omega_min.default_number;
  double omega_max = keys::omega_max.default_number;
  int points_per_decade = static_cast<int>(keys::points_per_decade.default_number);
  double omega_rel_tol = keys::omega_rel_tol.default_number;
  AntiWindup anti_windup = anti_windup_of(core::default_string(keys::anti_windup));
  /// Back-calculation tracking time T_t; <= 0 means sqrt(tau_I tau_D) (Astrom-Hagglund),
  /// never below Ts (so one sample moves the state by at most the full difference).
  double tracking_time = keys::tracking_time.default_number;
  /// A circulant uses core::RealFourierTransform (O(n log n)) from this n on and dense
  /// products with R below it: at small n the dense product is as fast, and FFTW's plans for
  /// some sizes (e.g. 27, 45, 135) allocate inside fftw_execute, which step() must not do.
  int fourier_min_n = static_cast<int>(keys::fourier_min_n.default_number);
  /// Setpoint profile r (length n); empty means r = 0 (flat profile, the paper's case).
  Eigen::VectorXd setpoint;

  /// Throws core::SettingError (a std::invalid_argument) whose key() is the field's name
  /// (the table key: "input_weight_k" for input_weight.k), with the offending value.
  void validate() const;
};

/// The settings of a [controllers.NAME] table: each field read by its name with the in-class
/// default as fallback (gain_path = "process_dynamics" | "static_gain", anti_windup =
/// "back_calculation" | "none"), sample_time as given (the plant's, never a table key), then
/// validate(). Throws core::SettingError naming the key. Keys it does not know stay in
/// t.unread().
SvdSettings settings_from(const core::SettingsTable& t, double sample_time);

}  // namespace cdlab::svd
