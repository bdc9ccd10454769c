#pragma once
// `cdlab run` over DDS: starts (or, with attach, finds) the components, drives the phases of
// the experiment through Control, records everything and returns the same result structure
// as the in-process experiment, so reports and tests treat both alike.

#include <chrono>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/cli_options.hpp"
#include "cdlab/experiment/in_process.hpp"

namespace cdlab::orchestrator {

struct RunOptions {
  std::string out_dir;               ///< run folder
  std::uint64_t seed = 1;
  bool attach = false;               ///< use components already running (other hosts, compose)
  dds::DdsOptions dds;               ///< domain, partition, network
  std::string bin_dir;               ///< where cdlab-plant & co are (default: beside cdlab)
  std::chrono::seconds discovery_timeout{20};
  std::chrono::seconds phase_timeout{300};  ///< any phase without progress this long fails
  int swap_lead = 20;                ///< live swaps take effect this many samples ahead
  bool shutdown_components = true;   ///< SHUTDOWN the components at the end (not in attach)
  std::vector<std::string> components{"plant", "identifier", "svd", "qpf"};
};

/// Runs the scenario. Throws std::runtime_error naming the component on a failure (died,
/// never appeared, fault, timeout); children are stopped in every case.
experiment::ExperimentResult run_over_dds(const config::Scenario& s, const RunOptions& options);

/// `cdlab swap --to X [--arm A] [--at-sample K]`: asks the orchestrator of the run on this
/// domain/partition to hand the loop to controller X at sample K of arm A (defaults: the arm
/// running, swap_lead samples ahead). Returns the orchestrator's answer; throws when it
/// refused or did not answer.
std::string request_swap(const dds::DdsOptions& dds, const std::string& to, const std::string& arm,
                         unsigned long long at_sample, std::chrono::seconds timeout);

}  // namespace cdlab::orchestrator
