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
  join_.begin_phase(Clock::now());
}

void SampleJoiner::begin_arm(const std::string& label, long long samples,
                             experiment::ArmRecorder& recorder) {
  label_ = label;
  recorder_ = &recorder;
  join_.begin_arm(samples, Clock::now());
}

void SampleJoiner::drain() {
  while (profiles_.take())
    if (dds::text(profiles_.sample().run_id) == run_id_) on_profile(profiles_.sample());
  while (applied_.take())
    if (dds::text(applied_.sample().run_id) == run_id_) on_applied(applied_.sample());
}

void SampleJoiner::past_end(const char* what, long long k) {
  if (!join_.warn_past_end()) return;
  record_.event(label_, k, join_.last_t(), "fault",
                std::string("plant published ") + what + " " + std::to_string(k) +
                    " past the end of arm " + label_ + " (" + std::to_string(join_.samples()) +
                    " samples)");
}

void SampleJoiner::on_profile(const cdlab_msg_Profile& p) {
  const auto k = static_cast<long long>(p.k);
  const auto now = Clock::now();
  if (display_ != nullptr) display_->profile(p, now);
  const auto fate = join_.profile(k, p.repeat, p.t, dds::view(p.y_clean), now);
  if (fate == run::SampleJoin::Fate::repeat) return;
  // Everything the plant publishes is recorded, also a sample past the arm's end.
  record_.profile(label_, k, p.t, dds::view(p.y), dds::view(p.y_clean));
  if (fate == run::SampleJoin::Fate::past_end) return past_end("Profile", k);
  if (fate == run::SampleJoin::Fate::joining) flush();
}

void SampleJoiner::on_applied(const cdlab_msg_AppliedInput& a) {
  const auto now = Clock::now();
  if (display_ != nullptr) display_->applied(a, now);
  const auto k = static_cast<long long>(a.k);
  const Eigen::VectorXd u = dds::view(a.u);
  const Eigen::VectorXd command = dds::view(a.command);
  Eigen::VectorX<bool> limited(static_cast<Eigen::Index>(a.limited._length));
  for (std::uint32_t i = 0; i < a.limited._length; ++i)
    limited(static_cast<Eigen::Index>(i)) = a.limited._buffer[i];
  const std::string controller(dds::text(a.controller_id));
  record_.applied(label_, k, a.t, controller, command, u, limited, a.flags,
                  std::string(dds::text(a.reason)));
  const auto fate = join_.applied(k, command, u, controller, now);
  if (fate == run::SampleJoin::Fate::past_end) return past_end("AppliedInput", k);
  if (fate == run::SampleJoin::Fate::joining) flush();
}

void SampleJoiner::flush() {
  while (const run::SampleJoin::Joined* s = join_.next()) {
    recorder_->add(s->k, s->t, s->y_clean, s->command, s->applied, s->commanded);
    // A swap takes effect at its sample: who actually drove the plant there.
    if (!s->swap_to.empty()) {
      const bool ok = s->controller == s->swap_to;
      const std::string detail = "to " + s->swap_to + " at k = " + std::to_string(s->k) +
                                 ": sample applied from " + s->controller +
                                 (ok ? "" : " (NOT the incoming controller)");
      recorder_->event({static_cast<long>(s->k), s->t, "swap", detail, s->swap_to});
      record_.arm_event(label_, recorder_->events().back());
      record_.event(label_, s->k, s->t, "swap-applied", detail);
    }
    if (recorder_->done()) {
      // The arm is over (settled or at its maximum): later samples enter no metric.
      join_.finished();
      break;
    }
  }
}

}  // namespace cdlab::orchestrator
