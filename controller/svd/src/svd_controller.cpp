#include "cdlab/svd/svd_controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

namespace cdlab::svd {

namespace {

constexpr const char* kWho = "SvdController";

}  // namespace

SvdController::SvdController(SvdSettings settings) : settings_(std::move(settings)) {
  settings_.validate();
}

SvdController::SvdController(const core::ControllerContext& ctx)
    : SvdController(settings_from(ctx.settings, ctx.sample_time)) {
  plant_n_ = ctx.n;
}

const SvdDesign& SvdController::design() const {
  if (!design_) throw std::logic_error("SvdController::design: no model yet");
  return *design_;
}

core::DesignReport SvdController::design_report() const {
  core::DesignReport r;
  if (!design_) return r;
  const SvdDesign& d = *design_;
  std::vector<double> lambda, mu;
  std::string status;
  for (const DirectionDesign& dir : d.directions) {
    if (!status.empty()) status += ',';
    status += to_string(dir.status);
    if (dir.status != DirectionStatus::controlled) continue;
    lambda.push_back(dir.tuning.lambda);
    mu.push_back(dir.mu_peak);
  }
  r.add("lambda", std::move(lambda), "time");
  r.add("mu", std::move(mu), "1");
  r.add("mu_total", {d.info.system_mu}, "1");
  r.add("controlled_directions", {static_cast<double>(d.info.controlled_directions)});
  r.add_text("direction_status", std::move(status));
  r.add_text("design_status", to_string(d.info.status));
  return r;
}

void SvdController::set_model(const core::ProcessModel& model) {
  model.validate_for(plant_n_, settings_.sample_time);  // a model from the network: bounded
  SvdDesign d = design_svd(model, settings_);  // throws before anything changes
  core::ModalBasis basis(model, settings_.fourier_min_n);
  // Take over from the last command when running (bumpless model change).
  std::optional<Eigen::VectorXd> u_last;
  if (running_ && design_ && design_->n == d.n) {
    u_last = Eigen::VectorXd(d.n);
    basis_.from_modal_input(m_cmd_, *u_last);
  }
  install(std::move(d), std::move(basis));
  running_ = false;
  if (u_last) start(*u_last);
}

void SvdController::install(SvdDesign d, core::ModalBasis basis) {
  const int n = d.n;
  basis_ = std::move(basis);
  setpoint_ = settings_.setpoint.size() == n ? settings_.setpoint : Eigen::VectorXd::Zero(n);
  a_i_.setZero(n);
  pole_.setZero(n);
  b_f_.setZero(n);
  direct_.setZero(n);
  track_.setZero(n);
  for (int i = 0; i < n; ++i) {
    const DirectionDesign& dir = d.directions[static_cast<std::size_t>(i)];
    if (dir.status != DirectionStatus::controlled) continue;
    a_i_(i) = dir.discrete.a_i;
    pole_(i) = dir.discrete.pole;
    b_f_(i) = dir.discrete.b_f;
    direct_(i) = dir.discrete.direct;
    if (settings_.anti_windup == AntiWindup::back_calculation) {
      double tt = settings_.tracking_time;
      if (tt <= 0.0) tt = std::sqrt(dir.tuning.tau_i * dir.tuning.tau_d);
      tt = std::max(tt, settings_.sample_time);
      track_(i) = settings_.sample_time / tt;
    }
  }
  x_i_.setZero(n);
  x_f_.setZero(n);
  e_prev_.setZero(n);
  e_.setZero(n);
  e_m_.setZero(n);
  m_cmd_.setZero(n);
  m_applied_.setZero(n);
  sum_.setZero(n);
  design_ = std::move(d);
}

void SvdController::start(const Eigen::VectorXd& u_applied) {
  if (!design_) throw std::logic_error("SvdController::start: no model yet");
  core::require_start_input(kWho, design_->n, u_applied);
  basis_.to_modal_input(u_applied, m_cmd_);
  x_i_ = m_cmd_.array();
  x_f_.setZero();
  e_prev_.setZero();
  running_ = true;
}

core::ControllerStepInfo SvdController::step(const Eigen::VectorXd& y,
                                             const Eigen::VectorXd& u_applied,
                                             const Eigen::Ref<const Eigen::VectorX<bool>>& limited,
                                             Eigen::Ref<Eigen::VectorXd> u_next) {
  if (!running_) throw std::logic_error("SvdController::step: start() has not been called");
  core::require_step_lengths(kWho, design_->n, y, u_applied, limited, u_next);

  if (settings_.anti_windup == AntiWindup::back_calculation && limited.any()) {
    basis_.to_modal_input(u_applied, m_applied_);
    x_i_ += track_ * (m_applied_ - m_cmd_).array();
  }

  e_.noalias() = setpoint_ - y;
  basis_.to_modal_output(e_, e_m_);
  auto em = e_m_.array();
  auto s = sum_.array();
  s = em + e_prev_;
  x_i_ += a_i_ * s;
  x_f_ = pole_ * x_f_ + b_f_ * s;
  m_cmd_.array() = x_i_ + x_f_ + direct_ * em;
  e_prev_ = em;
  basis_.from_modal_input(m_cmd_, u_next);
  return {};
}

}  // namespace cdlab::svd
