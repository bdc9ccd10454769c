#pragma once
// Settings of the quadratic-penalty-function (QPF) controller (docs/DESIGN.md §6; Chen and Wilhelm
// 1986 as we read it). Every number of the method is here with its default (docs/DESIGN.md §6).
//
// Per scan, with measured profile y_k, applied input u_k and model gain G_m:
//     u* = argmin ||y_k + G_m (u - u_k)||^2 + beta ||u - u_k||^2
//                 + sum_j rho_j max(0, a_j u - b_j)^2
//     u_{k+1} = u_k + alpha (u* - u_k)
// Units: u in actuator units, y in profile units, beta in (profile/actuator)^2, rho_j in
// profile^2 per (row unit)^2, times in the scenario's time unit.

#include <optional>

#include "cdlab/core/settings_table.hpp"

namespace cdlab::qpf {

struct QpfSettings {
  /// Move penalty beta > 0: keeps the Hessian positive definite when G_m is near singular.
  double beta = 1e-6;
  /// Initial penalty weight rho_0 > 0 of every constraint row (after start / new rows).
  double initial_weight = 1.0;
  /// A row a_j u* - b_j above this is "violated" and its weight grows.
  double violation_tolerance = 1e-4;
  /// Weight growth factor (> 1) applied to violated rows after a solve.
  double weight_growth = 10.0;
  /// No weight grows beyond this cap (>= initial_weight).
  double weight_cap = 1e8;
  /// Re-solves per scan after weight growth (>= 0); the weights persist to the next scan.
  int max_resolves = 12;
  /// Newton (active-set) steps per solve, each one Cholesky factorisation (>= 1).
  int max_newton_iterations = 50;
  /// Rows whose activity differs between two Newton iterates only within this distance of
  /// their bound (relative to 1 + |b_j|) do not count as an active-set change: the two
  /// quadratics agree there to rounding, so the iterate is already the minimiser.
  double boundary_tolerance = 1e-12;
  /// Sample time Ts (> 0) of the scans.
  double sample_time = 0.1;
  /// The move filter's closed-loop time constant is lambda_factor * theta + tau, so the QPF
  /// is as fast as the SVD controller with lambda = 1.7 theta (docs/DESIGN.md §6).
  double lambda_factor = 1.7;
  /// Move filter 0 < alpha <= 1. Unset: alpha = 1 - exp(-Ts / (lambda_factor theta + tau))
  /// from the model's tau and theta, recomputed at every set_model().
  std::optional<double> alpha;

  /// Throws core::SettingError (a std::invalid_argument) whose key() is the field's name
  /// (the table key), with the offending value, when any is out of range.
  void validate() const;
};

/// The settings of a [controllers.NAME] table: each field read by its name with the in-class
/// default as fallback (alpha absent: unset, the default formula; present: must be in
/// (0, 1]), sample_time as given (the plant's, never a table key), then validate(). Throws
/// core::SettingError naming the key. Keys it does not know stay in t.unread().
QpfSettings settings_from(const core::SettingsTable& t, double sample_time);

}  // namespace cdlab::qpf
