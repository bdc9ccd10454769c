#include "cdlab/run/control_book.hpp"

#include <algorithm>

namespace cdlab::run {

StatusEffect ControlBook::observe_status(StatusIn st, Clock::time_point now) {
  StatusEffect effect;
  if (!st.valid_data) {
    const auto it = peers_.find(st.component);
    if (it != peers_.end()) it->second.alive = st.alive;
    return effect;
  }
  auto found = peers_.find(st.component);
  const bool first = found == peers_.end();
  if (first && peers_.size() >= kMaxPeers && run_components_.count(st.component) == 0) {
    // Status is keyed by component id and anyone may write it: a flood of made-up ids must
    // not grow this map without end. Ids not heard of for a while go first; when every entry
    // is fresh the new id is not kept (a real component keeps sending heartbeats).
    const auto stale = now - kPeerForgottenAfter;
    for (auto it = peers_.begin(); it != peers_.end();) {
      if (it->second.last_seen >= stale) {
        ++it;
        continue;
      }
      if (it->second.writer != 0) effect.forgotten_writers.push_back(it->second.writer);
      it = peers_.erase(it);
    }
    if (peers_.size() >= kMaxPeers) return effect;
  }
  if (first) found = peers_.emplace(std::string(st.component), Peer{}).first;
  Peer& p = found->second;
  p.last_seen = now;
  if (first) p.first_seen = now;
  p.alive = st.alive;
  if (p.writer != st.writer) {
    if (p.writer != 0) effect.forgotten_writers.push_back(p.writer);
    p.writer = st.writer;
    p.participant = ParticipantId{};
    effect.new_writer = true;
  }
  p.state = std::string(st.state);
  p.run_id = std::string(st.run_id);
  // Before the run's RESET too: the start gate reads the plant's matched readers.
  if (st.published.size() > kMaxPublished) st.published.resize(kMaxPublished);
  p.published = std::move(st.published);
  if (p.run_id != run_id_) return effect;
  const std::string component(st.component);
  const std::string detail(st.detail);
  if (st.kind == StatusKind::heartbeat) {
    p.failed = p.state == "fault";
    if (p.failed) p.failure = !detail.empty() ? detail : fault_of(component).value_or("");
  }
  switch (st.kind) {
    case StatusKind::ready:
      if (st.control_seq > 0) replies_[{component, st.control_seq}] = Reply{true, detail};
      break;
    case StatusKind::fault:
      if (st.control_seq > 0) {
        replies_[{component, st.control_seq}] = Reply{false, detail};
      } else {
        faults_.emplace(component, detail);  // the first one is kept
      }
      effect.event_kind = "fault";
      effect.event_detail = component + ": " + detail;
      break;
    case StatusKind::info:
      effect.event_kind = "info";
      effect.event_detail = component + ": " + detail;
      break;
    case StatusKind::done:
      done_.insert(component);
      break;
    case StatusKind::heartbeat:
      break;
  }
  return effect;
}

void ControlBook::set_participant(std::string_view component, const ParticipantId& participant) {
  const auto it = peers_.find(component);
  if (it != peers_.end()) it->second.participant = participant;
}

void ControlBook::observe_orchestrator(std::string_view run, std::string_view state,
                                       Clock::time_point now) {
  // Our own Status comes back too; another run id is another orchestrator (its instance is
  // shared with ours, so its state says nothing about the other one).
  if (run == run_id_) return;
  if (others_.find(run) == others_.end() && others_.size() >= kMaxOtherRuns)
    others_.erase(std::min_element(others_.begin(), others_.end(), [](auto& a, auto& b) {
      return a.second.last_seen < b.second.last_seen;
    }));
  auto it = others_.find(run);
  if (it == others_.end()) it = others_.emplace(std::string(run), OtherRun{}).first;
  OtherRun& o = it->second;
  if (o.run_id.empty()) o = {std::string(run), {}, now, {}};
  o.state = std::string(state);
  o.last_seen = now;
}

RequestEffect ControlBook::observe_request(OperatorRequest r) {
  const auto seen = requested_.find(r.seq);
  if (seen != requested_.end()) {
    if (!seen->second) return {RequestEffect::Action::dropped, {}, 0};
    return {RequestEffect::Action::answer, seen->second->first, seen->second->second};
  }
  // Anyone on the partition may ask: the queue and the answers kept are bounded.
  if (requests_.size() >= kMaxQueuedRequests) {
    std::string why = "too many requests waiting (";
    why += std::to_string(kMaxQueuedRequests);
    why += "); ask again later";
    return {RequestEffect::Action::refused, Reply{false, std::move(why)}, 0};
  }
  if (requested_.size() >= kMaxRememberedRequests) requested_.erase(requested_.begin());
  requested_[r.seq] = std::nullopt;
  requests_.push_back(std::move(r));
  return {};
}

void ControlBook::answered(unsigned long long seq, const Reply& answer, unsigned long long k) {
  requested_[seq] = std::make_pair(answer, k);
}

std::optional<OperatorRequest> ControlBook::next_request() {
  if (requests_.empty()) return std::nullopt;
  OperatorRequest r = std::move(requests_.front());
  requests_.pop_front();
  return r;
}

std::optional<Reply> ControlBook::reply(const std::string& component,
                                        unsigned long long seq) const {
  const auto it = replies_.find({component, seq});
  if (it == replies_.end()) return std::nullopt;
  return it->second;
}

const Peer* ControlBook::peer(std::string_view component) const {
  const auto it = peers_.find(component);
  return it == peers_.end() ? nullptr : &it->second;
}

std::optional<std::string> ControlBook::fault_of(std::string_view component) const {
  const auto it = faults_.find(component);
  if (it == faults_.end()) return std::nullopt;
  return it->second;
}

void ControlBook::clear_notices() {
  faults_.clear();
  done_.clear();
}

}  // namespace cdlab::run
