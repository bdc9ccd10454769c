#pragma once
// A scenario: every number of one experiment (docs/DESIGN.md §7), loaded from TOML and validated up
// front. Errors name the key and the problem ("plant.n: must be an integer >= 2, got -3").
// Components receive the scenario's text in the Control reset, so a component on another
// host needs no copy of the file.

#include <Eigen/Dense>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cdlab/core/constraints.hpp"
#include "cdlab/core/settings_table.hpp"
#include "cdlab/core/structure.hpp"

namespace cdlab::config {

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
  int n = 5;  ///< actuators = sensors
  core::StructureKind structure = core::StructureKind::circulant;
  Eigen::VectorXd parameters;  ///< true c (circulant/toeplitz)
  Eigen::MatrixXd matrix;      ///< general structure: the true G (from matrix_file)
  std::string matrix_file;
  double tau = 1.0;              ///< time constant
  double theta = 1.0;            ///< transport delay
  double sample_time = 0.1;      ///< Ts
  double noise_variance = 0.04;  ///< sigma_v^2
  /// True G of the scenario.
  Eigen::MatrixXd true_matrix() const;
};

struct DisturbanceSection {
  std::string kind = "periodic-ar1";  ///< "periodic-ar1", "flat-ar1" or "none"
  double rho = 0.8;                   ///< neighbour correlation rho_d
  double sigma = 0.12;                ///< scale sigma_d
};

struct IdentificationSection {
  std::string mode = "bump";       ///< "bump": run bump tests; "given": use `parameters`
  int tests = 5;                   ///< bump tests
  std::vector<int> actuators;      ///< 0-based actuators stepped together in each test
  double alpha = 1.0;              ///< bump size; 0 = largest the constraint set allows
  double wait = 0.0;               ///< time per step; 0 = theta + 8 tau
  int scans_per_test = 1;          ///< steady-state scans per test (paper: 1)
  bool estimate_variance = false;  ///< residual variance and Student-t instead of known
  bool fit_dynamics = true;        ///< fit tau, theta from the step responses
  std::string constraint_set = "CS-1";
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
  int strength = 10;              ///< ownership strength of its command writer
  core::SettingsTable settings;   ///< every other key of the table: the controller's own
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
};

struct RunSection {
  double duration = 60.0;          ///< closed-loop time per arm
  double settle_window = 10.0;     ///< sigma_final averages the last window
  bool closed_loop_noise = false;  ///< measurement noise in the closed-loop arms
  std::uint64_t seed = 1;          ///< default seed (overridden by --seed)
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
  std::string source;  ///< the TOML text it was parsed from
  std::string origin;  ///< file path or "<control>"

  const core::ConstraintSet& constraint_set(const std::string& name) const;
  /// The spec of a controller instance; throws ScenarioError when there is none.
  const ControllerSpec& controller(const std::string& name) const;
  /// Instances an arm uses: its initial controller, then its swap targets (no repeats).
  std::vector<std::string> arm_controllers(const ArmSpec& arm) const;
};

/// The true distinct gains (circulant: by spatial frequency; otherwise signed pseudo-SVD).
Eigen::VectorXd true_gains(const Scenario& s);

/// Parses and validates TOML text; `origin` names it in messages. Throws ScenarioError.
Scenario parse_scenario(const std::string& toml_text, const std::string& origin);
/// Loads a scenario file, or a shipped scenario by name ("paper-5x5"). Throws ScenarioError.
Scenario load_scenario(const std::string& name_or_path);
/// Directories searched for shipped scenarios, in order.
std::vector<std::string> scenario_search_path();
/// Names of the shipped scenarios found on the search path.
std::vector<std::string> shipped_scenarios();

}  // namespace cdlab::config
