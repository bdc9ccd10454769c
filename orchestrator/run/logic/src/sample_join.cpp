#include "cdlab/run/sample_join.hpp"

#include <utility>

namespace cdlab::run {

void SampleJoin::begin_phase(Clock::time_point now) {
  samples_ = 0;
  feeding_ = false;
  next_k_ = 0;
  last_k_ = -1;
  applied_k_ = -1;
  last_t_ = 0.0;
  repeats_ = 0;
  warned_past_end_ = false;
  ended_ = false;
  pending_.clear();
  swaps_.clear();
  note_progress(now);
}

void SampleJoin::begin_arm(long long samples, Clock::time_point now) {
  begin_phase(now);
  samples_ = samples;
  feeding_ = true;
}

void SampleJoin::finished() {
  ended_ = true;
  pending_.clear();
}

void SampleJoin::expect_swap(long long k, const std::string& from, const std::string& to) {
  const auto at = static_cast<unsigned long long>(k);
  if (!from.empty()) swaps_.set(from, at, false);
  swaps_.set(to, at, true);
}

bool SampleJoin::warn_past_end() {
  if (warned_past_end_) return false;
  warned_past_end_ = true;
  return true;
}

SampleJoin::Fate SampleJoin::admit(long long k) const {
  if (samples_ == 0) return Fate::recorded;  // identification: nothing is joined
  // Past its maximum there should be none (START's until_sample ends the arm); past an early
  // end (settled) there are those the plant produced before the orchestrator's STOP reached it.
  if (k >= samples_) return Fate::past_end;
  if (!feeding_ || ended_ || k < next_k_) return Fate::recorded;  // over, or joined already
  return Fate::joining;
}

SampleJoin::Fate SampleJoin::profile(long long k, bool repeat, double t,
                                     const Eigen::Ref<const Eigen::VectorXd>& y_clean,
                                     Clock::time_point now) {
  last_progress_ = now;
  if (repeat) {
    ++repeats_;
    return Fate::repeat;
  }
  last_k_ = k;
  last_t_ = t;
  const Fate fate = admit(k);
  if (fate != Fate::joining) return fate;
  Pending& s = pending_[k];
  s.have_profile = true;
  s.sample.t = t;
  s.sample.y_clean = y_clean;
  return fate;
}

SampleJoin::Fate SampleJoin::applied(long long k, const Eigen::Ref<const Eigen::VectorXd>& command,
                                     const Eigen::Ref<const Eigen::VectorXd>& applied,
                                     std::string_view controller, Clock::time_point now) {
  if (k > applied_k_) {
    applied_k_ = k;
    last_applied_progress_ = now;
    repeats_ = 0;
  }
  const Fate fate = admit(k);
  if (fate != Fate::joining) return fate;
  Pending& s = pending_[k];
  s.have_applied = true;
  s.sample.applied = applied;
  // The held input was applied (no command): the "command" of the sample is what was applied.
  s.sample.commanded = command.size() == applied.size();
  if (s.sample.commanded)
    s.sample.command = command;
  else
    s.sample.command = applied;
  s.sample.controller = std::string(controller);
  return fate;
}

const SampleJoin::Joined* SampleJoin::next() {
  const auto it = pending_.find(next_k_);
  if (it == pending_.end() || !it->second.have_profile || !it->second.have_applied) return nullptr;
  current_ = std::move(it->second.sample);
  current_.k = next_k_;
  current_.swap_to = std::string(swaps_.switched_on_at(static_cast<unsigned long long>(next_k_)));
  pending_.erase(it);
  ++next_k_;
  return &current_;
}

}  // namespace cdlab::run
