#pragma once
// Spatial-frequency (two-dimensional) loop shaping, a core::ControllerCore written only
// against the plug-in SDK (cdlab_core and Eigen).
//
// Source and what is ours. The structure follows the industrial line of Stewart, Gorinevsky
// and Dumont: "Feedback controller design for a spatially distributed system: the paper
// machine problem", IEEE TCST 11(5):612-628, 2003, and "Two-dimensional loop shaping",
// Automatica 39(5):779-792, 2003 (G. E. Stewart's UBC thesis, 2000): the controller is a
// spatial filter times a temporal controller, analysed and tuned per spatial frequency from
// the identified model, so that the spatial and the dynamical bandwidth of the loop respect
// the limits set by the process and its model uncertainty. Only the abstracts of these papers
// could be consulted while writing this controller, so their exact controller equations are
// NOT reproduced; the rule below is our own, in that spirit, built from standard pieces:
// IMC/SIMC PI tuning of a first-order-plus-dead-time mode (Rivera, Morari & Skogestad 1986;
// Skogestad, J. Process Control 13:291-309, 2003), Featherstone & Braatz (1997)'s
// lambda >= 1.7 theta and their Theorem 1 (integral action on a mode whose gain sign is wrong
// is unstable, so such modes are left alone). Our choices: the raised-cosine roll-off, the
// automatic bandwidth from a gain ratio, the gain-margin cap, the minimum relative gain, and
// the spatial frequency of non-circulant directions (design.hpp).
//
// Model (process_model.hpp): per mode i (a spatial frequency k of a circulant, or a
// direction), y_i = g_i e^{-theta s} / (tau s + 1) u_i, with the 95% interval g_i +- r_i.
// Spatial frequency nu_i in cycles per actuator spacing: k / n for a circulant.
//
// Rule (units: time in the scenario's unit, nu in cycles per actuator spacing):
//   1. Base closed-loop time constant  lambda_0 = max(lambda_factor theta, lambda_floor)
//      (lambda_floor = 0 means Ts).
//   2. Temporal PI of mode i, IMC for FOPDT with the delay's first-order approximation:
//          kp_i = h_i tau / (g_i (lambda_0 + theta)),   ki_i = kp_i / tau_I,   tau_I = tau
//      kp in actuator units per profile unit, ki per time unit more (tau_I = tau, not
//      SIMC's min(tau, 4(lambda+theta)): CD disturbances enter at the output). The nominal loop is
//      h_i e^{-theta s} / ((lambda_0 + theta) s), so the mode's closed-loop time constant is
//      lambda_i = (lambda_0 + theta) / h_i - theta >= lambda_0
//      >= lambda_factor theta, because 0 <= h_i <= 1.
//   3. Spatial filter h_i = min(S(nu_i), GM_0 / (gain_margin (1 + r_i/|g_i|))) for a mode
//      that is controlled, else 0:
//      - S is a raised cosine: 1 for nu <= (1 - w) nu_b, (1 + cos(pi (nu - nu_p)/(nu_b -
//        nu_p)))/2 between, 0 from nu_b on (w = rolloff_width, nu_p = (1 - w) nu_b). The
//        spatial bandwidth nu_b is `spatial_bandwidth`, or (0 = automatic) the frequency at
//        which |g(nu)| / max|g| first falls below bandwidth_gain_ratio (log interpolation
//        between neighbouring modes; 1 when no mode does).
//      - GM_0 is the gain margin of the exact sampled loop at h = 1 (design.hpp); the cap
//        keeps the gain margin >= gain_margin even if the true gain sits at the upper end
//        |g_i| + r_i of its interval (the lower end only slows the mode down).
//      - Left alone (h = 0): a mode whose sign is not known (confident false, or |g| <= r:
//        Theorem 1), whose |g| < min_relative_gain max|g|, or with nu >= nu_b.
//   Controller: K(s) = V diag(h) diag(c_i(s)) U^T, the spatial filter V diag(h) U^T times
//   the temporal PI c_i(s) = tau / (g_i (lambda_0 + theta)) (1 + 1 / (tau s)) of each mode.
//
// Runtime, sample k (velocity form, no allocation; the transforms are core::ModalBasis's:
// O(n log n) for a circulant with n >= fourier_min_n through FFTW, dense products otherwise):
//     e_k   = U^T (-y_k)                         (modal error, flat setpoint)
//     m_a   = V^T u_applied                      (the input the plant really applied)
//     m_k   = m_a + kp o (e_k - e_{k-1}) + ki Ts o e_k
//     u_k   = V m_k
// Anti-windup: each increment starts from the applied input, so a clipped or projected
// actuator never lets the integral run on; modes left alone keep their applied component.
// start(u_applied) sets e_{k-1} = 0, so with zero error the first command is u_applied
// (bumpless; a non-zero error at take-over gets the proportional step kp e_0). A new model
// while running keeps running: the last error is re-expressed in the new directions.

#include <Eigen/Dense>
#include <optional>
#include <string>

#include "cdlab/core/controller.hpp"
#include "cdlab/core/modal_basis.hpp"
#include "cdlab/loopshaping/design.hpp"
#include "cdlab/loopshaping/settings.hpp"

namespace cdlab::loopshaping {

class LoopShapingController final : public core::ControllerCore {
 public:
  /// The plug-in constructor: settings_from(ctx.settings) (core::SettingError naming the
  /// key), then n and Ts from the context (std::invalid_argument when Ts <= 0 or n < 0;
  /// n = 0 means "the model's n").
  explicit LoopShapingController(const core::ControllerContext& ctx);
  /// Validates the settings (core::SettingError) and Ts (std::invalid_argument).
  LoopShapingController(LoopShapingSettings settings, int n, double sample_time);

  std::string name() const override { return "loopshaping"; }
  /// Throws std::invalid_argument (model.n != n, bad model); the old design stays.
  void set_model(const core::ProcessModel& model) override;
  bool has_model() const override { return design_.has_value(); }
  /// Throws std::logic_error without a model, std::invalid_argument for a wrong length.
  void start(const Eigen::VectorXd& u_applied) override;
  /// Throws std::logic_error before start(), std::invalid_argument for wrong lengths.
  core::ControllerStepInfo step(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied,
                                const Eigen::Ref<const Eigen::VectorX<bool>>& limited,
                                Eigen::Ref<Eigen::VectorXd> u_next) override;
  /// Facts (empty before a model). Per mode (circulant: k = 0..n/2; else per direction):
  /// spatial_frequency, gain, gain_radius, spatial_filter (h), kp, ki (h included),
  /// closed_loop_time_constant and gain_margin (0 for a mode left alone), mode_status.
  /// Scalars: controlled_modes, controlled_directions, spatial_bandwidth (text automatic or
  /// set), lambda (lambda_0), integral_time, nominal_gain_margin, model_version and the
  /// tuning parameters lambda_factor, rolloff_width, bandwidth_gain_ratio,
  /// min_relative_gain, gain_margin_required.
  core::DesignReport design_report() const override;

  bool running() const { return running_; }
  const LoopShapingSettings& settings() const { return settings_; }
  double sample_time() const { return ts_; }
  /// The design in force (std::logic_error without a model).
  const LoopShapingDesign& design() const;
  /// Modal command m_k last produced (V^T u_k), length n.
  const Eigen::VectorXd& modal_command() const { return m_cmd_; }

 private:
  void install(LoopShapingDesign design, core::ModalBasis basis);

  LoopShapingSettings settings_;
  int n_ = 0;
  double ts_ = 0.0;
  std::optional<LoopShapingDesign> design_;
  core::ModalBasis basis_;                       // of the model design_ was made for
  Eigen::ArrayXd kp_, ki_ts_;                    // per column, zero when left alone
  Eigen::ArrayXd e_prev_;                        // modal error of the last sample
  Eigen::VectorXd e_, e_m_, m_applied_, m_cmd_;  // workspaces
  bool running_ = false;
};

}  // namespace cdlab::loopshaping
