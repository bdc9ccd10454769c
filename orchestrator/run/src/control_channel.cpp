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
// Status is keyed by component, so anyone can make up run ids; only this many are kept.
constexpr std::size_t kMaxOtherRuns = 16;
// Operator requests waiting to be handled, and answers kept for repeats (oldest seq dropped).
constexpr std::size_t kMaxQueuedRequests = 64;
// Components remembered (a run has a handful), and how long an id that stopped sending is kept.
constexpr std::size_t kMaxPeers = 256;
constexpr auto kPeerForgottenAfter = std::chrono::seconds(10);
constexpr std::size_t kMaxRememberedRequests = 4096;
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
  const auto it = peers_.find(component);
  return it != peers_.end() && it->second.writer != 0 &&
         liveliness_.lost(it->second.writer, grace, Clock::now());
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
    // Samples without data (instance state changes) carry the key, the component id.
    const std::string component(dds::text(st.component_id));
    const bool alive = info.instance_state == DDS_IST_ALIVE;
    if (component == kSelf) {
      // Our own Status comes back too; another run id is another orchestrator (its instance
      // is shared with ours, so its state says nothing about the other one).
      const std::string run(dds::text(st.run_id));
      if (!info.valid_data || run == run_id_) continue;
      if (others_.count(run) == 0 && others_.size() >= kMaxOtherRuns)
        others_.erase(std::min_element(others_.begin(), others_.end(), [](auto& a, auto& b) {
          return a.second.last_seen < b.second.last_seen;
        }));
      OtherRun& o = others_[run];
      if (o.run_id.empty()) o = {run, {}, Clock::now(), {}};
      o.state = std::string(dds::text(st.state));
      o.last_seen = Clock::now();
      continue;
    }
    if (!info.valid_data) {
      const auto it = peers_.find(component);
      if (it != peers_.end()) it->second.alive = alive;
      continue;
    }
    const bool first = peers_.count(component) == 0;
    if (first && peers_.size() >= kMaxPeers && run_components_.count(component) == 0) {
      // Status is keyed by component id and anyone may write it: a flood of made-up ids must
      // not grow this map without end. Ids not heard of for a while go first; when every
      // entry is fresh the new id is not kept (a real component keeps sending heartbeats).
      const auto stale = Clock::now() - kPeerForgottenAfter;
      for (auto it = peers_.begin(); it != peers_.end();) {
        if (it->second.last_seen >= stale) {
          ++it;
          continue;
        }
        if (it->second.writer != 0) liveliness_.forget(it->second.writer);
        it = peers_.erase(it);
      }
      if (peers_.size() >= kMaxPeers) continue;
    }
    Peer& p = peers_[component];
    p.last_seen = Clock::now();
    if (first) p.first_seen = p.last_seen;
    p.alive = alive;
    if (p.writer != info.publication_handle) {
      if (p.writer != 0) liveliness_.forget(p.writer);
      p.writer = info.publication_handle;
      p.participant =
          dds::matched_writer_participant(statuses_.reader().get(), p.writer).value_or(Guid{});
    }
    p.state = std::string(dds::text(st.state));
    p.run_id = std::string(dds::text(st.run_id));
    // Before the run's RESET too: the start gate reads the plant's matched readers.
    p.published.clear();
    // Bounded by the IDL (8) and checked again: any process may write Status.
    for (std::uint32_t i = 0; i < st.published._length && i < 8; ++i) {
      const cdlab_msg_TopicCount& c = st.published._buffer[i];
      p.published.push_back(
          {std::string(c.topic, ::strnlen(c.topic, sizeof c.topic)), c.count, c.readers});
    }
    if (p.run_id != run_id_) continue;
    const std::string detail(dds::text(st.detail));
    if (st.kind == cdlab_msg_STATUS_HEARTBEAT) {
      p.failed = p.state == "fault";
      if (p.failed) p.failure = !detail.empty() ? detail : fault_of(component).value_or("");
    }
    switch (st.kind) {
      case cdlab_msg_STATUS_READY:
        if (st.control_seq > 0) replies_[{component, st.control_seq}] = Reply{true, detail};
        break;
      case cdlab_msg_STATUS_FAULT:
        if (st.control_seq > 0) {
          replies_[{component, st.control_seq}] = Reply{false, detail};
        } else {
          faults_.emplace(component, detail);  // the first one is kept
        }
        events("fault", component + ": " + detail);
        break;
      case cdlab_msg_STATUS_INFO:
        events("info", component + ": " + detail);
        break;
      case cdlab_msg_STATUS_DONE:
        done_.insert(component);
        break;
      case cdlab_msg_STATUS_HEARTBEAT:
        break;
    }
  }
  while (controls_.take()) {
    const cdlab_msg_Control& c = controls_.sample();
    const bool operator_verb = c.command == cdlab_msg_CONTROL_SWAP ||
                               c.command == cdlab_msg_CONTROL_PAUSE ||
                               c.command == cdlab_msg_CONTROL_RESUME;
    if (!operator_verb || dds::text(c.target) != kSelf) continue;
    // A request of another run belongs to another orchestrator on this partition.
    if (dds::text(c.run_id) != run_id_) continue;
    const auto seen = requested_.find(c.seq);
    if (seen != requested_.end()) {
      if (seen->second) {
        OperatorRequest again;
        again.seq = c.seq;
        answer_request(again, seen->second->first, seen->second->second);
      }
      continue;
    }
    OperatorRequest r{c.seq, c.command, std::string(dds::text(c.controller)),
                      std::string(dds::text(c.arm)), c.at_sample};
    // Anyone on the partition may ask: the queue and the answers kept are bounded.
    if (requests_.size() >= kMaxQueuedRequests) {
      publish(cdlab_msg_STATUS_FAULT, c.seq, 0,
              "too many requests waiting (" + std::to_string(kMaxQueuedRequests) +
                  "); ask again later");
      continue;
    }
    if (requested_.size() >= kMaxRememberedRequests) requested_.erase(requested_.begin());
    requested_[c.seq] = std::nullopt;
    requests_.push_back(std::move(r));
  }
}

std::optional<Reply> ControlChannel::reply(const std::string& component,
                                           unsigned long long seq) const {
  const auto it = replies_.find({component, seq});
  if (it == replies_.end()) return std::nullopt;
  return it->second;
}

const Peer* ControlChannel::peer(const std::string& component) const {
  const auto it = peers_.find(component);
  return it == peers_.end() ? nullptr : &it->second;
}

std::optional<std::string> ControlChannel::fault_of(const std::string& component) const {
  const auto it = faults_.find(component);
  if (it == faults_.end()) return std::nullopt;
  return it->second;
}

void ControlChannel::clear_notices() {
  faults_.clear();
  done_.clear();
}

std::optional<OperatorRequest> ControlChannel::next_request() {
  if (requests_.empty()) return std::nullopt;
  OperatorRequest r = std::move(requests_.front());
  requests_.pop_front();
  return r;
}

void ControlChannel::answer_request(const OperatorRequest& r, const Reply& answer,
                                    unsigned long long k) {
  requested_[r.seq] = std::make_pair(answer, k);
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
