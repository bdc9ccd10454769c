#pragma once
// Talking to a run from outside (docs/PROTOCOL.md "Swaps", "Pause and resume"): `cdlab swap`
// asks the orchestrator of a run for a live swap, `cdlab pause` / `cdlab resume` to hold the
// running arm and let it go on; `cdlab status` shows who is up on a domain/partition and whether a
// plant is publishing.

#include <string>
#include <vector>

#include "cdlab/core/timeout.hpp"
#include "cdlab/dds/cli_options.hpp"

namespace cdlab::orchestrator {

/// The orchestrator's answer to a swap request.
struct SwapAnswer {
  bool accepted = false;     ///< Status READY (true) or FAULT (false)
  unsigned long long k = 0;  ///< the sample chosen (accepted)
  std::string run_id;        ///< the run that answered
  std::string detail;        ///< "swap to X at sample K of arm A", or why it was refused
};

/// `cdlab swap --to X [--arm A] [--at-sample K]`: asks the orchestrator of the run on this
/// domain/partition, with Control SWAP, to hand the loop to controller instance X at sample K
/// of arm A (defaults: the arm running, --swap-lead samples ahead). Returns its answer (READY
/// or FAULT, told apart by the Status kind); throws std::runtime_error when no run is found or
/// it does not answer within `timeout`.
SwapAnswer request_swap(const dds::DdsOptions& dds, const std::string& to, const std::string& arm,
                        unsigned long long at_sample, core::Timeout timeout);

/// `cdlab pause [--at-sample K]`: asks the orchestrator, with Control PAUSE, to hold the
/// running arm before sample K (default: --swap-lead samples ahead; docs/PROTOCOL.md "Pause and
/// resume"). Lockstep only: a real-time plant refuses. Answer and errors as request_swap.
SwapAnswer request_pause(const dds::DdsOptions& dds, unsigned long long at_sample,
                         core::Timeout timeout);
/// `cdlab resume`: Control RESUME to the orchestrator; the paused arm goes on.
SwapAnswer request_resume(const dds::DdsOptions& dds, core::Timeout timeout);

/// What `cdlab status` saw on a domain/partition while listening.
struct BusSnapshot {
  struct Seen {
    std::string component;
    std::string run_id;
    std::string state;  ///< the state word of its latest Status
  };
  std::vector<Seen> components;  ///< by component id
  long long profiles = 0;        ///< Profile samples (any run) published while listening
  long long applied = 0;         ///< AppliedInput samples (any run) published while listening
};

/// Listens for `duration`: the components whose Status arrived (with their latest state word)
/// and how many Profiles and AppliedInputs were published meanwhile.
BusSnapshot listen(const dds::DdsOptions& dds, core::Timeout duration);

}  // namespace cdlab::orchestrator
