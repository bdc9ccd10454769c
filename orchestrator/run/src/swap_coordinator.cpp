#include "swap_coordinator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace cdlab::orchestrator {

// Every instance of a scenario (and the identifier) fits in one arm's timeline.
static_assert(config::limits::kMaxControllers + 1 <= core::OwnershipTimeline::kMaxSources);

SwapCoordinator::SwapCoordinator(const config::Scenario& s, RunLoop& loop)
    : s_(s), loop_(loop), rules_(s, loop.options().swap_lead) {}

const config::ArmSpec& SwapCoordinator::arm() const {
  return s_.run.arms.at(static_cast<std::size_t>(current_));
}

run::ArmProgress SwapCoordinator::progress() const {
  const SampleJoiner& joiner = loop_.samples();
  return {.current = current_,
          .finished = finished_,
          .running = running_,
          .paused = paused_,
          .pause_k = pause_k_,
          .last_k = joiner.last_k(),
          .complete = joiner.complete(),
          .joined = joiner.joined()};
}

void SwapCoordinator::begin_arm(std::size_t index) {
  current_ = static_cast<int>(index);
  running_ = false;
  paused_ = false;
  owners_.clear();
  owners_.set(arm().controller, 0, true);
}

void SwapCoordinator::end_arm() {
  running_ = false;
  paused_ = false;
  finished_ = current_ + 1;
}

std::string SwapCoordinator::in_charge(long long k) const {
  if (k < 0) return {};
  return std::string(owners_.owner(static_cast<unsigned long long>(k)));
}

Reply SwapCoordinator::activate(long long k, const std::string& to) {
  const auto seq = loop_.send({.verb = cdlab_msg_CONTROL_ACTIVATE,
                               .target = to,
                               .at_sample = static_cast<unsigned long long>(k)});
  return loop_.await_reply(seq, to, "ACTIVATE at sample " + std::to_string(k));
}

std::string SwapCoordinator::hand_over(long long k, const std::string& to) {
  const std::string outgoing = in_charge(k - 1);
  const auto off = loop_.send({.verb = cdlab_msg_CONTROL_DEACTIVATE,
                               .target = outgoing,
                               .at_sample = static_cast<unsigned long long>(k)});
  // A switch after K (scheduled before this swap came) hands the loop on from `to`.
  const auto next = owners_.next_switch_after(static_cast<unsigned long long>(k));
  const bool hand_on = next.has_value() && owners_.owner(*next) != to;
  if (hand_on) {
    const auto later =
        loop_.send({.verb = cdlab_msg_CONTROL_DEACTIVATE, .target = to, .at_sample = *next});
    loop_.await(later, {to}, "DEACTIVATE at sample " + std::to_string(*next));
  }
  loop_.await(off, {outgoing}, "DEACTIVATE at sample " + std::to_string(k));
  const auto at = static_cast<unsigned long long>(k);
  if (!outgoing.empty()) owners_.set(outgoing, at, false);
  owners_.set(to, at, true);
  if (hand_on) owners_.set(to, *next, false);
  loop_.samples().expect_swap(k, outgoing, to);
  return outgoing;
}

void SwapCoordinator::schedule() {
  const config::ArmSpec& a = arm();
  std::map<long long, std::string> planned;  // K -> incoming
  // The scenario's swaps were checked to land on samples 1..samples - 1 (config).
  for (const auto& sw : a.swaps) planned[config::swap_sample(s_, sw)] = sw.to;
  // A request for this arm at the sample of a scenario swap replaces it.
  if (const auto p = pending_.find(a.name); p != pending_.end()) {
    for (const auto& [k, to] : p->second) planned[k] = to;
    pending_.erase(p);
  }
  for (const auto& [k, to] : planned) {
    const std::string outgoing = in_charge(k - 1);
    if (outgoing == to) {
      owners_.set(to, static_cast<unsigned long long>(k), true);  // kept: a later swap sees it
      loop_.record_event(
          a.name, k, static_cast<double>(k) * s_.plant.sample_time, "swap-scheduled",
          "to " + to + " at k = " + std::to_string(k) + ": in charge already, nothing to do");
      continue;
    }
    const Reply r = activate(k, to);
    if (!r.ready)
      throw std::runtime_error("component " + to + " refused the scheduled swap at sample " +
                               std::to_string(k) + " of arm " + a.name + ": " + r.detail);
    hand_over(k, to);
    // Recorded at the sample the swap takes effect, like the swap-applied event.
    loop_.record_event(a.name, k, static_cast<double>(k) * s_.plant.sample_time, "swap-scheduled",
                       "to " + to + " at k = " + std::to_string(k) + " (from " + outgoing + ")");
  }
}

void SwapCoordinator::resume() {
  loop_.call({.verb = cdlab_msg_CONTROL_RESUME, .target = "plant"}, {"plant"},
             "RESUME after a swap");
  loop_.samples().note_progress();
}

long long SwapCoordinator::candidate(unsigned long long at, int attempt) const {
  return rules_.candidate(at, attempt, loop_.samples().last_k());
}

Reply SwapCoordinator::pause_plant(long long k) {
  const auto seq = loop_.send({.verb = cdlab_msg_CONTROL_PAUSE,
                               .target = "plant",
                               .at_sample = static_cast<unsigned long long>(k)});
  return loop_.await_reply(seq, "plant", "PAUSE at sample " + std::to_string(k));
}

void SwapCoordinator::process_requests() {
  while (auto r = loop_.control().next_request()) {
    Outcome o;
    try {
      o = handle(*r);
    } catch (const std::exception& e) {
      loop_.control().answer_request(*r, Reply{false, e.what()}, 0);
      throw;
    }
    loop_.control().answer_request(*r, o.reply, o.k);
    const char* what = r->verb == RequestVerb::pause    ? "pause"
                       : r->verb == RequestVerb::resume ? "resume"
                                                        : "swap";
    if (!o.reply.ready)
      loop_.event(
          std::string(what) + "-refused",
          (r->verb == RequestVerb::swap ? "to " + r->controller + ": " : "") + o.reply.detail);
    std::fprintf(stderr, "cdlab: %s request %s: %s\n", what, o.reply.ready ? "accepted" : "refused",
                 o.reply.detail.c_str());
  }
}

SwapCoordinator::Outcome SwapCoordinator::pause(const OperatorRequest& r) {
  // Refusals were decided by rules_ (handle()).
  const std::string& name = arm().name;
  const long long samples = rules_.arm_samples();
  const unsigned long long at = r.at_sample;
  std::string last_refusal;
  for (int attempt = 0; attempt < 5; ++attempt) {
    const long long k = candidate(at, attempt);
    if (k >= samples)
      return refuse("arm " + name + " ends before sample " + std::to_string(k) + " (0.." +
                    std::to_string(samples - 1) + ")");
    const Reply p = pause_plant(k);
    if (!p.ready) {
      if (at > 0)
        return refuse("the plant cannot pause before sample " + std::to_string(k) + ": " +
                      p.detail);
      last_refusal = p.detail;
      continue;  // the plant was faster (or refuses any: a real-time plant): further ahead
    }
    paused_ = true;
    pause_k_ = k;
    loop_.record_event(name, k, static_cast<double>(k) * s_.plant.sample_time, "paused",
                       "an operator paused arm " + name + " before sample " + std::to_string(k));
    return {Reply{true, "arm " + name + " pauses before sample " + std::to_string(k)},
            static_cast<unsigned long long>(k)};
  }
  return refuse("the plant refused PAUSE at 5 samples of arm " + name +
                ", the last: " + last_refusal);
}

SwapCoordinator::Outcome SwapCoordinator::resume_request() {
  // Refusals were decided by rules_ (handle()).
  const std::string& name = arm().name;
  const auto seq = loop_.send({.verb = cdlab_msg_CONTROL_RESUME, .target = "plant"});
  const Reply p = loop_.await_reply(seq, "plant", "RESUME");
  if (!p.ready) return refuse("the plant refused RESUME: " + p.detail);
  paused_ = false;
  loop_.samples().note_progress();
  // Where the loop goes on: the paused sample, or (a pause not reached yet) the next one.
  const long long k = std::min(pause_k_, loop_.samples().last_k() + 1);
  loop_.record_event(name, k, static_cast<double>(k) * s_.plant.sample_time, "resumed",
                     "an operator resumed arm " + name + " (plant: " + p.detail + ")");
  return {Reply{true, "arm " + name + " resumed at sample " + std::to_string(k)},
          static_cast<unsigned long long>(k)};
}

SwapCoordinator::Outcome SwapCoordinator::handle(const OperatorRequest& r) {
  const run::SwapDecision d = rules_.decide(r, progress());
  if (d.action == run::SwapDecision::Action::refuse) return refuse(d.why);
  if (r.verb == RequestVerb::pause) return pause(r);
  if (r.verb == RequestVerb::resume) return resume_request();
  if (d.action == run::SwapDecision::Action::pending) {
    // A later arm, or this one before its plant starts: sent with the arm's scheduled swaps.
    pending_[d.arm][d.k] = r.controller;
    loop_.record_event(d.arm, d.k, static_cast<double>(d.k) * s_.plant.sample_time,
                       "swap-requested", "to " + r.controller + " (pending until the arm starts)");
    return {Reply{true, "swap to " + r.controller + " at sample " + std::to_string(d.k) +
                            " of arm " + d.arm},
            static_cast<unsigned long long>(d.k)};
  }
  return live_swap(r.controller, r.at_sample);
}

SwapCoordinator::Outcome SwapCoordinator::live_swap(const std::string& to, unsigned long long at) {
  const std::string& name = arm().name;
  const long long samples = rules_.arm_samples();
  SampleJoiner& joiner = loop_.samples();
  const auto accepted = [&](long long k, const std::string& note) {
    return Outcome{
        Reply{true, "swap to " + to + " at sample " + std::to_string(k) + " of arm " + name + note},
        static_cast<unsigned long long>(k)};
  };
  if (at > 0 && static_cast<long long>(at) <= joiner.last_k())
    return refuse("sample " + std::to_string(at) + " of arm " + name +
                  " has passed (the plant is at sample " + std::to_string(joiner.last_k()) + ")");
  // While an operator's pause holds the plant before pause_k_ it cannot pass K >= pause_k_
  // before the RESUME, which waits its turn behind this request: no PAUSE of its own then.
  const bool held = paused_;
  if (held && at > 0 && static_cast<long long>(at) < pause_k_)
    return refuse("arm " + name + " is paused before sample " + std::to_string(pause_k_) +
                  "; while paused a swap lands there or later (resume first for an earlier one)");
  std::string last_refusal;
  for (int attempt = 0; attempt < 5; ++attempt) {
    const long long k = held && at == 0 ? pause_k_ : candidate(at, attempt);
    if (k >= samples)
      return refuse("arm " + name + " ends before sample " + std::to_string(k) + " (0.." +
                    std::to_string(samples - 1) + ")");
    if (const auto there = owners_.switched_on_at(static_cast<unsigned long long>(k));
        !there.empty()) {
      if (there != to)
        return refuse("a swap to " + std::string(there) + " is scheduled at sample " +
                      std::to_string(k) + " of arm " + name + " already; choose another sample");
      return accepted(k, " (scheduled already)");
    }
    const std::string owner = in_charge(k - 1);
    if (owner == to) return accepted(k, " (" + to + " is in charge already)");
    // A swap adds at most two switches of the incoming and one of the outgoing; the plant's
    // guard and the command writers keep the same bounded timeline.
    if (owners_.switches(to) + 2 > core::OwnershipTimeline::kMaxSwitches ||
        owners_.switches(owner) + 1 > core::OwnershipTimeline::kMaxSwitches)
      return refuse("arm " + name + " has taken as many swaps as a timeline holds (" +
                    std::to_string(core::OwnershipTimeline::kMaxSwitches) +
                    " switches per controller)");
    // Lockstep hand-over: the plant holds Profile K back until both controllers have
    // acknowledged their part, whatever the timing.
    if (!held) {
      const Reply paused = pause_plant(k);
      if (!paused.ready) {
        if (at > 0)
          return refuse("the plant cannot pause before sample " + std::to_string(k) + " of arm " +
                        name + ": " + paused.detail);
        last_refusal = paused.detail;
        continue;  // the plant was faster: choose a later sample, twice as far ahead
      }
    }
    const Reply on = activate(k, to);
    if (!on.ready) {
      if (!held) resume();
      return refuse(to + " refused ACTIVATE at sample " + std::to_string(k) + ": " + on.detail);
    }
    const std::string outgoing = hand_over(k, to);
    if (!held) resume();
    const std::string note = held ? ", while paused" : "";
    loop_.record_event(
        name, k, static_cast<double>(k) * s_.plant.sample_time, "swap-requested",
        "to " + to + " at k = " + std::to_string(k) + " (from " + outgoing + note + ")");
    return accepted(k, held ? " (while paused)" : "");
  }
  return refuse("the plant kept passing the chosen sample of arm " + name + " (" + last_refusal +
                ")");
}

}  // namespace cdlab::orchestrator
