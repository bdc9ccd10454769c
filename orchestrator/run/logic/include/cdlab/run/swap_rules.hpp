#pragma once
// The swap coordinator's decisions on an operator's request before any Control is sent
// (docs/PROTOCOL.md "Swaps", "Pause and resume"), apart from DDS: which requests are refused
// and why, which wait for a later arm (and at which sample they land), which act on the running
// arm now, and the samples a live swap or pause tries. The driver (swap_coordinator.cpp) keeps
// the arm's state, passes it in, and carries out what is decided (PAUSE, ACTIVATE, DEACTIVATE,
// RESUME and their answers).
//
//   refused   not an instance of the scenario, no arm running and none named, an unknown arm,
//             an arm with a hot standby (it takes no swaps), an arm that is over, a sample
//             outside the arm (at or past its maximum; compared unsigned, so a value above 2^63
//             off the wire is never taken for a negative sample), one that has passed, a pause
//             while paused, a resume while not paused.
//   pending   a swap for a later arm, or for this arm before its plant starts: it lands at the
//             request's sample, or --swap-lead samples into the arm when it names none.
//   live      a swap or pause for the running arm: the driver tries candidate() samples.
//
// Pure: no DDS; the arm's progress is passed in.

#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/run/control_book.hpp"

namespace cdlab::run {

/// The arm as the swap coordinator and the sample joiner know it when a request is handled.
struct ArmProgress {
  int current = -1;       ///< index of the arm begun last (-1: none yet)
  int finished = 0;       ///< arms 0 .. finished - 1 are over
  bool running = false;   ///< its plant was started and it is not over
  bool paused = false;    ///< an operator's pause is in force ...
  long long pause_k = 0;  ///< ... before this sample
  long long last_k = -1;  ///< the last new Profile of the arm (-1: none yet)
  bool complete = false;  ///< every sample of the arm was joined (settled, or its maximum)
  long long joined = 0;   ///< samples joined so far
};

/// What to do with a request.
struct SwapDecision {
  enum class Action {
    refuse,   ///< answer FAULT `why`
    pending,  ///< swap: keep for arm `arm`, landing at sample `k`
    live,     ///< act on the running arm now (swap, pause or resume)
  } action = Action::refuse;
  std::string why;
  std::string arm;
  long long k = 0;
};

class SwapRules {
 public:
  /// `swap_lead` (> 0): how far ahead of the plant a sample chosen by the orchestrator lies.
  /// `s` is kept by reference: it must outlive this object (a temporary is refused).
  SwapRules(const config::Scenario& s, long long swap_lead);
  SwapRules(config::Scenario&&, long long) = delete;

  /// The decision on `r` for the arms' state `a`.
  SwapDecision decide(const OperatorRequest& r, const ArmProgress& a) const;
  /// Why no request can act on the running arm now (empty: one can).
  std::string not_live(const ArmProgress& a) const;
  /// The sample a request for `at` (0: the orchestrator chooses) tries at its `attempt`-th
  /// try: `at` itself, or swap_lead samples ahead of the plant (last_k), twice as far each try.
  long long candidate(unsigned long long at, int attempt, long long last_k) const;
  /// The arm's maximum of samples.
  long long arm_samples() const { return samples_; }

 private:
  SwapDecision decide_swap(const OperatorRequest& r, const ArmProgress& a) const;
  SwapDecision decide_pause(const OperatorRequest& r, const ArmProgress& a) const;
  SwapDecision decide_resume(const ArmProgress& a) const;
  const config::ArmSpec& arm(const ArmProgress& a) const;
  static SwapDecision refuse(std::string why) {
    return {SwapDecision::Action::refuse, std::move(why), {}, 0};
  }

  const config::Scenario& s_;
  long long swap_lead_;
  long long samples_;
  std::vector<std::string> instances_, arm_names_;
};

}  // namespace cdlab::run
