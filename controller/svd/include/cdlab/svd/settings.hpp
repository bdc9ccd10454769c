#pragma once
// Settings of the SVD controller (docs/DESIGN.md §5, paper Eqs. 10, 18). Plain struct with the
// defaults of the paper's study; validate() once before use.
//
// The settings of a scenario's [controllers.NAME] table (kind "svd") are read by
// settings_from() below: every field by its name (InputWeight flattened to input_weight_k,
// _a, _b, _c), sample_time from the plant, setpoint not a table setting.
//
// Units: times (sample_time, lambda_floor, tracking_time) in the time unit of the scenario,
// frequencies in rad per time unit. lambda is the IMC filter time constant of Eq. 10.

#include <Eigen/Dense>

#include "cdlab/core/settings_table.hpp"

namespace cdlab::svd {

/// Actuator (input) uncertainty weight W_I(s) = k (a s + 1) / (b s + c) (paper: 0.3 (0.1 s + 1)
/// / (0.02 s + 3), i.e. 10% at steady state, 150% at high frequency).
struct InputWeight {
  double k = 0.3;
  double a = 0.1;
  double b = 0.02;
  double c = 3.0;
};

/// Where the gain uncertainty of Eq. 18 sits. process_dynamics (docs/DESIGN.md §5): the perturbed
/// gain passes through the process dynamics, Lambda_t(s) = g(s) (Lambda_m(0) + W_Lambda
/// delta). static_gain: Eq. 18 read literally (a 1 in N^i(3,2): the perturbation adds to y
/// without dynamics). Both are kept so the two readings can be compared.
enum class GainPathDynamics { process_dynamics, static_gain };

/// Anti-windup in modal coordinates, used on samples where the plant reports a limited
/// actuator. back_calculation: the integral state of each controlled direction is moved by
/// (Ts / T_t) (m_applied - m_commanded), m = V^T u, so it tracks what the actuators really
/// did. none: integrate regardless (for tests of windup).
enum class AntiWindup { back_calculation, none };

struct SvdSettings {
  double sample_time = 0.1;        ///< Ts, time units
  double lambda_min_factor = 1.7;  ///< lower bound lambda >= factor * theta (Morari-Zafiriou)
  double lambda_floor = 1e-3;      ///< absolute lower bound on lambda (matters when theta = 0)
  double lambda_max_factor = 1e3;  ///< give up when lambda > factor * (tau + theta)
  double lambda_rel_tol = 1e-4;    ///< bisection stops when (hi - lo) <= tol * hi
  /// Robust stability test: sup_w mu_i(w) <= mu_target - mu_margin (strict "< 1" with a
  /// margin that stays clear of rounding).
  double mu_target = 1.0;
  double mu_margin = 1e-6;
  InputWeight input_weight{};
  GainPathDynamics gain_path = GainPathDynamics::process_dynamics;
  /// Frequency grid for sup_w: log-spaced, then a golden-section refinement around the
  /// largest grid value.
  double omega_min = 1e-4;
  double omega_max = 1e4;
  int points_per_decade = 40;
  double omega_rel_tol = 1e-7;  ///< refinement tolerance on log10(omega)
  AntiWindup anti_windup = AntiWindup::back_calculation;
  /// Back-calculation tracking time T_t; <= 0 means sqrt(tau_I tau_D) (Astrom-Hagglund),
  /// never below Ts (so one sample moves the state by at most the full difference).
  double tracking_time = 0.0;
  /// A circulant uses core::RealFourierTransform (O(n log n)) from this n on and dense
  /// products with R below it: at small n the dense product is as fast, and FFTW's plans for
  /// some sizes (e.g. 27, 45, 135) allocate inside fftw_execute, which step() must not do.
  int fourier_min_n = 64;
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
