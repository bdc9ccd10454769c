#pragma once
// The phase runner's watch over a running arm (docs/PROTOCOL.md "Lockstep"), apart from DDS:
// from the sample joiner's progress, whether the arm goes on or fails, and whom to blame.
//
//   no progress   no Profile (new or re-published) for longer than progress_timeout: the plant
//                 is gone or stuck (checked first: it says the more basic thing).
//   silent        the plant re-publishes a Profile nobody answered (repeats > 0) and no new
//                 AppliedInput came for longer than silence_timeout: the controller in charge
//                 stopped answering the plant.
//
// An operator's pause holds the plant on purpose: the driver restarts the joiner's progress
// timers while paused, so neither fires then. Pure: no DDS; the time is passed in.

#include <chrono>

#include "cdlab/core/timeout.hpp"

namespace cdlab::run {

class ArmWatch {
 public:
  using Clock = std::chrono::steady_clock;
  enum class Verdict { running, no_progress, silent };

  /// Both timeouts must be positive; throws std::invalid_argument naming the offending one.
  ArmWatch(core::Timeout progress_timeout, core::Timeout silence_timeout);

  /// The arm at `now`: the last Profile at `last_progress`, the last new AppliedInput at
  /// `last_applied_progress`, `repeats` re-published Profiles since.
  Verdict judge(Clock::time_point now, Clock::time_point last_progress,
                Clock::time_point last_applied_progress, int repeats) const;

 private:
  core::Timeout progress_timeout_, silence_timeout_;
};

}  // namespace cdlab::run
