#pragma once
// Controller swaps (docs/PROTOCOL.md "Swaps"). The arm's core::OwnershipTimeline (the rule the
// plant's guard and the command writers apply) says which controller instance owns which
// samples: its controller from 0, then every swap: the incoming on from K, the outgoing off.
//
//   scheduled   before an arm's START: the scenario's swaps and the pending requests for the
//               arm, sorted by K: ACTIVATE the incoming and DEACTIVATE the outgoing (whoever
//               owns K - 1) at K, both answered READY.
//   pending     a request for a later arm, or for this arm before its plant starts: kept and
//               sent with that arm's scheduled swaps.
//   live        a request for the running arm: PAUSE plant at K (a FAULT answer: K has
//               passed; a chosen K is moved on and tried again), ACTIVATE the incoming and
//               DEACTIVATE the outgoing at K (and the incoming at the next switch after K),
//               then RESUME plant.
//   pause       an operator's PAUSE for the running arm (docs/PROTOCOL.md "Pause and
//               resume"): PAUSE plant at K (K chosen like a swap's, or the request's), the
//               event "paused" at K; the run's progress and silence timeouts hold while paused.
//               A swap while paused lands at K or later without a PAUSE of its own (the plant
//               cannot pass K before RESUME); one before K is refused.
//   resume      RESUME plant, the event "resumed".
// Every request is answered with Status READY (k = K, "swap to X at sample K of arm A") or
// FAULT (why: not an instance of the scenario, an unknown or finished arm, a sample outside
// the arm or one that has passed). "Outside the arm" is past its maximum; a swap accepted for
// a sample after min_duration does not happen when the arm settles before it.
// The decisions before any Control (refusals, pending or live, the samples tried) are
// run::SwapRules's (cdlab_run_logic, no DDS); this class carries them out.

#include <map>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/ownership_timeline.hpp"
#include "cdlab/run/swap_rules.hpp"
#include "run_loop.hpp"

namespace cdlab::orchestrator {

class SwapCoordinator {
 public:
  SwapCoordinator(const config::Scenario& s, RunLoop& loop);

  /// Arm `index` of the scenario begins (before its RESET): its timeline starts with its
  /// controller.
  void begin_arm(std::size_t index);
  /// Sends the arm's scheduled swaps (the scenario's and the pending requests) and expects
  /// them on the data path. Call after the arm's ACTIVATE at 0, before START.
  void schedule();
  /// The plant's clock runs: requests for this arm are live swaps from now on.
  void plant_started() { running_ = true; }
  /// The running arm is over.
  void end_arm();

  /// Answers every queued request (a live swap waits for the answers it needs).
  void process_requests();

  /// The controller instance owning sample k of the running arm.
  std::string in_charge(long long k) const;
  /// An operator's pause of the running arm was accepted and not yet resumed (the plant
  /// stops, or has stopped, before that sample).
  bool paused() const { return paused_; }

 private:
  struct Outcome {
    Reply reply;
    unsigned long long k = 0;
  };
  Outcome handle(const OperatorRequest& r);
  Outcome live_swap(const std::string& to, unsigned long long at);
  Outcome pause(const OperatorRequest& r);
  Outcome resume_request();
  /// The arms' state as rules_ reads it.
  run::ArmProgress progress() const;
  /// ACTIVATE `to` at K; its answer.
  Reply activate(long long k, const std::string& to);
  /// After `to` accepted K: DEACTIVATE the outgoing (the owner of K - 1) at K and, when a later
  /// switch hands the loop to someone else, `to` at that switch; the READYs are awaited and the
  /// timeline gets K -> to. Returns the outgoing.
  std::string hand_over(long long k, const std::string& to);
  void resume();
  /// The sample a request for `at` tries at its `attempt`-th try (SwapRules::candidate).
  long long candidate(unsigned long long at, int attempt) const;
  /// PAUSE plant at k; its answer.
  Reply pause_plant(long long k);
  const config::ArmSpec& arm() const;
  Outcome refuse(std::string why) const { return {Reply{false, std::move(why)}, 0}; }

  const config::Scenario& s_;
  RunLoop& loop_;
  run::SwapRules rules_;            ///< which requests are refused, pending or live
  int current_ = -1;                ///< index of the arm begun last (-1: none yet)
  bool running_ = false;            ///< its plant was started and it is not over
  bool paused_ = false;             ///< an operator's pause is in force
  long long pause_k_ = 0;           ///< ... before this sample
  int finished_ = 0;                ///< arms 0 .. finished_ - 1 are over
  core::OwnershipTimeline owners_;  ///< the running arm's, as sent to its components
  std::map<std::string, std::map<long long, std::string>> pending_;  ///< by arm: K -> incoming
};

}  // namespace cdlab::orchestrator
