// cdlab-plant: the plant node (docs/PROTOCOL.md). Normally armed by a Control RESET from the
// orchestrator; with --scenario it arms itself at start (and with --start also starts the
// clock) so it can run standalone against any controller.
//
// Exit codes: 0 on SHUTDOWN or SIGINT/SIGTERM; 1 on an unrecoverable DDS error (or a --timeline
// file that could not be written at exit); 2 on a malformed option or scenario (the message
// names the option or the scenario key).

#include <sched.h>
#include <sys/mman.h>
#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>

#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/sample_timeline.hpp"
#include "plant_node.hpp"

namespace {

using cdlab::plant_node::PlantNode;
using cdlab::plant_node::PlantNodeOptions;

cdlab::plant::ArmSetup standalone_setup(const cdlab::config::Scenario& s, const std::string& arm) {
  if (arm == "identification") return cdlab::plant::identification_setup(s);
  for (const auto& spec : s.run.arms)
    if (spec.name == arm) return cdlab::plant::arm_setup(s, spec);
  std::string known = "identification";
  for (const auto& spec : s.run.arms) known += ", " + spec.name;
  throw std::invalid_argument("--arm: no arm named \"" + arm + "\" in scenario " + s.name +
                              " (known: " + known + ")");
}

/// SCHED_FIFO at `priority` for this thread and every thread created after it (Cyclone's
/// receive and event threads inherit it), and all pages locked in memory: on a loaded machine
/// the time-sharing scheduler leaves a paced plant tens of ms late (bench/README.md). An empty
/// string on success, else why it failed.
std::string enter_realtime_scheduling(int priority) {
  sched_param p{};
  p.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &p) != 0)
    return "--rt-priority " + std::to_string(priority) +
           ": sched_setscheduler(SCHED_FIFO): " + std::strerror(errno) +
           " (needs CAP_SYS_NICE or an rtprio limit)";
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    return "--rt-priority " + std::to_string(priority) + ": mlockall: " + std::strerror(errno) +
           " (needs CAP_IPC_LOCK or a memlock limit)";
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cdlab-plant: the CD plant over DDS (lockstep by default, --realtime optional)"};
  PlantNodeOptions options;
  std::string scenario_name;
  std::optional<std::uint64_t> seed;
  std::string arm = "identification";
  std::string run_id = "standalone";
  bool start = false;
  int rt_priority = 0;
  std::string timeline_path;
  cdlab::dds::add_dds_options(app, options.dds, "plant");
  app.add_option("--id", options.id, "component id on Status")->capture_default_str();
  app.add_flag("--realtime", options.realtime,
               "pace to the wall clock (one sample per Ts/speed s) instead of lockstep");
  app.add_option("--speed", options.speed, "wall-clock speed factor (real time, open loop)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--timeout-ms", options.timeout_ms,
                 "lockstep: re-publish Profile k when no command answered it within this time")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  app.add_option("--rt-priority", rt_priority,
                 "run under SCHED_FIFO at this priority (1-99) with memory locked, for --realtime "
                 "on a busy machine (needs CAP_SYS_NICE)")
      ->check(CLI::Range(1, 99));
  app.add_option("--scenario", scenario_name,
                 "scenario file or shipped name to arm with at start (standalone use)");
  app.add_option("--seed", seed, "standalone: seed of the run (default: the scenario's)")
      ->check(cdlab::dds::UnsignedInteger);
  app.add_option("--arm", arm, "standalone: arm of the scenario (or \"identification\")")
      ->capture_default_str();
  app.add_option("--run-id", run_id, "standalone: run id")->capture_default_str();
  app.add_flag("--start", start, "standalone: start the clock at once (needs --scenario)");
  app.add_option("--timeline", timeline_path,
                 "benchmarking aid: write the instants of each lockstep sample (CLOCK_MONOTONIC) "
                 "to this file at exit (bench_timeline, bench/README.md)");
  app.callback([&] {
    if (start && scenario_name.empty()) throw CLI::ValidationError("--start", "needs --scenario");
  });
  if (const auto rc = cdlab::dds::parse_command_line(app, argc, argv, "cdlab-plant", &options.dds))
    return *rc;

  if (rt_priority > 0) {
    if (const std::string why = enter_realtime_scheduling(rt_priority); !why.empty()) {
      std::fprintf(stderr, "cdlab-plant: %s\n", why.c_str());
      return 2;
    }
  }

  std::optional<cdlab::dds::TimelineRecorder> timeline;
  if (!timeline_path.empty()) {
    try {
      timeline.emplace(timeline_path, "plant");
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "cdlab-plant: %s\n", e.what());
      return 2;
    }
  }

  std::optional<cdlab::config::Scenario> scenario;
  cdlab::plant::ArmSetup setup;
  if (!scenario_name.empty()) {
    try {
      scenario = cdlab::config::load_scenario(scenario_name);
      setup = standalone_setup(*scenario, arm);
      // Resolve the constraint set now so a bad one is an option error, not a runtime fault.
      (void)scenario->constraint_set(setup.constraint_set);
    } catch (const cdlab::config::ScenarioError& e) {
      std::fprintf(stderr, "cdlab-plant: scenario %s: %s (key %s)\n", scenario_name.c_str(),
                   e.what(), e.key().c_str());
      return 2;
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "cdlab-plant: %s\n", e.what());
      return 2;
    }
  }

  try {
    PlantNode node(options);
    if (timeline) node.set_timeline(&timeline->timeline());
    if (scenario) {
      const std::uint64_t s = seed.value_or(scenario->run.seed);
      try {
        node.arm(std::move(*scenario), s, setup, run_id);
      } catch (const cdlab::config::ScenarioError& e) {
        std::fprintf(stderr, "cdlab-plant: scenario %s: %s (key %s)\n", scenario_name.c_str(),
                     e.what(), e.key().c_str());
        return 2;
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "cdlab-plant: scenario %s: %s\n", scenario_name.c_str(), e.what());
        return 2;
      }
      if (start) node.start();
    }
    const int rc = node.run();
    if (timeline) timeline->flush();
    return rc;
  } catch (const cdlab::dds::DdsError& e) {
    std::fprintf(stderr, "cdlab-plant: DDS: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cdlab-plant: %s\n", e.what());
    return 1;
  }
}
