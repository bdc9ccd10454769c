#include "sample_joiner.hpp"

#include "cdlab/dds/component.hpp"

namespace cdlab::orchestrator {

SampleJoiner::SampleJoiner(dds::Participant& participant, std::string run_id, RunRecord& record,
                           DisplayRelay* display)
    : run_id_(std::move(run_id)),
      record_(record),
      display_(display),
      profiles_(participant),
      applied_(participant) {}

void SampleJoiner::begin_phase(const std::string& label) {
  label_ = label;
  recorder_ = nullptr;
  samples_ = 0;
  next_k_ = 0;
  last_k_ = -1;
  applied_k_ = -1;
  last_t_ = 0.0;
  repeats_ = 0;
  warned_past_end_ = false;
  ended_ = false;
  pending_.clear();
  swaps_.clear();
  note_progress();
}

void SampleJoiner::begin_arm(const std::string& label, long long samples,
                             experiment::ArmRecorder& recorder) {
  begin_phase(label);
  recorder_ = &recorder;
  samples_ = samples;
}

void SampleJoiner::expect_swap(long long k, const std::string& controller) {
  swaps_[k] = controller;
}

void SampleJoiner::note_progress() { last_progress_ = last_applied_progress_ = Clock::now(); }

void SampleJoiner::drain() {
  while (profiles_.take())
    if (dds::text(profiles_.sample().run_id) == run_id_) on_profile(profiles_.sample());
  while (applied_.take())
    if (dds::text(applied_.sample().run_id) == run_id_) on_applied(applied_.sample());
}

void SampleJoiner::past_end(const char* what, long long k) {
  if (warned_past_end_) return;
  warned_past_end_ = true;
  record_.event(label_, k, last_t_, "fault",
                std::string("plant published ") + what + " " + std::to_string(k) +
                    " past the end of arm " + label_ + " (" + std::to_string(samples_) +
                    " samples)");
}

void SampleJoiner::on_profile(const cdlab_msg_Profile& p) {
  const auto k = static_cast<long long>(p.k);
  last_progress_ = Clock::now();
  if (display_ != nullptr) display_->profile(p, last_progress_);
  if (p.repeat) {
    ++repeats_;
    return;
  }
  last_k_ = k;
  last_t_ = p.t;
  // Everything the plant publishes is recorded, also a sample past the arm's end: past its
  // maximum there should be none (START's until_sample ends the arm); past an early end
  // (settled) there are those the plant produced before the orchestrator's STOP reached it.
  record_.profile(label_, k, p.t, dds::view(p.y), dds::view(p.y_clean));
  if (samples_ == 0) return;  // identification: nothing is joined
  if (k >= samples_) return past_end("Profile", k);
  if (recorder_ == nullptr || ended_ || k < next_k_) return;  // over, or joined already
  Pending& s = pending_[k];
  s.have_profile = true;
  s.t = p.t;
  s.y_clean = dds::view(p.y_clean);
  flush();
}

void SampleJoiner::on_applied(const cdlab_msg_AppliedInput& a) {
  if (display_ != nullptr) display_->applied(a, Clock::now());
  const auto k = static_cast<long long>(a.k);
  const Eigen::VectorXd u = dds::view(a.u);
  const Eigen::VectorXd command = dds::view(a.command);
  Eigen::VectorX<bool> limited(static_cast<Eigen::Index>(a.limited._length));
  for (std::uint32_t i = 0; i < a.limited._length; ++i)
    limited(static_cast<Eigen::Index>(i)) = a.limited._buffer[i];
  const std::string controller(dds::text(a.controller_id));
  record_.applied(label_, k, a.t, controller, command, u, limited, a.flags,
                  std::string(dds::text(a.reason)));
  if (k > applied_k_) {
    applied_k_ = k;
    last_applied_progress_ = Clock::now();
    repeats_ = 0;
  }
  if (samples_ == 0) return;
  if (k >= samples_) return past_end("AppliedInput", k);
  if (recorder_ == nullptr || ended_ || k < next_k_) return;
  Pending& s = pending_[k];
  s.have_applied = true;
  s.applied = u;
  // The held input was applied (no command): the "command" of the sample is what was applied.
  s.commanded = command.size() == u.size();
  s.command = s.commanded ? command : u;
  s.controller = controller;
  flush();
}

void SampleJoiner::flush() {
  for (auto it = pending_.find(next_k_);
       it != pending_.end() && it->second.have_profile && it->second.have_applied;
       it = pending_.find(next_k_)) {
    const Pending& s = it->second;
    recorder_->add(next_k_, s.t, s.y_clean, s.command, s.applied, s.commanded);
    // A swap takes effect at its sample: who actually drove the plant there.
    const auto sw = swaps_.find(next_k_);
    if (sw != swaps_.end()) {
      const bool ok = s.controller == sw->second;
      const std::string detail = "to " + sw->second + " at k = " + std::to_string(next_k_) +
                                 ": sample applied from " + s.controller +
                                 (ok ? "" : " (NOT the incoming controller)");
      recorder_->event({static_cast<long>(next_k_), s.t, "swap", detail, sw->second});
      record_.arm_event(label_, recorder_->events().back());
      record_.event(label_, next_k_, s.t, "swap-applied", detail);
    }
    pending_.erase(it);
    ++next_k_;
    if (recorder_->done()) {
      // The arm is over (settled or at its maximum): later samples enter no metric.
      ended_ = true;
      pending_.clear();
      break;
    }
  }
}

}  // namespace cdlab::orchestrator
