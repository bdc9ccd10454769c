#pragma once
// The sample joiner's decisions (docs/PROTOCOL.md "Lockstep"), apart from DDS and the run
// record: which Profile and AppliedInput make sample k of an arm, and in what order samples are
// handed on. The driver (orchestrator/run/src/sample_joiner.cpp) takes the samples of the run
// off the wire (samples of other runs never reach this class), records each of them, and
// forwards them here with the time it took them.
//
//   phase       identification or "startup": nothing is joined (samples = 0); progress only.
//   arm         of at most `samples` samples: Profile k (y_clean, t) and AppliedInput k (the
//               command, the applied input, the writer) are joined and handed on by next() in
//               the order 0, 1, ..., whatever order the two topics deliver them in, until the
//               driver says the arm is finished() (its recorder is done) or end_arm().
//   repeats     a Profile re-published with repeat = true is no new sample: it only counts
//               (repeats(), reset by the next new AppliedInput) and marks progress.
//   gaps        sample k waits until both halves of k arrived; k + 1 is never handed on first.
//   past end    a sample at or past the arm's maximum is recorded but joins nothing; the
//               driver records a fault for the first one (warn_past_end()).
//   late        a sample before the next to join (joined already) or after finished(): ignored.
//   swaps       a swap expected at K (expect_swap) is reported with the joined sample K, so the
//               driver can check the writer the plant applied against the incoming.
//
// Pure: no DDS; time is passed in.

#include <Eigen/Dense>
#include <chrono>
#include <map>
#include <string>
#include <string_view>

#include "cdlab/core/ownership_timeline.hpp"

namespace cdlab::run {

class SampleJoin {
 public:
  using Clock = std::chrono::steady_clock;

  /// What became of one sample.
  enum class Fate {
    repeat,    ///< a re-published Profile: counted, not recorded again
    recorded,  ///< recorded only (identification, joined already, or the arm is over)
    past_end,  ///< at or past the arm's maximum: recorded only, and a fault
    joining,   ///< waits for its other half or its turn; next() may hand it on now
  };

  /// Sample k of the arm, both halves.
  struct Joined {
    long long k = 0;
    double t = 0.0;
    Eigen::VectorXd y_clean, command, applied;
    bool commanded = true;   ///< false: the plant held the input (an empty command)
    std::string controller;  ///< the writer whose command (or held input) the plant applied
    std::string swap_to;     ///< a swap was expected at k: the incoming (empty: none)
  };

  /// Samples from now on belong to a phase in which nothing is joined (identification).
  void begin_phase(Clock::time_point now);
  /// Samples from now on belong to an arm of at most `samples` samples (> 0).
  void begin_arm(long long samples, Clock::time_point now);
  /// Nothing more is handed on (the arm's recorder is going away); progress is still kept.
  void end_arm() { feeding_ = false; }
  /// The driver's recorder is done (the arm settled or ran its maximum): later samples join
  /// nothing.
  void finished();
  /// The plant should apply the command of `to` instead of `from`'s from sample k on.
  void expect_swap(long long k, const std::string& from, const std::string& to);
  /// The plant was paused on purpose (live swap, operator): progress timers start again.
  void note_progress(Clock::time_point now) { last_progress_ = last_applied_progress_ = now; }

  /// Profile k (`repeat`: re-published) taken at `now`.
  Fate profile(long long k, bool repeat, double t, const Eigen::Ref<const Eigen::VectorXd>& y_clean,
               Clock::time_point now);
  /// AppliedInput k taken at `now`: `command` as the plant received it (empty: the held input
  /// was applied, and it is the sample's command), `applied` what it applied.
  Fate applied(long long k, const Eigen::Ref<const Eigen::VectorXd>& command,
               const Eigen::Ref<const Eigen::VectorXd>& applied, std::string_view controller,
               Clock::time_point now);
  /// The next sample in order once both its halves are here (k = joined() before the call);
  /// nullptr when it is not. Valid until the next call.
  const Joined* next();
  /// True once per phase: the first sample past the arm's end (the driver records a fault).
  bool warn_past_end();

  /// Every sample of the arm was joined, or the arm was finished().
  bool complete() const { return samples_ > 0 && (next_k_ >= samples_ || ended_); }
  /// The arm ended before its maximum (it settled at sample joined()).
  bool ended_early() const { return ended_ && next_k_ < samples_; }
  long long samples() const { return samples_; }
  /// Last new Profile of the phase (-1: none yet) and its time.
  long long last_k() const { return last_k_; }
  double last_t() const { return last_t_; }
  /// Samples joined so far in the arm.
  long long joined() const { return next_k_; }
  /// Re-published Profiles since the last new AppliedInput.
  int repeats() const { return repeats_; }
  Clock::time_point last_progress() const { return last_progress_; }
  Clock::time_point last_applied_progress() const { return last_applied_progress_; }

 private:
  struct Pending {
    bool have_profile = false;
    bool have_applied = false;
    Joined sample;
  };
  /// Whether sample k of the arm is still to be joined (else: recorded only).
  Fate admit(long long k) const;

  long long samples_ = 0;
  bool feeding_ = false;
  long long next_k_ = 0;
  long long last_k_ = -1;
  long long applied_k_ = -1;
  double last_t_ = 0.0;
  int repeats_ = 0;
  bool warned_past_end_ = false;
  bool ended_ = false;
  Clock::time_point last_progress_{};
  Clock::time_point last_applied_progress_{};
  std::map<long long, Pending> pending_;
  core::OwnershipTimeline swaps_;  // the expected swaps: on from K (the arm's start not kept)
  Joined current_;
};

}  // namespace cdlab::run
