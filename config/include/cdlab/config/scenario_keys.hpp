#pragma once
// Every scenario key, declared once (docs/SCENARIO.md is generated from this file): its TOML
// path, type, default, bounds or choices, unit, one line of documentation and whether
// `cdlab sweep --set` may sweep it. The parser reads each key through its declaration (type,
// bounds and choices checked, the message generated from them), the structs in scenario.hpp
// take their defaults from it, and the key reference and the JSON Schema are printed from it.
// A new key is one declaration here, its entry in its table's list below, and its use.
//
// Rules between keys (min_duration <= max_duration, the matrix's shape against n, arms naming
// controllers and constraint sets, the limits::* sizes) are explicit checks in scenario.cpp
// after the per-key pass; they name the key too.

#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cdlab/core/key_decl.hpp"

namespace cdlab::config {

// The declaration type is core's (core/key_decl.hpp): the controllers declare their settings
// with it too.
using core::default_string;
using core::KeyDecl;
using core::KeyType;

/// Upper limits of a scenario (docs/DESIGN.md §7 "Limits"). They keep one run's memory to
/// about a GiB and every count inside the type it is stored in; the values are far above the
/// paper's scenarios and allow the 1000-lane ones.
namespace limits {
inline constexpr long long kMaxLanes = 2000;                          ///< plant.n
inline constexpr std::size_t kMaxTextBytes = std::size_t{128} << 20;  ///< scenario text
inline constexpr long long kMaxDelaySamples = 100000;                 ///< ceil(theta / Ts)
inline constexpr long long kMaxArmSamples = 10000000;                 ///< round(duration / Ts)
/// Values buffered per lane and sample: the delay line (n x (delay + 2)) and the bump tests'
/// step responses (tests x (wait samples + 1) x n), each.
inline constexpr double kMaxBufferedValues = 2e7;
/// Samples per arm a run keeps for its figures at most (experiment::ArmRecorder thins longer
/// arms to this many).
inline constexpr long long kKeptSeriesSamples = 16384;
/// arms x min(samples per arm, kKeptSeriesSamples) x n: the values a run keeps for its report
/// (y and u of each kept sample).
inline constexpr double kMaxRecordedValues = 5e7;
/// Parameters least squares identifies (general: n^2); its covariance is m x m.
inline constexpr long long kMaxIdentifiedParameters = 2000;
/// Entries of the least-squares regressor, (n x tests x scans_per_test) x m.
inline constexpr double kMaxRegressorValues = 2e7;
inline constexpr long long kMaxBumpTests = 1000;    ///< identification.tests
inline constexpr long long kMaxScansPerTest = 100;  ///< identification.scans_per_test
inline constexpr std::size_t kMaxArms = 64;         ///< [[arms]]
inline constexpr std::size_t kMaxSwapsPerArm = 64;  ///< arms[i].swaps
inline constexpr std::size_t kMaxControllers = 32;  ///< controller instances (one process each)
inline constexpr std::size_t kMaxConstraintSets = 32;
inline constexpr std::size_t kMaxNameLength = 64;  ///< scenario, arm and constraint set names
inline constexpr long long kMaxWaitReaders = 64;   ///< run.wait_readers, --wait-readers
}  // namespace limits

/// Magnitudes of the scenario's values (docs/SCENARIO.md "Bounds"). The identified model and a
/// controller's design refuse magnitudes beyond 1e100 (core::ProcessModel::kMaxMagnitude); a
/// gain is a sum of up to n <= 2000 parameters and an identified parameter adds the noise's
/// standard deviation over the bump size, so each input magnitude stays within 1e50 and
/// products of two stay below 1e100. No sheet process comes near either end.
namespace bounds {
inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kMaxMagnitude = 1e50;   ///< gains, noise variance, disturbance, alpha
inline constexpr double kMinMagnitude = 1e-50;  ///< bend limit, the bump size alpha uses
inline constexpr double kMaxLimit = 1e100;      ///< |u_min|, |u_max|, bend_limit (the limiter's)
/// Times (tau, theta, sample_time, wait) in the scenario's unit: 1e-9 .. 1e9 covers
/// nanoseconds to decades whatever the unit.
inline constexpr double kMinTime = 1e-9;
inline constexpr double kMaxTime = 1e9;
/// sample_time / tau at most: the full-state CVODE integration (Adams, fixed point, 1e5 steps
/// per sample) fails from about 1e4 (measured: tau = 1e-5 at Ts = 0.1); 1e3 keeps a margin.
inline constexpr double kMaxSamplesPerLag = 1e3;
/// tau / sample_time at most: core::ProcessModel::kMaxLagSamples, which every designed model
/// must meet.
inline constexpr double kMaxLagSamples = 1e9;
}  // namespace bounds

/// A table of the format. `path` as for keys; `named` tables ("constraint_sets.<name>") are
/// the values of a table of tables, `array` tables the elements of an array of tables.
struct TableDecl {
  std::string_view path;
  std::string_view doc;
  std::span<const KeyDecl* const> keys;
  bool required = false;
  /// Keys other than `keys` are refused (false: the controller's own settings, the paper's
  /// facts).
  bool closed = true;
};

// clang-format off
namespace keys {
namespace choices {
inline constexpr std::string_view structure[] = {"circulant", "toeplitz", "general"};
inline constexpr std::string_view integration[] = {"full_state", "modal"};
inline constexpr std::string_view disturbance[] = {"periodic-ar1", "flat-ar1", "none"};
inline constexpr std::string_view identification_mode[] = {"bump", "given"};
inline constexpr std::string_view arm_model[] = {"identified", "true"};
}  // namespace choices

using enum KeyType;
using bounds::kInf;
inline constexpr char kTime[] = "time units";

// ---- [scenario]
inline constexpr KeyDecl scenario_name{.path = "scenario.name", .type = string,
    .doc = "The scenario's name: run folders and reports use it (1-64 of A-Z a-z 0-9 . _ -).",
    .required = true};
inline constexpr KeyDecl scenario_description{.path = "scenario.description", .type = string,
    .doc = "One line for reports.", .default_text = "\"\""};

// ---- [plant]
inline constexpr KeyDecl plant_n{.path = "plant.n", .type = integer,
    .doc = "Actuators = sensors (lanes) across the sheet.", .default_number = 5, .lo = 2,
    .hi = limits::kMaxLanes, .unit = "lanes", .required = true, .sweepable = true};
inline constexpr KeyDecl plant_structure{.path = "plant.structure", .type = string,
    .doc = "Structure of the true gain matrix G.", .default_text = "\"circulant\"",
    .choices = choices::structure};
inline constexpr KeyDecl plant_parameters{.path = "plant.parameters", .type = numbers,
    .doc = "The true c: G's first row (circulant: 1..n/2+1 entries; toeplitz: 1..n). Required "
           "unless structure = \"general\".",
    .lo = -bounds::kMaxMagnitude, .hi = bounds::kMaxMagnitude,
    .hi_note = "a gain sums up to n of them and the model refuses 1e100"};
inline constexpr KeyDecl plant_matrix{.path = "plant.matrix", .type = matrix,
    .doc = "general: the true G inline, n rows of n numbers (or plant.matrix_file).",
    .lo = -bounds::kMaxMagnitude, .hi = bounds::kMaxMagnitude,
    .hi_note = "a gain sums up to n of them and the model refuses 1e100"};
inline constexpr KeyDecl plant_matrix_file{.path = "plant.matrix_file", .type = string,
    .doc = "general: a text file of G (one row per line), relative to the scenario's folder."};
inline constexpr KeyDecl plant_tau{.path = "plant.tau", .type = number,
    .doc = "Time constant of every lane's first-order response.", .default_text = "1.0",
    .default_number = 1.0, .lo = bounds::kMinTime, .hi = bounds::kMaxTime, .unit = kTime,
    .sweepable = true};
inline constexpr KeyDecl plant_theta{.path = "plant.theta", .type = number,
    .doc = "Transport delay.", .default_text = "1.0", .default_number = 1.0, .lo = 0,
    .hi = bounds::kMaxTime, .unit = kTime, .sweepable = true};
inline constexpr KeyDecl plant_sample_time{.path = "plant.sample_time", .type = number,
    .doc = "Scan (sample) time Ts; at most 1000 tau and at least tau / 1e9.",
    .default_text = "0.1", .default_number = 0.1, .lo = bounds::kMinTime,
    .hi = bounds::kMaxTime, .unit = kTime, .sweepable = true};
inline constexpr KeyDecl plant_noise_variance{.path = "plant.noise_variance", .type = number,
    .doc = "Measurement noise variance sigma_v^2 (> 0 for bump identification).",
    .default_text = "0.04", .default_number = 0.04, .lo = 0, .hi = bounds::kMaxMagnitude,
    .hi_note = "the identified parameters add its square root over alpha; the model refuses "
               "1e100",
    .unit = "profile units^2", .sweepable = true};
inline constexpr KeyDecl plant_integration{.path = "plant.integration", .type = string,
    .doc = "What CVODE integrates: the n lanes, or the one mode they share (docs/DESIGN.md §3).",
    .default_text = "\"full_state\"", .choices = choices::integration};

inline constexpr KeyDecl plant_cvode_max_steps{.path = "plant.cvode_max_steps", .type = integer,
    .doc = "CVODE's internal steps per sample at most (CVodeSetMaxNumSteps); too few and the "
           "integration fails (CV_TOO_MUCH_WORK), which ends the run with the plant's error.",
    .default_text = "100000", .default_number = 100000, .lo = 1, .hi = 10000000,
    .unit = "steps"};

// ---- [constraint_sets.NAME]
inline constexpr KeyDecl cs_u_min{.path = "constraint_sets.<name>.u_min", .type = number,
    .doc = "Lower actuator limit (<= 0: u = 0 must be allowed).", .lo = -bounds::kMaxLimit,
    .hi = bounds::kMaxLimit, .lo_note = "the plant's limiter refuses more",
    .hi_note = "the plant's limiter refuses more", .unit = "actuator units", .required = true,
    .sweepable = true};
inline constexpr KeyDecl cs_u_max{.path = "constraint_sets.<name>.u_max", .type = number,
    .doc = "Upper actuator limit (>= 0).", .lo = -bounds::kMaxLimit, .hi = bounds::kMaxLimit,
    .lo_note = "the plant's limiter refuses more", .hi_note = "the plant's limiter refuses more",
    .unit = "actuator units", .required = true, .sweepable = true};
inline constexpr KeyDecl cs_bend_limit{.path = "constraint_sets.<name>.bend_limit",
    .type = number, .doc = "Largest bending moment |u_{i-1} - 2 u_i + u_{i+1}|.",
    .lo = bounds::kMinMagnitude, .hi = bounds::kMaxLimit,
    .lo_note = "no actuator bends that little; a bump it allows would be smaller still",
    .hi_note = "the plant's limiter refuses more", .unit = "actuator units", .required = true,
    .sweepable = true};
inline constexpr KeyDecl cs_periodic{.path = "constraint_sets.<name>.periodic", .type = boolean,
    .doc = "Bending rows wrap around (a circular die).", .default_text = "true for a circulant "
    "plant, else false"};

// ---- [disturbance]
inline constexpr KeyDecl disturbance_kind{.path = "disturbance.kind", .type = string,
    .doc = "The disturbance profile, applied as a step at t = 0.",
    .default_text = "\"periodic-ar1\" for a circulant plant, else \"flat-ar1\"",
    .choices = choices::disturbance};
inline constexpr KeyDecl disturbance_rho{.path = "disturbance.rho", .type = number,
    .doc = "Neighbour correlation rho_d.", .default_text = "0.8", .default_number = 0.8, .lo = -1,
    .hi = 1, .lo_open = true, .hi_open = true, .interval_message = true, .sweepable = true};
inline constexpr KeyDecl disturbance_sigma{.path = "disturbance.sigma", .type = number,
    .doc = "Scale sigma_d (> 0 unless kind = \"none\").", .default_text = "0.12",
    .default_number = 0.12, .lo = 0, .hi = bounds::kMaxMagnitude,
    .hi_note = "sums of its squares over a run would overflow", .unit = "profile units",
    .sweepable = true};

// ---- [identification]
inline constexpr KeyDecl id_mode{.path = "identification.mode", .type = string,
    .doc = "bump: run bump tests; given: use identification.parameters and gain_radius.",
    .default_text = "\"bump\"", .choices = choices::identification_mode};
inline constexpr KeyDecl id_tests{.path = "identification.tests", .type = integer,
    .doc = "Bump tests.", .default_text = "5", .default_number = 5, .lo = 1,
    .hi = limits::kMaxBumpTests,
    .sweepable = true};
inline constexpr KeyDecl id_actuators{.path = "identification.actuators", .type = indices,
    .doc = "0-based actuators every test steps together.", .default_text = "[n / 2]"};
inline constexpr KeyDecl id_actuators_per_test{.path = "identification.actuators_per_test",
    .type = index_lists, .doc = "Per test, the actuators it steps (instead of actuators; a "
    "general plant needs tests whose inputs span R^n)."};
inline constexpr KeyDecl id_alpha{.path = "identification.alpha", .type = number,
    .doc = "Bump size; 0: the largest the identification's constraint set allows.",
    .default_text = "1.0", .default_number = 1.0, .lo = 0, .hi = bounds::kMaxMagnitude,
    .lo_note = "0: largest allowed", .unit = "actuator units", .sweepable = true};
inline constexpr KeyDecl id_wait{.path = "identification.wait", .type = number,
    .doc = "Time per step (> theta + 5 tau); 0: theta + 8 tau.", .default_text = "0.0",
    .default_number = 0.0, .lo = 0, .hi = bounds::kMaxTime, .unit = kTime, .sweepable = true};
inline constexpr KeyDecl id_scans_per_test{.path = "identification.scans_per_test",
    .type = integer, .doc = "Steady-state scans per test (the paper: 1).", .default_text = "1",
    .default_number = 1, .lo = 1, .hi = limits::kMaxScansPerTest, .sweepable = true};
inline constexpr KeyDecl id_estimate_variance{.path = "identification.estimate_variance",
    .type = boolean, .doc = "Estimate the noise variance from the residuals (Student-t).",
    .default_text = "false", .default_number = 0};
inline constexpr KeyDecl id_fit_dynamics{.path = "identification.fit_dynamics", .type = boolean,
    .doc = "Fit tau and theta from the step responses.", .default_text = "true",
    .default_number = 1};
inline constexpr KeyDecl id_constraint_set{.path = "identification.constraint_set",
    .type = string, .doc = "The constraint set the bump tests respect.",
    .default_text = "\"CS-1\""};
inline constexpr KeyDecl id_parameters{.path = "identification.parameters", .type = numbers,
    .doc = "given: the model's c (1..n/2+1 entries; circulant plants only).",
    .lo = -bounds::kMaxMagnitude, .hi = bounds::kMaxMagnitude,
    .hi_note = "a gain sums up to n of them and the model refuses 1e100"};
inline constexpr KeyDecl id_gain_radius{.path = "identification.gain_radius", .type = numbers,
    .doc = "given: the 95% radius of each distinct gain.", .lo = 0,
    .hi = bounds::kMaxMagnitude, .hi_note = "the model refuses 1e100"};

// ---- [controllers.NAME]
inline constexpr KeyDecl ctl_kind{.path = "controllers.<name>.kind", .type = string,
    .doc = "Controller kind (built in: svd, qpf, loopshaping; external: any name).",
    .default_text = "the table's name"};
inline constexpr KeyDecl ctl_command{.path = "controllers.<name>.command", .type = string,
    .doc = "An external controller's executable (cdlab run starts it)."};
inline constexpr KeyDecl ctl_args{.path = "controllers.<name>.args", .type = strings,
    .doc = "Extra arguments of the external executable.", .default_text = "[]"};
inline constexpr KeyDecl ctl_strength{.path = "controllers.<name>.strength", .type = integer,
    .doc = "Ownership strength of its command writer.", .default_text = "10",
    .default_number = 10, .lo = 1, .hi = 29, .hi_note = "the identifier writes with 30",
    .interval_message = true, .sweep_note = "the ownership strength decides which writer DDS "
    "prefers, not a setting of the loop"};

// ---- [run]
inline constexpr KeyDecl run_duration{.path = "run.duration", .type = number,
    .doc = "A fixed clock: min_duration = max_duration = duration (not with either of them).",
    .lo = 0, .lo_open = true, .unit = kTime, .sweepable = true};
inline constexpr KeyDecl run_min_duration{.path = "run.min_duration", .type = number,
    .doc = "An arm runs at least this long.", .default_text = "60.0", .default_number = 60.0,
    .lo = 0, .lo_open = true, .unit = kTime, .sweepable = true};
inline constexpr KeyDecl run_max_duration{.path = "run.max_duration", .type = number,
    .doc = "An arm that has not settled ends here.", .default_text = "run.min_duration",
    .default_number = 60.0, .lo = 0, .lo_open = true, .unit = kTime, .sweepable = true};
inline constexpr KeyDecl run_settle_window{.path = "run.settle_window", .type = number,
    .doc = "sigma_final averages the last window (<= min_duration).", .default_text = "10.0",
    .default_number = 10.0, .lo = 0, .lo_open = true, .unit = kTime, .sweepable = true};
inline constexpr KeyDecl run_settle_tolerance{.path = "run.settle_tolerance", .type = number,
    .doc = "Settled: the windows' sigmas differ by at most this fraction (0: exactly equal).",
    .default_text = "0.02", .default_number = 0.02, .lo = 0,
    .lo_note = "a relative change of sigma", .sweepable = true};
inline constexpr KeyDecl run_closed_loop_noise{.path = "run.closed_loop_noise", .type = boolean,
    .doc = "Measurement noise in the closed-loop arms too.", .default_text = "false",
    .default_number = 0};
inline constexpr KeyDecl run_seed{.path = "run.seed", .type = integer,
    .doc = "cdlab run's seed unless --seed is given.", .default_text = "1", .default_number = 1,
    .lo = 0, .hi = 9223372036854775807.0,
    .sweep_note = "the seeds of a study are --first-seed .. --first-seed + --runs - 1 (run.seed "
                  "is cdlab run's default only)"};
inline constexpr KeyDecl run_wait_readers{.path = "run.wait_readers", .type = integer,
    .doc = "cdlab run waits for this many outside readers of Profile and AppliedInput "
           "(docs/INTEROP.md).", .default_text = "0", .default_number = 0, .lo = 0,
    .hi = limits::kMaxWaitReaders,
    .unit = "readers", .sweep_note = "the start gate of cdlab run; a study has none"};
inline constexpr KeyDecl run_wait_readers_timeout{.path = "run.wait_readers_timeout",
    .type = number, .doc = "Seconds the start gate waits before the run fails.",
    .default_text = "30.0", .default_number = 30.0, .lo = 0, .hi = 1e6, .lo_open = true,
    .interval_message = true, .unit = "seconds",
    .sweep_note = "the start gate of cdlab run; a study has none"};

// ---- [[arms]]
inline constexpr KeyDecl arm_name{.path = "arms[].name", .type = string,
    .doc = "The arm's name in reports (unique; not \"identification\").",
    .default_text = "CONTROLLER-CONSTRAINT_SET"};
inline constexpr KeyDecl arm_controller{.path = "arms[].controller", .type = string,
    .doc = "The controller instance active from sample 0.", .required = true};
inline constexpr KeyDecl arm_constraint_set{.path = "arms[].constraint_set", .type = string,
    .doc = "The constraint set of the arm.", .default_text = "\"CS-1\""};
inline constexpr KeyDecl arm_standby{.path = "arms[].standby", .type = string,
    .doc = "A hot-standby instance of the arm's controller.", .default_text = "none"};
inline constexpr KeyDecl arm_model{.path = "arms[].model", .type = string,
    .doc = "The model its controllers design for: the identification's, or the plant's own.",
    .default_text = "\"identified\"", .choices = choices::arm_model};
inline constexpr KeyDecl swap_at{.path = "arms[].swaps[].at", .type = number,
    .doc = "When the swap takes effect, from the arm's start (inside (0, min_duration)).",
    .unit = kTime, .required = true, .sweepable = true};
inline constexpr KeyDecl swap_to{.path = "arms[].swaps[].to", .type = string,
    .doc = "The controller instance that takes over.", .required = true};

// ---- [paper]
inline constexpr std::string_view kPaperNote =
    "the paper's numbers are printed beside ours, never used to compute anything";
inline constexpr KeyDecl paper_sigma{.path = "paper.sigma.<name>", .type = number,
    .doc = "The paper's sigma of an arm (\"initial\", \"svd\", ...).", .sweep_note = kPaperNote};
inline constexpr KeyDecl paper_model_gains{.path = "paper.model_gains", .type = numbers,
    .doc = "The paper's identified gains.", .sweep_note = kPaperNote};
inline constexpr KeyDecl paper_gain_radius{.path = "paper.gain_radius", .type = numbers,
    .doc = "The paper's gain radii.", .sweep_note = kPaperNote};
inline constexpr KeyDecl paper_design_fact{.path = "paper.design.<name>.<name>", .type = number,
    .doc = "A design fact per controller instance ([paper.design.svd] mu_total = 0.5416).",
    .sweep_note = kPaperNote};
}  // namespace keys
// clang-format on

/// The tables of the format, in the order docs print them.
std::span<const TableDecl> scenario_tables();
/// Every declared key, table by table.
std::vector<const KeyDecl*> scenario_keys();

/// The declaration of a concrete key given as its path segments: table and key names, an
/// array's element written with "[]" ("arms[]", "swaps[]"); a named table's name matches
/// "<name>" ({"constraint_sets", "CS-1", "u_max"}). nullptr: no declared key (a controller's own
/// setting, or none at all).
const KeyDecl* find_key(const std::vector<std::string>& segments);

/// The value as docs print it: shortest text that reads back as the same double.
std::string format_bound(double v);

}  // namespace cdlab::config
