#pragma once
// First-order-plus-dead-time fit of tau and theta from the recorded step responses
// (docs/DESIGN.md §4, paper Eq. 7: g(s) = e^{-theta s} / (tau s + 1), g(0) = 1).
//
// Model of point i of test s at time t after the step (t = t_k - t_step, continuous in theta,
// so a dead time between samples is recovered), superposing every earlier step of the
// sequence (up at t_step', down at t_return' of each earlier test s') because their tails
// (e^-8 of the step at the default wait) are still decaying when test s starts:
//     y_si(t) = g [K_si h(t) + sum_{s' < s} K_s'i (h(t + t_step - t_step') - h(t + t_step -
//     t_return'))] h(t) = 0 for t <= theta,  1 - exp(-(t - theta) / tau) for t > theta
// K_si = (G(c_hat) u_s)_i, the steady state predicted by the parameter fit (it averages all
// scans, so it is less noisy than dividing each point by its own last sample). Only points
// with |K_si| >= point_fraction * max |K| are used (the bumped actuators and their strongest
// neighbours). g, a common gain factor, absorbs the small bias of a scan taken before full
// steady state (e^-8 at the default wait). Method: Levenberg-Marquardt on (g, tau, theta)
// with analytic derivatives (h is continuous in theta, its derivative jumps at t = theta),
// started from the two-point method on the K-weighted mean response z(t):
// tau0 = 1.5 (t_63 - t_28), theta0 = t_63 - tau0 (Smith's method).
// Precision: at sigma_v = 0.2 the paper-5x5 plan (5 tests, 5 points) determines theta to
// about 0.033 and tau to 0.05 time units (1 sd); blown-film-45 to about 0.018 and 0.03.

#include <Eigen/Dense>
#include <string>

#include "cdlab/core/structure.hpp"
#include "cdlab/identifier/bump_test_runner.hpp"

namespace cdlab::ident {

struct DynamicsFitSettings {
  double point_fraction = 0.5;  ///< use points with |K| >= fraction * max |K|, 0 < f <= 1
  int max_iterations = 100;
  double tolerance = 1e-12;  ///< stop when the relative step in (g, tau, theta) is below this
  double min_tau = 1e-6;     ///< keeps tau positive during the iteration (time units)
  void validate() const;
};

enum class DynamicsStatus { ok, no_response, not_converged };
const char* to_string(DynamicsStatus status);

struct DynamicsFit {
  DynamicsStatus status = DynamicsStatus::ok;
  std::string message;
  double tau = 1.0;          ///< time units
  double theta = 1.0;        ///< time units
  double gain_factor = 1.0;  ///< g
  double tau0 = 1.0;         ///< two-point starting values
  double theta0 = 1.0;
  double rms_residual = 0.0;
  /// Standard errors from s^2 (J^T J)^-1 at the optimum, s^2 = RSS / (points - 3): how well
  /// the data determine tau and theta (their spread over repeated experiments).
  double tau_sd = 0.0;
  double theta_sd = 0.0;
  int points = 0;  ///< response samples used
  int iterations = 0;
};

/// steady_state: one predicted steady-state profile K_s per response (same order).
DynamicsFit fit_dynamics(const std::vector<StepResponse>& responses,
                         const std::vector<Eigen::VectorXd>& steady_state,
                         const DynamicsFitSettings& settings);
/// Same with K_s = G(c) u_s.
DynamicsFit fit_dynamics(const std::vector<StepResponse>& responses,
                         const core::Structure& structure, const Eigen::VectorXd& c,
                         const DynamicsFitSettings& settings);

}  // namespace cdlab::ident
