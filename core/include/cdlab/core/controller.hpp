#pragma once
// What every cdlab controller core offers, so one thin node and the in-process Monte Carlo
// driver can run any of them (SVD, QPF, or a user's own).
//
// Time model (DESIGN §2, lockstep): at sample k the plant has measured y_k at t_k while the
// input u_{k-1} (as applied, after limit enforcement) was held on [t_{k-1}, t_k). The
// controller returns u_k, to be held on [t_k, t_{k+1}).

#include <Eigen/Dense>
#include <string>

#include "cdlab/core/process_model.hpp"

namespace cdlab::core {

struct ControllerStepInfo {
  int iterations = 0;          ///< solver iterations (0 for explicit laws)
  double residual = 0.0;       ///< largest constraint violation of the command, >= 0
  double largest_weight = 0.0; ///< QPF: largest penalty weight in use
  int active_rows = 0;         ///< QPF: active penalty rows
};

class ControllerCore {
 public:
  virtual ~ControllerCore() = default;
  virtual std::string name() const = 0;
  /// Designs for a new model. Throws std::invalid_argument naming what cannot be used; the
  /// previous design (if any) stays in force in that case.
  virtual void set_model(const ProcessModel& model) = 0;
  virtual bool has_model() const = 0;
  /// Bumpless start: the controller takes over with u_applied as its current output.
  virtual void start(const Eigen::VectorXd& u_applied) = 0;
  /// One sample. y: measured profile y_k; u_applied: the input held on [t_{k-1}, t_k);
  /// limited: per actuator, whether the plant changed the last command (for anti-windup).
  /// Writes u_k into u_next (already sized n). Never allocates after start().
  virtual ControllerStepInfo step(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied,
                                  const Eigen::Ref<const Eigen::VectorX<bool>>& limited,
                                  Eigen::Ref<Eigen::VectorXd> u_next) = 0;
};

}  // namespace cdlab::core
