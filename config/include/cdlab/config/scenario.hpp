#pragma once
// A scenario: every number of one experiment (docs/DESIGN.md §7, the key reference
// docs/SCENARIO.md), loaded from TOML and validated up front. The defaults below are the
// declarations' (scenario_keys.hpp). Errors name the key and the problem ("plant.n: must be an
// integer in 2..2000, got -3"). Components receive the scenario's text in the Control reset, so a
// component on another host needs no copy of the file; that text is self-contained (a matrix file
// is inlined) and a component never opens a file a message names.

#include <Eigen/Dense>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cdlab/config/scenario_keys.hpp"
#include "cdlab/core/constraints.hpp"
#include "cdlab/core/settings_table.hpp"
#include "cdlab/core/structure.hpp"

namespace cdlab::config {

// The limits of a scenario (config::limits) are in scenario_keys.hpp beside the key bounds.

/// Whether parse_scenario may read the file plant.matrix_file names (docs/DESIGN.md §7).
enum class FileAccess {
  /// A scenario received over DDS (Control RESET): plant.matrix_file is refused without
  /// touching the filesystem; the orchestrator sends the matrix inline (plant.matrix).
  none,
  /// The process that read the scenario from disk (cdlab run, cdlab check, a node's
  /// --scenario): plant.matrix_file is read, relative to the scenario's folder.
  resolve,
};

/// A scenario that cannot be used; what() names the key.
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(const std::string& key, const std::string& problem)
      : std::runtime_error(key + ": " + problem), key_(key) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

struct PlantSection {
  int n = static_cast<int>(keys::plant_n.default_number);  ///< actuators = sensors
  core::StructureKind structure = core::StructureKind::circulant;
  Eigen::VectorXd parameters;  ///< true c (circulant/toeplitz)
  Eigen::MatrixXd matrix;      ///< general structure: the true G (plant.matrix or matrix_file)
  std::string matrix_file;     ///< as written in the scenario read from disk (else empty)
  double tau = keys::plant_tau.default_number;                        ///< time constant
  double theta = keys::plant_theta.default_number;                    ///< transport delay
  double sample_time = keys::plant_sample_time.default_number;        ///< Ts
  double noise_variance = keys::plant_noise_variance.default_number;  ///< sigma_v^2
  /// What CVODE integrates: "full_state" (the n lanes) or "modal" (the scalar mode every lane
  /// shares, exact for this plant's common tau; docs/DESIGN.md §3).
  std::string integration{default_string(keys::plant_integration)};
  /// CVODE's internal steps per sample at most (full-state and modal integration alike).
  long cvode_max_steps = static_cast<long>(keys::plant_cvode_max_steps.default_number);
  /// True G of the scenario.
  Eigen::MatrixXd true_matrix() const;
};

struct DisturbanceSection {
  std::string kind{keys::choices::disturbance[0]};        ///< "periodic-ar1", "flat-ar1" or "none"
  double rho = keys::disturbance_rho.default_number;      ///< neighbour correlation rho_d
  double sigma = keys::disturbance_sigma.default_number;  ///< scale sigma_d
};

struct IdentificationSection {
  std::string mode{
      default_string(keys::id_mode)};  ///< "bump": run bump tests; "given": use `parameters`
  int tests = static_cast<int>(keys::id_tests.default_number);  ///< bump tests
  std::vector<int> actuators;  ///< 0-based actuators stepped together in each test
  /// Per test, the actuators it steps (empty: every test steps `actuators`); a general plant
  /// needs tests whose inputs span R^n.
  std::vector<std::vector<int>> actuators_per_test;
  double alpha = keys::id_alpha.default_number;  ///< bump size; 0 = largest the set allows
  double wait = keys::id_wait.default_number;    ///< time per step; 0 = theta + 8 tau
  /// Steady-state scans per test (paper: 1).
  int scans_per_test = static_cast<int>(keys::id_scans_per_test.default_number);
  /// Residual variance and Student-t instead of the known variance.
  bool estimate_variance = keys::id_estimate_variance.default_number != 0;
  bool fit_dynamics = keys::id_fit_dynamics.default_number != 0;  ///< fit tau, theta
  std::string constraint_set{default_string(keys::id_constraint_set)};
  Eigen::VectorXd parameters;   ///< mode "given": the model's c
  Eigen::VectorXd gain_radius;  ///< mode "given": 95% radius per distinct gain
};

/// One controller instance of the run: [controllers.NAME] (docs/DESIGN.md §7). The
/// orchestrator starts one component per instance; arms and swaps name instances.
struct ControllerSpec {
  std::string name;               ///< instance name = component id ("svd", "pi", ...)
  std::string kind;               ///< registered kind (default: the name); external: any
  std::string command;            ///< external executable (empty: the built-in node)
  std::vector<std::string> args;  ///< extra arguments of the external executable
  int strength = static_cast<int>(keys::ctl_strength.default_number);  ///< ownership strength
  core::SettingsTable settings;  ///< every other key of the table: the controller's own
  /// No [controllers.NAME] table in the scenario: an arm named the instance, and it is the
  /// built-in kind of that name with its defaults.
  bool implicit = false;
  bool external() const { return !command.empty(); }
};

struct SwapSpec {
  double at = 0.0;  ///< time (from the arm's start) the swap takes effect
  std::string to;   ///< controller instance
};

struct ArmSpec {
  std::string name;             ///< "svd", "qpf-cs1", ...
  std::string controller;       ///< controller instance active at t = 0
  std::string constraint_set;   ///< name of a constraint set
  std::vector<SwapSpec> swaps;  ///< live controller swaps during the arm
  /// Hot-standby instance of `controller` (empty: none): same kind and settings, lower
  /// ownership strength, activated with the owner; takes over when the owner dies.
  std::string standby;
  /// The model the arm's controllers design for: "identified" (the identification's, as in
  /// the paper) or "true" (the plant's own parameters, gain radii 0: an oracle arm that
  /// isolates what a correct model buys).
  std::string model{default_string(keys::arm_model)};
};

struct RunSection {
  /// Maximum closed-loop time per arm (TOML `max_duration`, or `duration` for a fixed clock:
  /// min_duration = max_duration = duration).
  double max_duration = keys::run_max_duration.default_number;
  /// An arm runs at least this long (TOML `min_duration`).
  double min_duration = keys::run_min_duration.default_number;
  /// sigma_final averages the last window; <= min_duration.
  double settle_window = keys::run_settle_window.default_number;
  /// Settled: |sigma(last window) - sigma(window before)| <= settle_tolerance * sigma(window
  /// before), checked in whole samples after min_duration, min_duration + settle_window, ...
  /// and at max_duration (docs/DESIGN.md "Steady state"). 0: settled only when the two are
  /// exactly equal.
  double settle_tolerance = keys::run_settle_tolerance.default_number;
  /// Measurement noise in the closed-loop arms.
  bool closed_loop_noise = keys::run_closed_loop_noise.default_number != 0;
  /// Default seed (overridden by --seed).
  std::uint64_t seed = static_cast<std::uint64_t>(keys::run_seed.default_number);
  /// `cdlab run` starts its first phase only once this many readers outside the run's own
  /// components matched Profile and AppliedInput (observers; --wait-readers overrides).
  int wait_readers = static_cast<int>(keys::run_wait_readers.default_number);
  /// Seconds the start gate waits (then the run fails).
  double wait_readers_timeout = keys::run_wait_readers_timeout.default_number;
  std::vector<ArmSpec> arms;
};

/// The paper's numbers for this scenario, printed beside ours in reports (never used to
/// compute anything).
struct PaperReference {
  std::map<std::string, double> sigma;  ///< "initial", "svd", "qpf-cs1", "qpf-cs2"
  std::vector<double> model_gains;
  std::vector<double> gain_radius;
  /// Design facts by controller instance and fact name ([paper.design.svd] mu_total = ...).
  std::map<std::string, std::map<std::string, double>> design;
};

struct Scenario {
  std::string name;
  std::string description;
  PlantSection plant;
  std::map<std::string, core::ConstraintSet> constraint_sets;
  DisturbanceSection disturbance;
  IdentificationSection identification;
  std::map<std::string, ControllerSpec> controllers;  ///< by instance name
  RunSection run;
  PaperReference paper;
  /// The scenario's TOML text, self-contained: what components receive in RESET and the run
  /// record keeps. It is the text parsed, except that a plant.matrix_file read from disk is
  /// replaced by the matrix inline (plant.matrix, the same numbers to the bit).
  std::string source;
  std::string origin;  ///< file path or "<control>"

  const core::ConstraintSet& constraint_set(const std::string& name) const;
  /// The spec of a controller instance; throws ScenarioError when there is none.
  const ControllerSpec& controller(const std::string& name) const;
  /// Instances an arm uses: its initial controller, then its swap targets (no repeats).
  std::vector<std::string> arm_controllers(const ArmSpec& arm) const;
};

/// The true distinct gains (circulant: by spatial frequency; otherwise signed pseudo-SVD).
Eigen::VectorXd true_gains(const Scenario& s);

/// Samples of every arm at most: round(run.max_duration / plant.sample_time) (run.max_duration is
/// the maximum horizon), 1..limits::kMaxArmSamples.
long long arm_samples(const Scenario& s);
/// Samples every arm runs at least: round(run.min_duration / plant.sample_time), 1..arm_samples.
long long min_arm_samples(const Scenario& s);
/// Samples of the settle window: round(run.settle_window / plant.sample_time), 1..min_arm_samples.
long long settle_window_samples(const Scenario& s);
/// The sample of its arm a scheduled swap takes effect at: round(at / plant.sample_time).
long long swap_sample(const Scenario& s, const SwapSpec& swap);

/// Parses and validates TOML text; `origin` names it in messages (and, with
/// FileAccess::resolve, is the path relative matrix files are found from). Throws
/// ScenarioError, never quoting a file's contents. The default is what a component that
/// received the text over DDS must use.
Scenario parse_scenario(const std::string& toml_text, const std::string& origin,
                        FileAccess files = FileAccess::none);
/// Loads a scenario file (a regular file of at most limits::kMaxTextBytes), or a shipped
/// scenario by name ("paper-5x5"), with FileAccess::resolve. Throws ScenarioError.
Scenario load_scenario(const std::string& name_or_path);
/// Directories searched for shipped scenarios, in order.
std::vector<std::string> scenario_search_path();
/// Names of the shipped scenarios found on the search path.
std::vector<std::string> shipped_scenarios();

}  // namespace cdlab::config
