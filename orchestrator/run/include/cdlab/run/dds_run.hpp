#pragma once
// `cdlab run` over DDS: starts (or, with attach, finds) the components, drives the phases of
// the experiment through Control (docs/PROTOCOL.md), records everything and returns the same
// result structure as the in-process experiment, so reports and tests treat both alike.
//
// The pieces (orchestrator/src): control_channel (Control out, Status in, answers and
// heartbeats), sample_joiner (Profile + AppliedInput of the run into the arm's recorder and
// the run record), design_collector (ProcessModel and ControllerDesign), swap_coordinator
// (scheduled, pending and live swaps), phase_runner (identification, arms, the end) and
// run_loop (the wait set, supervision of the children, signals) that ties them together.
// Which components a run has and how they are started: components.hpp. `cdlab swap` and
// `cdlab status`: remote.hpp.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/cli_options.hpp"
#include "cdlab/experiment/in_process.hpp"

namespace cdlab::orchestrator {

/// Timeouts are kept in milliseconds (the CLI takes seconds with fractions).
using Timeout = std::chrono::milliseconds;

struct RunOptions {
  std::string out_dir;  ///< run folder
  std::uint64_t seed = 1;
  bool attach = false;               ///< use components already running (other hosts, compose)
  dds::DdsOptions dds;               ///< domain, partition, network
  std::string bin_dir;               ///< where cdlab-plant & co are (default: beside cdlab)
  Timeout discovery_timeout{20000};  ///< every component's first Status (--discovery-timeout)
  Timeout answer_timeout{30000};     ///< how long a Control may go unanswered (--answer-timeout)
  Timeout progress_timeout{30000};   ///< no new sample in identification or an arm
                                     ///< (--progress-timeout)
  Timeout design_timeout{60000};     ///< every instance's ControllerDesign after the model
                                     ///< (--design-timeout)
  Timeout silence_timeout{10000};    ///< the controller in charge stopped answering the plant
                                     ///< (--silence-timeout)
  Timeout heartbeat_timeout{5000};   ///< --attach: a component sent no Status this long
                                     ///< (--heartbeat-timeout)
  int swap_lead = 20;                ///< live swaps take effect this many samples ahead
  /// The start gate (--wait-readers, --wait-readers-timeout): unset, the scenario's
  /// run.wait_readers and run.wait_readers_timeout.
  std::optional<int> wait_readers;
  std::optional<Timeout> wait_readers_timeout;
  bool shutdown_components = true;  ///< SHUTDOWN the children at the end (never in attach)

  /// Throws std::invalid_argument naming the option of a timeout that is not > 0 or a
  /// swap_lead < 1.
  void validate() const;
};

/// Runs the scenario. Throws std::runtime_error naming the component on a failure (died,
/// never appeared, fault, timeout); the components are told to STOP (best effort) and the
/// children are stopped in every case.
experiment::ExperimentResult run_over_dds(const config::Scenario& s, const RunOptions& options);

}  // namespace cdlab::orchestrator
