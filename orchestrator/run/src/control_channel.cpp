#include "control_channel.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "cdlab/dds/component.hpp"
#include "cdlab/dds/discovery.hpp"

namespace cdlab::orchestrator {

namespace {
constexpr auto kHeartbeatPeriod = std::chrono::milliseconds(500);
constexpr const char* kSelf = "orchestrator";

run::StatusKind kind_of(cdlab_msg_StatusKind kind) {
  switch (kind) {
    case cdlab_msg_STATUS_READY:
      return run::StatusKind::ready;
    case cdlab_msg_STATUS_FAULT:
      return run::StatusKind::fault;
    case cdlab_msg_STATUS_INFO:
      return run::StatusKind::info;
    case cdlab_msg_STATUS_DONE:
      return run::StatusKind::done;
    case cdlab_msg_STATUS_HEARTBEAT:
      break;
  }
  return run::StatusKind::heartbeat;
}
}  // namespace

ControlChannel::ControlChannel(dds::Participant& participant, std::string run_id,
                               std::string scenario_toml, std::uint64_t seed, DisplayRelay* display)
    : run_id_(std::move(run_id)),
      scenario_toml_(std::move(scenario_toml)),
      seed_(seed),
      display_(display),
      control_writer_(participant),
      controls_(participant),
      statuses_(participant),
      liveliness_topic_(participant),
      liveliness_(participant, liveliness_topic_, 1),
      book_(run_id_),
      status_writer_(participant) {
  dds::assign_string(status_out_->component_id, kSelf);
  dds::assign_string(status_out_->run_id, run_id_);
}

unsigned long long ControlChannel::send(const Command& c) {
  cdlab_msg_Control& m = *control_out_;
  dds::assign_string(m.run_id, run_id_);
  m.seq = ++seq_;
  m.command = c.verb;
  dds::assign_string(m.target, c.target);
  dds::assign_string(m.scenario_toml,
                     c.verb == cdlab_msg_CONTROL_RESET ? scenario_toml_ : std::string());
  m.seed = seed_;
  dds::assign_string(m.arm, c.arm);
  dds::assign_string(m.constraint_set, c.constraint_set);
  m.disturbance_on = c.disturbance_on;
  m.noise_on = c.noise_on;
  m.at_sample = c.at_sample;
  m.until_sample = c.until_sample;
  dds::assign_string(m.controller, "");
  control_writer_.write(control_out_);
  if (display_ != nullptr && c.verb == cdlab_msg_CONTROL_RESET) display_->reset(m);
  return m.seq;
}

bool ControlChannel::lost(const std::string& component, std::chrono::milliseconds grace) const {
  const Peer* p = book_.peer(component);
  return p != nullptr && p->writer != 0 && liveliness_.lost(p->writer, grace, Clock::now());
}

bool ControlChannel::reaches(const std::vector<std::string>& components) const {
  // Participants (GUIDs) with a reader matched to the Control writer; at most this many are
  // looked at (anyone may add readers; a component beyond them just waits for the next look).
  constexpr std::size_t kMaxMatched = 256;
  const std::set<Guid> readers =
      dds::matched_reader_participants(control_writer_.get(), kMaxMatched);
  for (const auto& c : components) {
    const Peer* p = peer(c);
    if (p == nullptr || p->writer == 0) return false;
    const auto participant = dds::matched_writer_participant(statuses_.reader().get(), p->writer);
    if (!participant || readers.count(*participant) == 0) return false;
  }
  return true;
}

void ControlChannel::drain(const EventSink& events) {
  dds_sample_info_t info;
  while (statuses_.take(info)) {
    const cdlab_msg_Status& st = statuses_.sample();
    const auto now = Clock::now();
    // Samples without data (instance state changes) carry the key, the component id.
    const std::string_view component = dds::text(st.component_id);
    if (component == kSelf) {
      if (info.valid_data)
        book_.observe_orchestrator(dds::text(st.run_id), dds::text(st.state), now);
      continue;
    }
    run::StatusIn in{.component = component,
                     .valid_data = info.valid_data,
                     .alive = info.instance_state == DDS_IST_ALIVE,
                     .writer = info.publication_handle,
                     .kind = kind_of(st.kind),
                     .control_seq = st.control_seq,
                     .state = dds::text(st.state),
                     .run_id = dds::text(st.run_id),
                     .detail = dds::text(st.detail),
                     .published = {}};
    if (info.valid_data) {
      // Bounded by the IDL (8) and checked again: any process may write Status.
      for (std::uint32_t i = 0; i < st.published._length && i < run::ControlBook::kMaxPublished;
           ++i) {
        const cdlab_msg_TopicCount& c = st.published._buffer[i];
        in.published.push_back(
            {std::string(c.topic, ::strnlen(c.topic, sizeof c.topic)), c.count, c.readers});
      }
    }
    const run::StatusEffect effect = book_.observe_status(std::move(in), now);
    for (const auto writer : effect.forgotten_writers) liveliness_.forget(writer);
    if (effect.new_writer)
      book_.set_participant(component, dds::matched_writer_participant(statuses_.reader().get(),
                                                                       info.publication_handle)
                                           .value_or(Guid{}));
    if (!effect.event_kind.empty()) events(effect.event_kind, effect.event_detail);
  }
  while (controls_.take()) {
    const cdlab_msg_Control& c = controls_.sample();
    run::RequestVerb verb = run::RequestVerb::swap;
    switch (c.command) {
      case cdlab_msg_CONTROL_SWAP:
        verb = run::RequestVerb::swap;
        break;
      case cdlab_msg_CONTROL_PAUSE:
        verb = run::RequestVerb::pause;
        break;
      case cdlab_msg_CONTROL_RESUME:
        verb = run::RequestVerb::resume;
        break;
      default:
        continue;
    }
    if (dds::text(c.target) != kSelf) continue;
    // A request of another run belongs to another orchestrator on this partition.
    if (dds::text(c.run_id) != run_id_) continue;
    const run::RequestEffect effect =
        book_.observe_request({c.seq, verb, std::string(dds::text(c.controller)),
                               std::string(dds::text(c.arm)), c.at_sample});
    switch (effect.action) {
      case run::RequestEffect::Action::queued:
      case run::RequestEffect::Action::dropped:
        break;
      case run::RequestEffect::Action::answer:
        publish(effect.answer.ready ? cdlab_msg_STATUS_READY : cdlab_msg_STATUS_FAULT, c.seq,
                effect.k, effect.answer.detail);
        break;
      case run::RequestEffect::Action::refused:
        publish(cdlab_msg_STATUS_FAULT, c.seq, 0, effect.answer.detail);
        break;
    }
  }
}

std::optional<Reply> ControlChannel::reply(const std::string& component,
                                           unsigned long long seq) const {
  return book_.reply(component, seq);
}

const Peer* ControlChannel::peer(const std::string& component) const {
  return book_.peer(component);
}

std::optional<std::string> ControlChannel::fault_of(const std::string& component) const {
  return book_.fault_of(component);
}

void ControlChannel::answer_request(const OperatorRequest& r, const Reply& answer,
                                    unsigned long long k) {
  book_.answered(r.seq, answer, k);
  publish(answer.ready ? cdlab_msg_STATUS_READY : cdlab_msg_STATUS_FAULT, r.seq, k, answer.detail);
}

void ControlChannel::set_state(const std::string& state, const std::string& detail) {
  state_ = state;
  state_detail_ = detail;
  publish(cdlab_msg_STATUS_HEARTBEAT, 0, 0, detail);
}

void ControlChannel::heartbeat_if_due() {
  if (Clock::now() - last_heartbeat_ >= kHeartbeatPeriod)
    publish(cdlab_msg_STATUS_HEARTBEAT, 0, 0, state_detail_);
}

void ControlChannel::publish(cdlab_msg_StatusKind kind, unsigned long long control_seq,
                             unsigned long long k, const std::string& detail) {
  cdlab_msg_Status& st = *status_out_;
  st.kind = kind;
  st.control_seq = control_seq;
  st.k = k;
  dds::assign_string(st.state, state_);
  dds::assign_string(st.detail, detail);
  status_writer_.write(status_out_);
  last_heartbeat_ = Clock::now();
}

}  // namespace cdlab::orchestrator
