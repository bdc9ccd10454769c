// A decentralised PI controller per actuator, the classic industrial baseline, as a cdlab
// plug-in: each actuator i closes its own loop on the measurement in front of it, ignoring
// the interaction with its neighbours. Tuned by the SIMC rule (Skogestad 2003) from the
// identified model's diagonal gain g0 = G_m(i, i) and its tau, theta:
//     tau_c = lambda_factor * theta
//     kp = tau / (g0 (tau_c + theta)),   Ti = min(tau, 4 (tau_c + theta))
//     u_k = u_{k-1} + kp (e_k - e_{k-1}) + kp Ts / Ti e_k,   e = -y   (velocity form)
// The velocity form starts bumplessly from the applied input and cannot wind up: it always
// moves from what the plant really applied.
#include <algorithm>
#include <cdlab/sdk/controller_node.hpp>
#include <stdexcept>

// Its settings, declared once: read through the declarations (default, bounds, the message of
// a refusal), and printed by `pi-controller --settings-schema` / `--settings-doc`.
namespace pi_keys {
using enum cdlab::core::KeyType;
inline constexpr cdlab::core::KeyDecl lambda_factor{.path = "lambda_factor",
                                                    .type = number,
                                                    .doc =
                                                        "Closed-loop time constant tau_c = "
                                                        "lambda_factor * theta (SIMC).",
                                                    .default_number = 3.0,
                                                    .lo = 0,
                                                    .lo_open = true};
inline constexpr cdlab::core::KeyDecl detune{.path = "detune",
                                             .type = number,
                                             .doc = "Gain detuning factor on kp.",
                                             .default_number = 1.0,
                                             .lo = 1e-3,
                                             .hi = 1.0,
                                             .interval_message = true};
inline constexpr const cdlab::core::KeyDecl* kAll[] = {&lambda_factor, &detune};
}  // namespace pi_keys

class PiController : public cdlab::core::ControllerCore {
 public:
  static constexpr const char* kKind = "pi";
  static cdlab::core::KeyDecls settings_keys() { return pi_keys::kAll; }

  explicit PiController(const cdlab::core::ControllerContext& ctx)
      : n_(ctx.n),
        ts_(ctx.sample_time),
        lambda_factor_(ctx.settings.number(pi_keys::lambda_factor)),
        detune_(ctx.settings.number(pi_keys::detune)) {
    e_prev_.setZero(n_);
  }
  std::string name() const override { return kKind; }

  void set_model(const cdlab::core::ProcessModel& m) override {
    const double g0 = m.matrix()(0, 0);  // every actuator's own gain (the diagonal)
    if (m.n != n_) throw std::invalid_argument("model for " + std::to_string(m.n) + " actuators");
    if (!(g0 != 0.0)) throw std::invalid_argument("diagonal gain is 0: nothing to tune on");
    const double tau_c = lambda_factor_ * std::max(m.theta, ts_);
    kp_ = detune_ * m.tau / (g0 * (tau_c + m.theta));
    ti_ = std::min(m.tau, 4.0 * (tau_c + m.theta));
    g0_ = g0;
  }
  bool has_model() const override { return kp_ != 0.0; }

  void start(const Eigen::VectorXd&) override { started_ = false; }

  cdlab::core::ControllerStepInfo step(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied,
                                       const Eigen::Ref<const Eigen::VectorX<bool>>&,
                                       Eigen::Ref<Eigen::VectorXd> u_next) override {
    if (!started_) e_prev_ = -y;  // bumpless: no proportional kick at the take-over
    started_ = true;
    for (int i = 0; i < n_; ++i) {
      const double e = -y(i);
      u_next(i) = u_applied(i) + kp_ * (e - e_prev_(i)) + kp_ * ts_ / ti_ * e;
      e_prev_(i) = e;
    }
    return {};
  }

  cdlab::core::DesignReport design_report() const override {
    cdlab::core::DesignReport r;
    if (has_model()) r.add("g0", {g0_}).add("kp", {kp_}).add("ti", {ti_}, "time");
    return r;
  }

 private:
  int n_;
  double ts_, lambda_factor_, detune_;
  double kp_ = 0.0, ti_ = 1.0, g0_ = 0.0;
  bool started_ = false;
  Eigen::VectorXd e_prev_;
};

int main(int argc, char** argv) {
  return cdlab::sdk::run_controller_node<PiController>(argc, argv);
}
