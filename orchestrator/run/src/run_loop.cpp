#include "run_loop.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "cdlab/core/text_format.hpp"
#include "cdlab/dds/component.hpp"
#include "cdlab/run/components.hpp"

namespace cdlab::orchestrator {
using core::join;
using core::seconds;

namespace fs = std::filesystem;

namespace {

// Waitset tokens of the readers.
constexpr dds_attach_t kControlTokens = 1;  // Status, Control
constexpr dds_attach_t kSampleTokens = 3;   // Profile, AppliedInput
constexpr dds_attach_t kDesignTokens = 5;   // ProcessModel, ControllerDesign
constexpr dds_attach_t kRefusalToken = 7;   // CommandRefusal
// Tallies kept per run: the plant counts at most 8 ids and "(others)" per arm; anything
// beyond this came from somebody else than the plant.
constexpr std::size_t kMaxRefusals = 256;
constexpr std::size_t kMaxRefusalName = 64;

}  // namespace

// ------------------------------------------------------------------------------ signals

// ------------------------------------------------------------------------------ run loop

RunLoop::RunLoop(const config::Scenario& s, const RunOptions& o, std::string run_id,
                 RunRecord& record)
    : s_(s),
      o_(o),
      components_(run_components(s)),
      record_(record),
      participant_(o.dds.domain, o.dds.partition, o.dds.network),
      ws_(participant_),
      display_(participant_),
      control_(participant_, run_id, s.source, o.seed, &display_),
      samples_(participant_, run_id, record, &display_),
      designs_(participant_, run_id, record),
      refusals_in_(participant_) {
  control_.set_run_components(components_);
  control_.attach(ws_, kControlTokens);
  ws_.attach(refusals_in_.condition(), kRefusalToken);
  samples_.attach(ws_, kSampleTokens);
  designs_.attach(ws_, kDesignTokens);
  dds::StopSignals::set_wake_guard(ws_.guard());
}

RunLoop::~RunLoop() {
  dds::StopSignals::clear_wake_guard(ws_.guard());
  // All children at once: each one's exit can take Cyclone's writer linger (a dead peer never
  // acknowledges), which one after the other would add up. They exit while the members below
  // are deleted; ~ChildProcess reaps them (and kills one that does not exit within its grace).
  for (auto& c : children_) c.signal(SIGTERM);
}

void RunLoop::start_children() {
  if (o_.attach) return;
  const fs::path logs = fs::path(o_.out_dir) / "logs";
  fs::create_directories(logs);
  for (const LaunchSpec& c : launch_plan(s_, o_.bin_dir, o_.dds)) {
    const std::string log = (logs / (c.id + ".log")).string();
    children_.emplace_back(c.id, c.argv, log);
    std::fprintf(stderr, "cdlab: started %s (pid %d): %s, log %s\n", c.id.c_str(),
                 static_cast<int>(children_.back().pid()), c.argv.front().c_str(), log.c_str());
  }
}

void RunLoop::pump(std::chrono::milliseconds wait) {
  if (supervising_ && dds::StopSignals::requested()) throw std::runtime_error("interrupted");
  ws_.wait(wait);
  ws_.clear_wake();
  control_.drain(
      [this](const std::string& kind, const std::string& detail) { event(kind, detail); });
  samples_.drain();
  display_.flush(std::chrono::steady_clock::now());  // the last sample before a lull, too
  designs_.drain();
  drain_refusals();
  record_.commit_if_due();  // a batch of samples must not wait for the next sample to commit
  control_.heartbeat_if_due();
  if (supervising_) supervise();
}

void RunLoop::supervise() {
  if (dds::StopSignals::requested()) throw std::runtime_error("interrupted");
  for (auto& c : children_)
    if (!c.running()) {
      const auto code = c.exit_code();
      if (failed_over(c.name(), code.value_or(-1))) continue;
      throw std::runtime_error(
          "component " + c.name() + " died (exit code " + std::to_string(code.value_or(-1)) +
          "); its log: " + (fs::path(o_.out_dir) / "logs" / (c.name() + ".log")).string());
    }
  for (const auto& name : components_) {
    const Peer* p = control_.peer(name);
    if (p != nullptr && p->failed && p->run_id == control_.run_id())
      throw std::runtime_error("component " + name + " failed: " + p->failure);
  }
  if (o_.attach && watch_heartbeats_) {
    const auto now = Clock::now();
    for (const auto& name : components_) {
      const Peer* p = control_.peer(name);
      if (p == nullptr) continue;
      if (std::find(failovers_.begin(), failovers_.end(), name) != failovers_.end()) continue;
      // A lapse it comes back from within the grace was a stall (a busy machine), not a death.
      const bool lost = control_.lost(name, std::chrono::milliseconds(o_.dds.liveliness_grace_ms));
      // An attached owner with a hot standby fails over as a child does (no exit code: -1).
      if (lost && failed_over(name, -1)) continue;
      if (lost)
        throw std::runtime_error("component " + name + " is gone: its Status lost liveliness (" +
                                 std::to_string(dds::kStatusLeaseMs) + " ms lease, not back " +
                                 std::to_string(o_.dds.liveliness_grace_ms) +
                                 " ms later (--liveliness-grace); the process died or is cut "
                                 "off)");
      if (now - p->last_seen > o_.heartbeat_timeout)
        throw std::runtime_error("component " + name + " sent no Status for " +
                                 seconds(o_.heartbeat_timeout) +
                                 " (--heartbeat-timeout): it is gone or cut off");
    }
  }
}

std::vector<std::string> RunLoop::lost_components() {
  std::vector<std::string> lost;
  for (auto& c : children_)
    if (!c.running()) lost.push_back(c.name());
  for (const auto& name : components_) {
    const Peer* p = control_.peer(name);
    if (p != nullptr && !p->alive && std::find(lost.begin(), lost.end(), name) == lost.end())
      lost.push_back(name);
  }
  return lost;
}

std::vector<std::string> RunLoop::collect(unsigned long long seq,
                                          const std::vector<std::string>& who,
                                          core::Timeout timeout,
                                          std::map<std::string, Reply>& replies) {
  std::set<std::string> missing(who.begin(), who.end());
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    for (auto it = missing.begin(); it != missing.end();) {
      if (auto r = control_.reply(*it, seq)) {
        replies[*it] = std::move(*r);
        it = missing.erase(it);
      } else {
        ++it;
      }
    }
    if (missing.empty() || Clock::now() >= deadline) break;
    pump(std::chrono::milliseconds(20));
  }
  return {missing.begin(), missing.end()};
}

void RunLoop::await(unsigned long long seq, const std::vector<std::string>& who,
                    const std::string& what) {
  std::map<std::string, Reply> replies;
  const auto missing = collect(seq, who, o_.answer_timeout, replies);
  for (const auto& [name, r] : replies)
    if (!r.ready)
      throw std::runtime_error("component " + name + " refused " + what + ": " + r.detail);
  if (!missing.empty())
    throw std::runtime_error("no answer to " + what + " from component(s) " + join(missing) +
                             " within " + seconds(o_.answer_timeout) + " (--answer-timeout)");
}

Reply RunLoop::await_reply(unsigned long long seq, const std::string& component,
                           const std::string& what) {
  std::map<std::string, Reply> replies;
  if (!collect(seq, {component}, o_.answer_timeout, replies).empty())
    throw std::runtime_error("no answer to " + what + " from component " + component + " within " +
                             seconds(o_.answer_timeout) + " (--answer-timeout)");
  return replies.at(component);
}

void RunLoop::call(const Command& c, const std::vector<std::string>& who, const std::string& what) {
  await(send(c), who, what);
}

std::vector<std::string> RunLoop::wait_children_exit(core::Timeout timeout) {
  const auto deadline = Clock::now() + timeout;
  std::vector<std::string> stopped;
  for (auto& c : children_) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (!c.wait(std::max(left, std::chrono::milliseconds(0)))) {
      stopped.push_back(c.name());
      c.stop();
    }
  }
  return stopped;
}

void RunLoop::event(const std::string& kind, const std::string& detail) {
  record_.event(samples_.label(), std::max(samples_.last_k(), 0LL), samples_.last_t(), kind,
                detail);
}

void RunLoop::drain_refusals() {
  while (refusals_in_.take()) {
    const cdlab_msg_CommandRefusal& m = refusals_in_.sample();
    if (dds::text(m.run_id) != control_.run_id()) continue;
    RefusedCommands r;
    r.arm = std::string(dds::text(m.arm));
    r.controller = std::string(dds::text(m.source));
    // Untrusted like every sample: bounded, and one tally per (arm, source), the first.
    if (r.arm.empty() || r.arm.size() > kMaxRefusalName || r.controller.size() > kMaxRefusalName)
      continue;
    if (refusals_.size() >= kMaxRefusals) continue;
    if (std::any_of(refusals_.begin(), refusals_.end(), [&](const RefusedCommands& o) {
          return o.arm == r.arm && o.controller == r.controller;
        }))
      continue;
    r.count = m.count;
    r.first_k = m.first_k;
    r.last_k = m.last_k;
    record_.refused(r);
    refusals_.push_back(std::move(r));
  }
}

bool RunLoop::failed_over(const std::string& name, int code) {
  if (std::find(failovers_.begin(), failovers_.end(), name) != failovers_.end()) return true;
  if (name.empty() || name != covered_owner_) return false;
  failovers_.push_back(name);
  failover_k_.push_back(std::max(samples_.last_k(), 0LL));
  const std::string how = code >= 0 || !o_.attach ? " died (exit code " + std::to_string(code) + ")"
                                                  : " is gone (its Status lost liveliness)";
  const std::string detail = name + how + "; its hot standby " + covered_standby_ +
                             " answers from the next sample the plant repeats (last sample " +
                             std::to_string(std::max(samples_.last_k(), 0LL)) + ")";
  std::fprintf(stderr, "cdlab: failover: %s\n", detail.c_str());
  event("failover", detail);
  control_.set_state("running", "failover: " + detail);
  return true;
}

}  // namespace cdlab::orchestrator
