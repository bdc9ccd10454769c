#include "cdlab/loopshaping/loopshaping_controller.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace cdlab::loopshaping {

namespace {

constexpr const char* kWho = "LoopShapingController";

double finite_or(double v, double cap) { return std::isfinite(v) ? v : cap; }

}  // namespace

LoopShapingController::LoopShapingController(const core::ControllerContext& ctx)
    : LoopShapingController(settings_from(ctx.settings), ctx.n, ctx.sample_time) {}

LoopShapingController::LoopShapingController(LoopShapingSettings settings, int n,
                                             double sample_time)
    : settings_(std::move(settings)), n_(n), ts_(sample_time) {
  settings_.validate();
  if (!std::isfinite(ts_) || ts_ <= 0.0) {
    std::ostringstream os;
    os << "LoopShapingController: sample time must be finite and > 0, got " << ts_;
    throw std::invalid_argument(os.str());
  }
  if (n_ < 0) throw std::invalid_argument("LoopShapingController: n must be >= 0");
}

const LoopShapingDesign& LoopShapingController::design() const {
  if (!design_) throw std::logic_error("LoopShapingController::design: no model yet");
  return *design_;
}

void LoopShapingController::set_model(const core::ProcessModel& model) {
  if (n_ > 0 && model.n != n_) {
    std::ostringstream os;
    os << "LoopShapingController: model has n = " << model.n << ", the plant n = " << n_;
    throw std::invalid_argument(os.str());
  }
  model.validate_for(n_, ts_);  // a model from the network: bounded (theta / Ts, magnitudes)
  LoopShapingDesign d = design_loop_shaping(model, settings_, ts_);  // throws first
  core::ModalBasis basis(model, settings_.fourier_min_n);
  const bool keep_running = running_ && design_ && design_->n == d.n;
  Eigen::VectorXd e_last;
  if (keep_running) e_last = e_;
  install(std::move(d), std::move(basis));
  running_ = keep_running;
  if (keep_running) {
    // The last profile error in the new directions: the next increment continues smoothly.
    e_ = e_last;
    basis_.to_modal_output(e_, e_m_);
    e_prev_ = e_m_.array();
  }
}

void LoopShapingController::install(LoopShapingDesign d, core::ModalBasis basis) {
  const int n = d.n;
  basis_ = std::move(basis);
  kp_ = d.kp_column.array();
  ki_ts_ = d.ki_ts_column.array();
  e_prev_.setZero(n);
  e_.setZero(n);
  e_m_.setZero(n);
  m_applied_.setZero(n);
  m_cmd_.setZero(n);
  design_ = std::move(d);
}

void LoopShapingController::start(const Eigen::VectorXd& u_applied) {
  if (!design_) throw std::logic_error("LoopShapingController::start: no model yet");
  core::require_start_input(kWho, design_->n, u_applied);
  basis_.to_modal_input(u_applied, m_cmd_);
  e_prev_.setZero();
  e_.setZero();
  running_ = true;
}

core::ControllerStepInfo LoopShapingController::step(
    const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied,
    const Eigen::Ref<const Eigen::VectorX<bool>>& limited, Eigen::Ref<Eigen::VectorXd> u_next) {
  if (!running_) throw std::logic_error("LoopShapingController::step: start() has not been called");
  core::require_step_lengths(kWho, design_->n, y, u_applied, limited, u_next);

  e_.noalias() = -y;
  basis_.to_modal_output(e_, e_m_);
  basis_.to_modal_input(u_applied, m_applied_);
  const auto em = e_m_.array();
  m_cmd_.array() = m_applied_.array() + kp_ * (em - e_prev_) + ki_ts_ * em;
  e_prev_ = em;
  basis_.from_modal_input(m_cmd_, u_next);
  return {};
}

core::DesignReport LoopShapingController::design_report() const {
  core::DesignReport r;
  if (!design_) return r;
  const LoopShapingDesign& d = *design_;
  constexpr double cap = 1e12;  // stands for an infinite gain margin (never in practice)
  std::vector<double> nu, gain, radius, filter, kp, ki, tc, gm;
  std::string status;
  for (const ModeDesign& m : d.modes) {
    nu.push_back(m.frequency);
    gain.push_back(m.gain);
    radius.push_back(m.radius);
    filter.push_back(m.filter);
    kp.push_back(m.kp);
    ki.push_back(m.ki);
    tc.push_back(m.time_constant);
    gm.push_back(finite_or(m.gain_margin, cap));
    if (!status.empty()) status += ',';
    status += to_string(m.status);
  }
  r.add("controlled_modes", {static_cast<double>(d.controlled_modes)});
  r.add("controlled_directions", {static_cast<double>(d.controlled_directions)});
  r.add("spatial_bandwidth", {d.spatial_bandwidth}, "cycles/actuator",
        d.bandwidth_automatic ? "automatic" : "set");
  r.add("spatial_frequency", std::move(nu), "cycles/actuator");
  r.add("gain", std::move(gain), "profile/actuator");
  r.add("gain_radius", std::move(radius), "profile/actuator");
  r.add("spatial_filter", std::move(filter), "1");
  r.add("kp", std::move(kp), "actuator/profile");
  r.add("ki", std::move(ki), "actuator/(profile time)");
  r.add("closed_loop_time_constant", std::move(tc), "time", "0: mode left alone");
  r.add("gain_margin", std::move(gm), "1", "against |gain| + radius; 0: mode left alone");
  r.add_text("mode_status", std::move(status));
  r.add("lambda", {d.lambda}, "time");
  r.add("integral_time", {d.integral_time}, "time");
  r.add("nominal_gain_margin", {finite_or(d.nominal_gain_margin, cap)}, "1");
  r.add("model_version", {static_cast<double>(d.model_version)});
  r.add("lambda_factor", {settings_.lambda_factor}, "1");
  r.add("rolloff_width", {settings_.rolloff_width}, "1");
  r.add("bandwidth_gain_ratio", {settings_.bandwidth_gain_ratio}, "1");
  r.add("min_relative_gain", {settings_.min_relative_gain}, "1");
  r.add("gain_margin_required", {settings_.gain_margin}, "1");
  return r;
}

}  // namespace cdlab::loopshaping
