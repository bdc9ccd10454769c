#pragma once
// `cdlab run` over DDS: starts (or, with attach, finds) the components, drives the phases of
// the experiment through Control (docs/PROTOCOL.md), records everything and returns the same
// result structure as the in-process experiment, so reports and tests treat both alike.
//
// The pieces (orchestrator/run/src, private): control_channel (Control out, Status in, answers and
// heartbeats), sample_joiner (Profile + AppliedInput of the run into the arm's recorder and
// the run record), design_collector (ProcessModel and ControllerDesign), swap_coordinator
// (scheduled, pending and live swaps), phase_runner (identification, arms, the end) and
// run_loop (the wait set, supervision of the children, signals) that ties them together.
// Its options: run_options.hpp. Which components a run has and how they are started:
// components.hpp. `cdlab swap`, `cdlab pause`, `cdlab resume` and `cdlab status`:
// cdlab/remote/remote.hpp.

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "cdlab/run/run_options.hpp"

namespace cdlab::orchestrator {

/// Runs the scenario. Throws std::runtime_error naming the component on a failure (died,
/// never appeared, fault, timeout); the components are told to STOP (best effort) and the
/// children are stopped in every case.
experiment::ExperimentResult run_over_dds(const config::Scenario& s, const RunOptions& options);

}  // namespace cdlab::orchestrator
