#include "cdlab/remote/remote.hpp"

#include <unistd.h>

#include <atomic>
#include <map>
#include <stdexcept>
#include <thread>

#include "cdlab/dds/component.hpp"
#include "cdlab/dds/endpoint.hpp"

namespace cdlab::orchestrator {

namespace {
using Clock = std::chrono::steady_clock;
constexpr auto kPoll = std::chrono::milliseconds(20);
/// A request not answered this long is sent again (same seq: answered once, executed once).
constexpr auto kResend = std::chrono::milliseconds(1000);
}  // namespace

namespace {

/// Control `verb` to "orchestrator" of the run on this domain/partition; its answer.
SwapAnswer request(const dds::DdsOptions& o, cdlab_msg_ControlCommand verb, const char* what,
                   const std::string& to, const std::string& arm, unsigned long long at_sample,
                   core::Timeout timeout) {
  dds::Participant p(o.domain, o.partition, o.network);
  dds::Writer<cdlab_msg_Control> control(p);
  dds::Subscription<cdlab_msg_Status> status(p);
  const cdlab_msg_Status& st = status.sample();
  const auto deadline = Clock::now() + timeout;
  std::string run_id;
  // The orchestrator's Status is transient-local: its latest sample names the run.
  while (run_id.empty()) {
    while (status.take())
      if (dds::text(st.component_id) == "orchestrator") run_id = std::string(dds::text(st.run_id));
    if (!run_id.empty()) break;
    if (Clock::now() > deadline)
      throw std::runtime_error("no cdlab run found on domain " + std::to_string(o.domain) +
                               ", partition " + o.partition);
    std::this_thread::sleep_for(kPoll);
  }
  if (!control.wait_for_readers(1, std::chrono::duration_cast<std::chrono::milliseconds>(
                                       std::max(deadline - Clock::now(), Clock::duration(0)))))
    throw std::runtime_error("the orchestrator of run " + run_id + " does not read Control");
  dds::Sample<cdlab_msg_Control> c;
  dds::assign_string(c->run_id, run_id);
  // A sequence number of its own range, so the answer can be told from other Status; unique
  // per request of this process too (the dashboard asks many times, and the orchestrator
  // answers a repeated seq with its first answer): pid (< 2^22) above a 20-bit counter.
  static std::atomic<unsigned long long> requests{0};
  c->seq = (1ull << 43) + (static_cast<unsigned long long>(::getpid()) << 20) +
           (requests.fetch_add(1) & ((1ull << 20) - 1));
  c->command = verb;
  dds::assign_string(c->target, "orchestrator");
  dds::assign_string(c->controller, to);
  dds::assign_string(c->arm, arm);
  c->at_sample = at_sample;
  auto sent = Clock::now();
  control.write(c);
  while (Clock::now() < deadline) {
    while (status.take()) {
      if (dds::text(st.component_id) != "orchestrator" || st.control_seq != c->seq ||
          dds::text(st.run_id) != run_id)
        continue;
      if (st.kind != cdlab_msg_STATUS_READY && st.kind != cdlab_msg_STATUS_FAULT) continue;
      return {st.kind == cdlab_msg_STATUS_READY, st.k, run_id, std::string(dds::text(st.detail))};
    }
    if (Clock::now() - sent > kResend) {
      control.write(c);  // the first may have gone before the orchestrator's reader matched
      sent = Clock::now();
    }
    std::this_thread::sleep_for(kPoll);
  }
  throw std::runtime_error("the orchestrator of run " + run_id + " did not answer the " + what +
                           " request");
}

}  // namespace

SwapAnswer request_swap(const dds::DdsOptions& o, const std::string& to, const std::string& arm,
                        unsigned long long at_sample, core::Timeout timeout) {
  return request(o, cdlab_msg_CONTROL_SWAP, "swap", to, arm, at_sample, timeout);
}

SwapAnswer request_pause(const dds::DdsOptions& o, unsigned long long at_sample,
                         core::Timeout timeout) {
  return request(o, cdlab_msg_CONTROL_PAUSE, "pause", "", "", at_sample, timeout);
}

SwapAnswer request_resume(const dds::DdsOptions& o, core::Timeout timeout) {
  return request(o, cdlab_msg_CONTROL_RESUME, "resume", "", "", 0, timeout);
}

BusSnapshot listen(const dds::DdsOptions& o, core::Timeout duration) {
  dds::Participant p(o.domain, o.partition, o.network);
  dds::Subscription<cdlab_msg_Status> status(p);
  dds::Subscription<cdlab_msg_Profile> profiles(p);
  dds::Subscription<cdlab_msg_AppliedInput> applied(p);
  std::map<std::string, BusSnapshot::Seen> seen;
  BusSnapshot snap;
  auto drain_status = [&] {
    while (status.take()) {
      const cdlab_msg_Status& st = status.sample();
      const std::string id(dds::text(st.component_id));
      seen[id] = {id, std::string(dds::text(st.run_id)), std::string(dds::text(st.state))};
    }
  };
  // Discovery first (a plant's writer must have matched, or its Profiles could be missed),
  // then `duration` of listening; Profiles are volatile: only those published meanwhile come.
  const auto match_deadline = Clock::now() + std::chrono::seconds(2);
  while (Clock::now() < match_deadline &&
         (profiles.reader().matched_writers() == 0 || applied.reader().matched_writers() == 0)) {
    drain_status();
    std::this_thread::sleep_for(kPoll);
  }
  const auto end = Clock::now() + duration;
  for (;;) {
    drain_status();
    while (profiles.take()) ++snap.profiles;
    while (applied.take()) ++snap.applied;
    if (Clock::now() >= end) break;
    std::this_thread::sleep_for(kPoll);
  }
  for (auto& [id, s] : seen) snap.components.push_back(std::move(s));
  return snap;
}

}  // namespace cdlab::orchestrator
