#include "cdlab/config/scenario_keys.hpp"

#include "cdlab/core/settings_table.hpp"

namespace cdlab::config {
namespace {

using namespace keys;

// Each table lists its keys in the order docs print them; the parser refuses any other key in
// a closed table.
constexpr const KeyDecl* kScenario[] = {&scenario_name, &scenario_description};
constexpr const KeyDecl* kPlant[] = {
    &plant_n,           &plant_structure,      &plant_parameters,
    &plant_matrix,      &plant_matrix_file,    &plant_tau,
    &plant_theta,       &plant_sample_time,    &plant_noise_variance,
    &plant_integration, &plant_cvode_max_steps};
constexpr const KeyDecl* kConstraintSet[] = {&cs_u_min, &cs_u_max, &cs_bend_limit, &cs_periodic};
constexpr const KeyDecl* kDisturbance[] = {&disturbance_kind, &disturbance_rho, &disturbance_sigma};
constexpr const KeyDecl* kIdentification[] = {
    &id_mode,         &id_tests,          &id_actuators,      &id_actuators_per_test,
    &id_alpha,        &id_wait,           &id_scans_per_test, &id_estimate_variance,
    &id_fit_dynamics, &id_constraint_set, &id_parameters,     &id_gain_radius};
constexpr const KeyDecl* kController[] = {&ctl_kind, &ctl_command, &ctl_args, &ctl_strength};
constexpr const KeyDecl* kRun[] = {
    &run_duration,      &run_min_duration,     &run_max_duration,
    &run_settle_window, &run_settle_tolerance, &run_closed_loop_noise,
    &run_seed,          &run_wait_readers,     &run_wait_readers_timeout};
constexpr const KeyDecl* kArm[] = {&arm_name, &arm_controller, &arm_constraint_set, &arm_standby,
                                   &arm_model};
constexpr const KeyDecl* kSwap[] = {&swap_at, &swap_to};
constexpr const KeyDecl* kPaper[] = {&paper_model_gains, &paper_gain_radius};
constexpr const KeyDecl* kPaperSigma[] = {&paper_sigma};
constexpr const KeyDecl* kPaperDesign[] = {&paper_design_fact};

constexpr TableDecl kTables[] = {
    {.path = "scenario",
     .doc = "What the experiment is called.",
     .keys = kScenario,
     .required = true},
    {.path = "plant",
     .doc = "The simulated process: n lanes, y = G u(t - theta) through a "
            "first-order lag tau, sampled every Ts with noise.",
     .keys = kPlant,
     .required = true},
    {.path = "constraint_sets.<name>",
     .doc = "A named set of actuator limits (default: CS-1 and CS-2 of the paper).",
     .keys = kConstraintSet},
    {.path = "disturbance", .doc = "The disturbance every arm starts from.", .keys = kDisturbance},
    {.path = "identification",
     .doc = "How the model is obtained: bump tests or given.",
     .keys = kIdentification},
    {.path = "controllers.<name>",
     .doc = "A controller instance; the keys below are the run's, every other key is the "
            "setting of its kind (\"Controller settings\" below, validated by the controller).",
     .keys = kController,
     .closed = false},
    {.path = "run", .doc = "How long arms run and when they count as settled.", .keys = kRun},
    {.path = "arms[]",
     .doc = "One closed-loop experiment per [[arms]] table (at least one).",
     .keys = kArm,
     .required = true},
    {.path = "arms[].swaps[]",
     .doc = "Scheduled controller swaps of an arm: swaps = [{at, to}].",
     .keys = kSwap},
    {.path = "paper",
     .doc = "The paper's numbers, printed beside ours (never computed with).",
     .keys = kPaper},
    {.path = "paper.sigma",
     .doc = "The paper's sigma per arm.",
     .keys = kPaperSigma,
     .closed = false},
    {.path = "paper.design.<name>",
     .doc = "The paper's design facts of an instance.",
     .keys = kPaperDesign,
     .closed = false},
};

// "arms[3]" -> "arms[]": the declarations write an array element without its index.
std::string without_index(const std::string& segment) {
  const auto open = segment.find('[');
  return open == std::string::npos ? segment : segment.substr(0, open) + "[]";
}

bool matches(std::string_view pattern, const std::vector<std::string>& segments) {
  std::size_t i = 0;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = pattern.find('.', start);
    const std::string_view part =
        pattern.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start);
    if (i == segments.size()) return false;
    const std::string seg = without_index(segments[i]);
    if (part != "<name>" && part != seg) return false;
    ++i;
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return i == segments.size();
}

}  // namespace

std::span<const TableDecl> scenario_tables() { return kTables; }

std::vector<const KeyDecl*> scenario_keys() {
  std::vector<const KeyDecl*> out;
  for (const TableDecl& t : kTables) out.insert(out.end(), t.keys.begin(), t.keys.end());
  return out;
}

const KeyDecl* find_key(const std::vector<std::string>& segments) {
  for (const TableDecl& t : kTables)
    for (const KeyDecl* k : t.keys)
      if (matches(k->path, segments)) return k;
  return nullptr;
}

std::string format_bound(double v) { return core::format_number(v == 0 ? 0.0 : v); }

}  // namespace cdlab::config
