#pragma once
// The components of a run (docs/PROTOCOL.md "Identity"): plant, identifier and one per
// controller instance of the scenario, and how `cdlab run` starts them.
//
//   plant, identifier      <bin_dir>/cdlab-plant, <bin_dir>/cdlab-identifier
//   built-in instance      <bin_dir>/cdlab-controller --controller KIND --id NAME --strength S
//                          (its kind is registered in controllers::builtin_controllers() and
//                          it names no command)
//   external instance      COMMAND ARGS... --id NAME --strength S (COMMAND: a path, or a name
//                          looked up on PATH)
// Every one also gets the DDS options of the run (--domain, --partition, network).

#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/timeout.hpp"
#include "cdlab/dds/cli_options.hpp"

namespace cdlab::orchestrator {

/// The DDS options of a child process of `cdlab run` as arguments (--domain, --partition,
/// --liveliness-grace, --security, the network options): its components and its dashboard.
std::vector<std::string> dds_arguments(const dds::DdsOptions& d);

/// The component ids of a run of `s`: plant, identifier, then the controller instances
/// ([controllers.NAME], by name).
std::vector<std::string> run_components(const config::Scenario& s);

/// How one component is started.
struct LaunchSpec {
  std::string id;                 ///< component id
  std::vector<std::string> argv;  ///< argv[0] is the executable's path
};

/// The launch of every component of `s` (run_components order). Throws std::runtime_error
/// naming the component when a cdlab executable is missing from `bin_dir`, and
/// config::ScenarioError when an external command cannot be run.
std::vector<LaunchSpec> launch_plan(const config::Scenario& s, const std::string& bin_dir,
                                    const dds::DdsOptions& dds);

/// The executable an external controller's `command` stands for: a path containing '/' as
/// given (relative to the working directory), a bare name looked up on PATH. Throws
/// config::ScenarioError naming `key` when it does not exist or is not executable.
std::string resolve_executable(const std::string& command, const std::string& key);

/// The settings check of `cdlab check` and `cdlab run`: every built-in instance is built with
/// each constraint set it is used with (config::validate_controllers; throws
/// config::ScenarioError naming the key, e.g. controllers.qpf.beta), then every external
/// instance's executable runs with `ARGS... --check-scenario FILE --id NAME` (its output goes
/// to this process's stdout/stderr); a non-zero exit throws config::ScenarioError naming the
/// instance and the exit code, no exit within `timeout` std::runtime_error.
void check_controllers(const config::Scenario& s, core::Timeout timeout);

}  // namespace cdlab::orchestrator
