// cdlab: the user's entry point. Runs the paper's experiments over DDS (starting every
// component itself, or attaching to components running elsewhere), Monte Carlo studies with
// the in-process cores, live controller swaps, and checks of scenarios and of who is up.
// Each subcommand is a file of its own (subcommand.hpp); this only dispatches.

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/process/child_process.hpp"
#include "subcommand.hpp"

using namespace cdlab;

int main(int argc, char** argv) {
  CLI::App app{"cdlab: cross-directional control testbed (Featherstone & Braatz 1997)"};
  app.require_subcommand(1);
  std::vector<std::unique_ptr<cli::Subcommand>> commands;
  for (auto* add :
       {cli::add_run, cli::add_montecarlo, cli::add_sweep, cli::add_merge, cli::add_report,
        cli::add_swap, cli::add_pause, cli::add_resume, cli::add_status, cli::add_dashboard,
        cli::add_scenarios, cli::add_check, cli::add_schema, cli::add_security})
    commands.push_back(add(app));

  CLI11_PARSE(app, argc, argv);

  for (const auto& command : commands) {
    if (!command->parsed()) continue;
    // Bad network or security settings are bad options: refused before anything starts.
    if (const dds::DdsOptions* d = command->participant_options()) try {
        d->network.validate();
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "cdlab %s: %s\n", command->name().c_str(), e.what());
        return 2;
      }
    try {
      return command->run();
    } catch (const config::ScenarioError& e) {
      std::fprintf(stderr, "cdlab: scenario error: %s\n", e.what());
      return 2;
    } catch (const std::exception& e) {
      orchestrator::terminate_all_children();
      std::fprintf(stderr, "cdlab: %s\n", e.what());
      return 1;
    }
  }
  return 0;
}
