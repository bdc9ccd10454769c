#pragma once
// The phases of a run (docs/PROTOCOL.md "Phases of a run"):
//
//   listen            before anything starts: listens for kListenForOthers for another run on
//                     the domain and partition (check_alone); throws naming it
//   discover          every component of the run has sent a Status (discovery_timeout),
//                     still refusing another run
//   wait_readers      the start gate (--wait-readers N, run.wait_readers): until N readers
//                     outside the run's own participants matched Profile and AppliedInput
//                     (ReaderCensus), at most wait_readers_timeout; then an "observers" event
//   identify          RESET * (arm "identification"); mode "bump": IDENTIFY identifier at 0,
//                     START plant (no end); the run's ProcessModel and Status DONE of the
//                     identifier (progress_timeout), then STOP plant. Mode "given": the
//                     identifier publishes the model at RESET.
//   collect_designs   every controller instance's ControllerDesign for that model
//                     (design_timeout); recorded as "design" events
//   collect_arm_designs  after the RESET of an oracle arm (model = "true"): the design each
//                     of its controllers made for the true model with the arm's constraint set
//                     (design_timeout), into res.arm_designs; "design" events with the arm
//   run_arm           RESET * (the arm), ACTIVATE its controller at 0, the scheduled swaps,
//                     START plant until the arm's maximum of samples; every sample joined
//                     into the arm's recorder (progress_timeout, silence_timeout) until it is
//                     done; then the plant reports "finished" by itself (maximum reached) or
//                     after STOP at the sample the arm settled at (end_plant_arm)
//   finish            STOP * (answers awaited); SHUTDOWN * and the children's exit when the
//                     orchestrator started them
//   abort             after an error: STOP * (best effort, short: answers awaited only from
//                     the components still there), so attached components do not keep
//                     stepping
// Swap requests are answered while any phase waits.

#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "run_loop.hpp"
#include "swap_coordinator.hpp"

namespace cdlab::orchestrator {

class PhaseRunner {
 public:
  PhaseRunner(const config::Scenario& s, RunLoop& loop, SwapCoordinator& swaps);

  void listen();
  void discover();
  void wait_readers();
  void identify(experiment::ExperimentResult& res);
  void collect_designs(experiment::ExperimentResult& res);
  void run_arm(std::size_t index, experiment::ExperimentResult& res);
  void collect_arm_designs(const config::ArmSpec& arm, experiment::ExperimentResult& res);
  void finish();
  /// Never throws.
  void abort(const std::string& why) noexcept;

 private:
  /// pump() and the swap requests that came.
  void tick(std::chrono::milliseconds wait);
  /// Throws when another run uses the domain and partition: another orchestrator that is
  /// starting or running, or a live component busy in another run.
  void check_alone() const;
  /// A component or another orchestrator was first seen within kHistorySettle.
  bool settling() const;
  /// The run's components less those lost to a failover.
  std::vector<std::string> present() const;
  /// Waits until the plant's state word is `word` (progress_timeout).
  void wait_plant_state(const std::string& word, const std::string& what);
  /// The arm settled after `end` samples: STOP plant at `end` (it finishes where it is) and
  /// a "settled" event in the record.
  void end_plant_arm(const config::ArmSpec& arm, long long end);
  /// The plant's Status.published at the end of phase `phase` into the run record (table
  /// `published`): what it wrote, so an observer can tell a loss from a short run.
  void record_published(const std::string& phase);

  const config::Scenario& s_;
  RunLoop& loop_;
  SwapCoordinator& swaps_;
  std::vector<std::string> summary_;  // failovers and refused commands, printed by finish()
};

}  // namespace cdlab::orchestrator
