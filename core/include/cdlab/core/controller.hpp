#pragma once
// The controller plug-in interface (docs/DESIGN.md §5, docs/SDK.md): everything cdlab needs
// of a controller, so one generic DDS node, the in-process experiment and the Monte Carlo run
// any of them the same way: the shipped SVD, QPF and loop-shaping controllers and a user's
// own, built against the installed SDK.
//
// Life of a controller (the node drives it in this order, the in-process path too):
//   construct(context)        read and validate the settings; throw core::SettingError
//   set_constraints(cs)       the arm's actuator limits (default: ignored)
//   set_model(model)          design for the identified (or given) model; again on every
//                             new model; a model it cannot use: throw, the old design stays
//   start(u_applied)          bumpless take-over from the input the plant applies now
//   step(...) per sample      compute u_k; no allocation here
//   design_report()           facts about the design in force, for reports
//
// Time model (docs/DESIGN.md §2, lockstep): at sample k the plant has measured y_k at t_k
// while the input u_{k-1} (as applied, after limit enforcement) was held on [t_{k-1}, t_k).
// The controller returns u_k, to be held on [t_k, t_{k+1}).

#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cdlab/core/constraints.hpp"
#include "cdlab/core/design_report.hpp"
#include "cdlab/core/key_decl.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/core/settings_table.hpp"

namespace cdlab::core {

struct ControllerStepInfo {
  int iterations = 0;           ///< solver iterations (0 for explicit laws)
  double residual = 0.0;        ///< largest constraint violation of the command, >= 0
  double largest_weight = 0.0;  ///< QPF: largest penalty weight in use
  int active_rows = 0;          ///< QPF: active penalty rows
};

/// What a controller is built from: its instance name, the plant's size and sample time, and
/// the settings of its [controllers.NAME] table.
struct ControllerContext {
  std::string name;          ///< instance name (component id, [controllers.NAME])
  int n = 0;                 ///< actuators = measurement points
  double sample_time = 0.0;  ///< Ts, time units
  SettingsTable settings;    ///< the table's settings (command/args/kind removed)
};

class ControllerCore {
 public:
  virtual ~ControllerCore() = default;
  /// The controller's kind ("svd", "pi", ...), for messages.
  virtual std::string name() const = 0;
  /// The arm's actuator constraints. Default: the controller does not use them (the plant
  /// enforces the limits anyway).
  virtual void set_constraints(const ConstraintSet& /*constraints*/) {}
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
  /// Facts about the design in force (empty before a model). Default: none.
  virtual DesignReport design_report() const { return {}; }
};

/// Builds a controller from its context; throws SettingError for a bad setting.
using ControllerFactory = std::function<std::unique_ptr<ControllerCore>(const ControllerContext&)>;

/// Controller kinds by name. make() builds one and refuses settings it did not read.
class ControllerRegistry {
 public:
  struct Entry {
    std::string kind;
    std::string description;
    ControllerFactory factory;
    /// The settings of its [controllers.NAME] table, one declaration each (key_decl.hpp):
    /// docs/SCENARIO.md and `cdlab schema` list them. Empty: not declared (the controller
    /// still reads and refuses its settings; the schema then admits any key).
    KeyDecls settings = {};
  };
  /// Registers a kind; throws std::invalid_argument when the name is taken or empty, or two
  /// of its settings share a name. `settings` must outlive the registry (static
  /// declarations).
  void add(std::string kind, std::string description, ControllerFactory factory,
           KeyDecls settings = {});
  bool has(const std::string& kind) const;
  const Entry* find(const std::string& kind) const;
  std::vector<std::string> kinds() const;
  /// Builds a controller of `kind`. Throws std::invalid_argument for an unknown kind and
  /// SettingError for a bad or unknown setting.
  std::unique_ptr<ControllerCore> make(const std::string& kind, const ControllerContext& ctx) const;

  /// A factory for a class constructible from a ControllerContext.
  template <class T>
  static ControllerFactory factory_of() {
    return [](const ControllerContext& ctx) -> std::unique_ptr<ControllerCore> {
      return std::make_unique<T>(ctx);
    };
  }

 private:
  std::vector<Entry> entries_;
};

}  // namespace cdlab::core
