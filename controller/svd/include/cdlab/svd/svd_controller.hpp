#pragma once
// The sampled SVD controller (paper Eqs. 6, 11; docs/DESIGN.md §5), a core::ControllerCore.
//
// Per sample k (lockstep, controller.hpp):
//     e   = r - y_k                        (r = SvdSettings::setpoint, zero by default)
//     e_m = U^T e                          (modal error; R^T through FFTW for a circulant)
//     m_k = per-direction IMC-PID (imc_pid.hpp, Tustin) of e_m; held value if uncontrolled
//     u_k = V m_k                          (position form: m_k is the whole modal input)
// The transforms are core::ModalBasis's (modal_basis.hpp): O(n log n) per sample for a
// circulant with n >= SvdSettings::fourier_min_n (FFTW), O(n^2) dense products otherwise; no
// allocation in step().
//
// Integral state: each direction's integrator x_I,i is its modal input level.
// start(u_applied) sets x_I = V^T u_applied, filter states and past errors to zero, so with
// e = 0 the output stays u_applied (bumpless). Directions not controlled keep their modal
// component of u_applied for good (left alone; their gains are zero).
//
// Anti-windup (SvdSettings::anti_windup = back_calculation): on a sample whose `limited`
// flags show that the plant changed the last command, the applied input's modal components
// m_a = V^T u_applied are compared with the modal command m_{k-1} that was sent, and every
// controlled direction's integrator moves by (Ts / T_t)(m_a,i - m_{k-1},i). In modal
// coordinates a clip of one actuator touches every direction, and back-calculation spreads
// the correction by exactly the amount the limit removed from each direction.
//
// A new model while running is designed first (a failing design keeps the old one) and then
// taken over bumplessly from the last command.

#include <Eigen/Dense>
#include <optional>
#include <string>

#include "cdlab/core/controller.hpp"
#include "cdlab/core/modal_basis.hpp"
#include "cdlab/svd/design.hpp"
#include "cdlab/svd/settings.hpp"

namespace cdlab::svd {

class SvdController final : public core::ControllerCore {
 public:
  /// Validates the settings (core::SettingError, a std::invalid_argument).
  explicit SvdController(SvdSettings settings = {});
  /// The plug-in constructor: settings_from(ctx.settings, ctx.sample_time).
  explicit SvdController(const core::ControllerContext& ctx);

  std::string name() const override { return "svd"; }
  void set_model(const core::ProcessModel& model) override;
  bool has_model() const override { return design_.has_value(); }
  /// Throws std::logic_error without a model, std::invalid_argument for a wrong length.
  void start(const Eigen::VectorXd& u_applied) override;
  /// Throws std::logic_error before start(), std::invalid_argument for wrong lengths.
  core::ControllerStepInfo step(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied,
                                const Eigen::Ref<const Eigen::VectorX<bool>>& limited,
                                Eigen::Ref<Eigen::VectorXd> u_next) override;
  /// The design in force (empty before a model): "lambda" and "mu" (sup_w mu_i) per
  /// controlled direction in column order, "mu_total" (Eq. 9), "controlled_directions",
  /// "direction_status" (one to_string(DirectionStatus) per column, comma-separated) and
  /// "design_status" (to_string(DesignStatus)).
  core::DesignReport design_report() const override;

  bool running() const { return running_; }
  const SvdSettings& settings() const { return settings_; }
  /// The design in force (std::logic_error without a model).
  const SvdDesign& design() const;
  /// Modal command m_k last produced (V^T u_k), length n.
  const Eigen::VectorXd& modal_command() const { return m_cmd_; }

 private:
  void install(SvdDesign design, core::ModalBasis basis);

  SvdSettings settings_;

  int plant_n_ = 0;  // from the context; 0: not known (a model of any n is designed)
  std::optional<SvdDesign> design_;
  core::ModalBasis basis_;  // of the model design_ was made for
  Eigen::VectorXd setpoint_;
  // Per-direction filter coefficients (length n; zero for directions left alone).
  Eigen::ArrayXd a_i_, pole_, b_f_, direct_, track_;
  // Per-direction state.
  Eigen::ArrayXd x_i_, x_f_, e_prev_;
  // Workspaces.
  Eigen::VectorXd e_, e_m_, m_cmd_, m_applied_, sum_;
  bool running_ = false;
};

}  // namespace cdlab::svd
