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

#include <climits>
#include <optional>

#include "cdlab/core/settings_table.hpp"

namespace cdlab::qpf {

// Each [controllers.NAME] setting of kind "qpf", declared once: settings_from() reads it
// through its declaration, the struct below takes its default, validate() its bounds, and
// docs/SCENARIO.md and `cdlab schema` print it.
// clang-format off
namespace keys {
using enum core::KeyType;
inline constexpr core::KeyDecl beta{.path = "beta", .type = number,
    .doc = "Move penalty: keeps the Hessian positive definite when G_m is near singular.",
    .default_number = 1e-6, .lo = 0, .lo_open = true, .unit = "(profile / actuator units)^2"};
inline constexpr core::KeyDecl initial_weight{.path = "initial_weight", .type = number,
    .doc = "Initial penalty weight rho_0 of every constraint row (after start / new rows).",
    .default_number = 1.0, .lo = 0, .lo_open = true};
inline constexpr core::KeyDecl violation_tolerance{.path = "violation_tolerance",
    .type = number, .doc = "A row a_j u* - b_j above this is violated and its weight grows.",
    .default_number = 1e-4, .lo = 0};
inline constexpr core::KeyDecl weight_growth{.path = "weight_growth", .type = number,
    .doc = "Growth factor of violated rows' weights after a solve.", .default_number = 10.0,
    .lo = 1, .lo_open = true};
inline constexpr core::KeyDecl weight_cap{.path = "weight_cap", .type = number,
    .doc = "No weight grows beyond this cap (>= initial_weight).", .default_number = 1e8};
inline constexpr core::KeyDecl max_resolves{.path = "max_resolves", .type = integer,
    .doc = "Re-solves per scan after weight growth; the weights persist to the next scan.",
    .default_number = 12, .lo = 0, .hi = INT_MAX};
inline constexpr core::KeyDecl max_newton_iterations{.path = "max_newton_iterations",
    .type = integer, .doc = "Newton (active-set) steps per solve, one Cholesky each.",
    .default_number = 50, .lo = 1, .hi = INT_MAX};
inline constexpr core::KeyDecl boundary_tolerance{.path = "boundary_tolerance", .type = number,
    .doc = "Active-set changes within this distance of a bound (relative to 1 + |b_j|) do not "
           "count.", .default_number = 1e-12, .lo = 0};
inline constexpr core::KeyDecl lambda_factor{.path = "lambda_factor", .type = number,
    .doc = "The move filter's time constant is lambda_factor * theta + tau.",
    .default_number = 1.7, .lo = 0};
inline constexpr core::KeyDecl alpha{.path = "alpha", .type = number,
    .doc = "Move filter u_{k+1} = u_k + alpha (u* - u_k); absent: from the model at set_model().",
    .default_text = "1 - exp(-Ts / (lambda_factor theta + tau))", .lo = 0, .hi = 1,
    .lo_open = true, .interval_message = true};
}  // namespace keys
// clang-format on

/// Every setting of kind "qpf", in the order docs print them (the registry exposes them).
core::KeyDecls settings_keys();

struct QpfSettings {
  /// Move penalty beta > 0: keeps the Hessian positive definite when G_m is near singular.
  double beta = keys::beta.default_number;
  /// Initial penalty weight rho_0 > 0 of every constraint row (after start / new rows).
  double initial_weight = keys::initial_weight.default_number;
  /// A row a_j u* - b_j above this is "violated" and its weight grows.
  double violation_tolerance = keys::violation_tolerance.default_number;
  /// Weight growth factor (> 1) applied to violated rows after a solve.
  double weight_growth = keys::weight_growth.default_number;
  /// No weight grows beyond this cap (>= initial_weight).
  double weight_cap = keys::weight_cap.default_number;
  /// Re-solves per scan after weight growth (>= 0); the weights persist to the next scan.
  int max_resolves = static_cast<int>(keys::max_resolves.default_number);
  /// Newton (active-set) steps per solve, each one Cholesky factorisation (>= 1).
  int max_newton_iterations = static_cast<int>(keys::max_newton_iterations.default_number);
  /// Rows whose activity differs between two Newton iterates only within this distance of
  /// their bound (relative to 1 + |b_j|) do not count as an active-set change: the two
  /// quadratics agree there to rounding, so the iterate is already the minimiser.
  double boundary_tolerance = keys::boundary_tolerance.default_number;
  /// Sample time Ts (> 0) of the scans.
  double sample_time = 0.1;
  /// The move filter's closed-loop time constant is lambda_factor * theta + tau, so the QPF
  /// is as fast as the SVD controller with lambda = 1.7 theta (docs/DESIGN.md §6).
  double lambda_factor = keys::lambda_factor.default_number;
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
