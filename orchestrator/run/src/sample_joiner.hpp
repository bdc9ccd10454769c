#pragma once
// The data path of the run as the orchestrator sees it: every Profile and AppliedInput of the
// run goes into the run record as it arrives (labelled with the phase: "identification" or
// the arm); in an arm, Profile k and AppliedInput k are joined and handed to the arm's
// experiment::ArmRecorder in sample order 0, 1, ..., whatever order the two topics deliver
// them in, until the recorder is done (the arm settled, or ran its maximum of samples). A
// sample the plant published after that (it runs ahead of the orchestrator until it is
// stopped) is recorded but enters no metric. A swap expected at sample K is checked against the
// writer whose command the plant applied at K and recorded as an event.
//
// Progress for the phase runner: the last Profile (k, t), when a new sample last arrived, the
// number of re-published Profiles (repeat = true) since the last new AppliedInput.

#include <Eigen/Dense>
#include <map>
#include <optional>
#include <string>

#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/experiment/metrics.hpp"
#include "cdlab/record/run_record.hpp"
#include "control_channel.hpp"
#include "display_relay.hpp"

namespace cdlab::orchestrator {

class SampleJoiner {
 public:
  /// `display` (may be null) gets every Profile and AppliedInput of the run to relay.
  SampleJoiner(dds::Participant& participant, std::string run_id, RunRecord& record,
               DisplayRelay* display = nullptr);

  /// Wakes `ws` on Profile and AppliedInput (tokens `first`, `first` + 1).
  void attach(dds::WaitSet& ws, dds_attach_t first) {
    ws.attach_each(first, {profiles_.condition(), applied_.condition()});
  }

  /// Samples from now on belong to phase `label`; nothing is joined (identification).
  void begin_phase(const std::string& label);
  /// Samples from now on belong to arm `label` of at most `samples` samples: 0, 1, ... go into
  /// `recorder` in order until it is done().
  void begin_arm(const std::string& label, long long samples, experiment::ArmRecorder& recorder);
  /// The arm's recorder is no longer fed (it is about to be moved or destroyed); samples keep
  /// going into the run record under the arm's label.
  void end_arm() { recorder_ = nullptr; }
  /// The plant should apply the command of `controller` from sample k on.
  void expect_swap(long long k, const std::string& controller);
  /// The plant was paused on purpose (live swap): progress timers start again.
  void note_progress();

  void drain();

  /// Every sample of the arm was joined: its recorder is done.
  bool complete() const { return samples_ > 0 && (next_k_ >= samples_ || ended_); }
  /// The arm ended before its maximum (it settled at sample joined()).
  bool ended_early() const { return ended_ && next_k_ < samples_; }
  const std::string& label() const { return label_; }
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
    double t = 0.0;
    Eigen::VectorXd y_clean, command, applied;
    bool commanded = true;  ///< false: the plant held the input (an empty command)
    std::string controller;
  };
  void on_profile(const cdlab_msg_Profile& p);
  void on_applied(const cdlab_msg_AppliedInput& a);
  /// A sample the plant should not have published (k at or past the arm's end).
  void past_end(const char* what, long long k);
  void flush();

  std::string run_id_;
  RunRecord& record_;
  DisplayRelay* display_;
  dds::Subscription<cdlab_msg_Profile> profiles_;
  dds::Subscription<cdlab_msg_AppliedInput> applied_;

  std::string label_ = "startup";
  experiment::ArmRecorder* recorder_ = nullptr;
  long long samples_ = 0;
  long long next_k_ = 0;
  long long last_k_ = -1;
  long long applied_k_ = -1;
  double last_t_ = 0.0;
  int repeats_ = 0;
  bool warned_past_end_ = false;
  bool ended_ = false;  // the recorder is done: nothing more is joined
  Clock::time_point last_progress_{};
  Clock::time_point last_applied_progress_{};
  std::map<long long, Pending> pending_;
  std::map<long long, std::string> swaps_;
};

}  // namespace cdlab::orchestrator
