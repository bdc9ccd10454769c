#include "display_relay.hpp"

#include <cstring>

#include "cdlab/dds/qos.hpp"
#include "cdlab/dds/sample.hpp"

namespace cdlab::orchestrator {

namespace {

template <class Seq>
void copy_sequence(const Seq& from, Seq& to) {
  const std::uint32_t n = from._buffer != nullptr ? from._length : 0;
  dds::reserve(to, n);
  if (n > 0) std::memcpy(to._buffer, from._buffer, sizeof(*from._buffer) * n);
  to._length = n;
}

const char* text_of(const char* s) { return s != nullptr ? s : ""; }

}  // namespace

DisplayRelay::DisplayRelay(const dds::Participant& participant)
    : profile_topic_(participant, dds::kDisplayProfileTopic),
      applied_topic_(participant, dds::kDisplayAppliedTopic),
      reset_topic_(participant, dds::kDisplayResetTopic),
      profiles_(participant, profile_topic_, dds::display_data_writer_qos()),
      applied_(participant, applied_topic_, dds::display_data_writer_qos()),
      resets_(participant, reset_topic_, dds::display_reset_qos()) {}

void DisplayRelay::profile(const cdlab_msg_Profile& p, Clock::time_point now) {
  if (p.repeat) return;
  cdlab_msg_Profile& to = *latest_profile_;
  dds::assign_string(to.run_id, text_of(p.run_id));
  to.k = p.k;
  to.t = p.t;
  copy_sequence(p.y, to.y);
  copy_sequence(p.y_clean, to.y_clean);
  copy_sequence(p.u_applied, to.u_applied);
  copy_sequence(p.limited, to.limited);
  to.repeat = false;
  profile_due_ = true;
  flush(now);
}

void DisplayRelay::applied(const cdlab_msg_AppliedInput& a, Clock::time_point now) {
  cdlab_msg_AppliedInput& to = *latest_applied_;
  dds::assign_string(to.run_id, text_of(a.run_id));
  to.k = a.k;
  to.t = a.t;
  dds::assign_string(to.controller_id, text_of(a.controller_id));
  copy_sequence(a.u, to.u);
  copy_sequence(a.command, to.command);
  copy_sequence(a.limited, to.limited);
  to.flags = a.flags;
  dds::assign_string(to.reason, text_of(a.reason));
  applied_due_ = true;
  flush(now);
}

void DisplayRelay::flush(Clock::time_point now) {
  if (now < next_ || (!profile_due_ && !applied_due_)) return;
  if (profile_due_) profiles_.write(latest_profile_);
  if (applied_due_) applied_.write(latest_applied_);
  profile_due_ = applied_due_ = false;
  next_ = now + kPeriod;
}

void DisplayRelay::reset(const cdlab_msg_Control& c) { resets_.write(c); }

}  // namespace cdlab::orchestrator
