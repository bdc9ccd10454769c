#pragma once
// The display topics' source (docs/PROTOCOL.md "Display topics", dds/topics.hpp): the
// orchestrator already takes every Profile and AppliedInput of its run, so it hands displays a
// decimated copy instead of letting them read the plant's topics. A display reading the
// plant's Profile itself is one more reader the plant's writer sends every sample to, in the
// loop's thread: with `cdlab dashboard` on it, a lockstep arm ran 5-20% fewer samples per
// second (bench/dashboard). Relayed:
//   Profile, AppliedInput   the latest of each (a Profile with repeat = true is not new), at
//                 most once per kPeriod: when one arrives and the period is over, or at the
//                 next flush() (every pump of the run loop, at least every 100 ms), so the
//                 last sample before a pause or the end of an arm is shown too. The latest
//                 is copied into buffers that are reused (no allocation once they fit).
//   RESET         every one the orchestrator sends, kept for late joiners (transient-local).
// Writes are best-effort (qos.hpp display_*): a display that falls behind never slows the run.
// The wall clock decides only what a display sees, never what the run records.

#include <chrono>

#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/participant.hpp"
#include "cdlab/dds/topics.hpp"

namespace cdlab::orchestrator {

class DisplayRelay {
 public:
  using Clock = std::chrono::steady_clock;
  /// 20 frames per second: twice the dashboard's push rate (10 Hz), so every push is fresh.
  static constexpr std::chrono::milliseconds kPeriod{50};

  explicit DisplayRelay(const dds::Participant& participant);

  /// A Profile of the run, taken at `now`.
  void profile(const cdlab_msg_Profile& p, Clock::time_point now);
  /// An AppliedInput of the run, taken at `now`.
  void applied(const cdlab_msg_AppliedInput& a, Clock::time_point now);
  /// Writes the latest Profile and AppliedInput not relayed yet, when the period is over.
  void flush(Clock::time_point now);
  /// A RESET the orchestrator sent.
  void reset(const cdlab_msg_Control& c);

 private:
  dds::Topic<cdlab_msg_Profile> profile_topic_;
  dds::Topic<cdlab_msg_AppliedInput> applied_topic_;
  dds::Topic<cdlab_msg_Control> reset_topic_;
  dds::Writer<cdlab_msg_Profile> profiles_;
  dds::Writer<cdlab_msg_AppliedInput> applied_;
  dds::Writer<cdlab_msg_Control> resets_;
  dds::Sample<cdlab_msg_Profile> latest_profile_;
  dds::Sample<cdlab_msg_AppliedInput> latest_applied_;
  bool profile_due_ = false, applied_due_ = false;  ///< the latest is not relayed yet
  Clock::time_point next_{};
};

}  // namespace cdlab::orchestrator
