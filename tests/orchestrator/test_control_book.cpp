// run::ControlBook (docs/PROTOCOL.md "Control handling"): what the orchestrator remembers of the
// Status and Control it hears, with the time passed in and no DDS. Each case pins a rule whose
// wrong version would pass a quick look: the eviction of made-up ids, the first FAULT kept, a
// repeated request answered with its first answer.

#include "cdlab/run/control_book.hpp"

#include <gtest/gtest.h>

#include <string>

namespace {

using cdlab::run::Clock;
using cdlab::run::ControlBook;
using cdlab::run::OperatorRequest;
using cdlab::run::PublishedCount;
using cdlab::run::Reply;
using cdlab::run::RequestEffect;
using cdlab::run::RequestVerb;
using cdlab::run::StatusIn;
using cdlab::run::StatusKind;
using std::chrono::seconds;

constexpr const char* kRun = "run-1";
const Clock::time_point t0{seconds(1000)};

/// "c3" and the like (appends: GCC 12's -Wrestrict misfires on "c" + std::string).
std::string numbered(const char* prefix, std::size_t i) {
  std::string s = prefix;
  s += std::to_string(i);
  return s;
}

StatusIn status(std::string_view component, StatusKind kind = StatusKind::heartbeat,
                unsigned long long seq = 0, std::string_view detail = "",
                std::string_view state = "idle", std::string_view run = kRun,
                std::uint64_t writer = 7) {
  StatusIn s;
  s.component = component;
  s.kind = kind;
  s.control_seq = seq;
  s.detail = detail;
  s.state = state;
  s.run_id = run;
  s.writer = writer;
  return s;
}

OperatorRequest request(unsigned long long seq) { return {seq, RequestVerb::swap, "qpf", "", 0}; }

}  // namespace

TEST(ControlBook, AnswersAreKeptByComponentAndSeqOfThisRunOnly) {
  ControlBook b(kRun);
  b.observe_status(status("plant", StatusKind::ready, 3, "reset done"), t0);
  b.observe_status(status("svd", StatusKind::fault, 3, "bad model"), t0);
  b.observe_status(status("qpf", StatusKind::ready, 3, "", "idle", "other-run"), t0);
  ASSERT_TRUE(b.reply("plant", 3).has_value());
  EXPECT_TRUE(b.reply("plant", 3)->ready);
  EXPECT_EQ(b.reply("plant", 3)->detail, "reset done");
  EXPECT_FALSE(b.reply("plant", 4).has_value());
  ASSERT_TRUE(b.reply("svd", 3).has_value());
  EXPECT_FALSE(b.reply("svd", 3)->ready);
  // Another run's answer is no answer, though its sender is a peer now.
  EXPECT_FALSE(b.reply("qpf", 3).has_value());
  ASSERT_NE(b.peer("qpf"), nullptr);
  EXPECT_EQ(b.peer("qpf")->run_id, "other-run");
}

TEST(ControlBook, FaultsAndInfosAreEventsAndTheFirstUnsolicitedFaultIsKept) {
  ControlBook b(kRun);
  auto e = b.observe_status(status("plant", StatusKind::fault, 0, "integrator failed"), t0);
  EXPECT_EQ(e.event_kind, "fault");
  EXPECT_EQ(e.event_detail, "plant: integrator failed");
  b.observe_status(status("plant", StatusKind::fault, 0, "second"), t0 + seconds(1));
  EXPECT_EQ(b.fault_of("plant").value_or(""), "integrator failed");
  e = b.observe_status(status("svd", StatusKind::info, 0, "settled"), t0);
  EXPECT_EQ(e.event_kind, "info");
  EXPECT_TRUE(b.observe_status(status("svd"), t0).event_kind.empty());
  b.observe_status(status("svd", StatusKind::done), t0);
  EXPECT_TRUE(b.done("svd"));
  EXPECT_FALSE(b.done("plant"));
  b.clear_notices();
  EXPECT_FALSE(b.fault_of("plant").has_value());
  EXPECT_FALSE(b.done("svd"));
}

TEST(ControlBook, AFaultHeartbeatMarksThePeerFailedWithItsDetailOrItsFirstFault) {
  ControlBook b(kRun);
  b.observe_status(status("plant", StatusKind::fault, 0, "CVODE error"), t0);
  b.observe_status(status("plant", StatusKind::heartbeat, 0, "", "fault"), t0);
  ASSERT_NE(b.peer("plant"), nullptr);
  EXPECT_TRUE(b.peer("plant")->failed);
  EXPECT_EQ(b.peer("plant")->failure, "CVODE error");
  b.observe_status(status("svd", StatusKind::heartbeat, 0, "stopped: NaN", "fault"), t0);
  EXPECT_EQ(b.peer("svd")->failure, "stopped: NaN");
  b.observe_status(status("svd", StatusKind::heartbeat, 0, "", "running"), t0);
  EXPECT_FALSE(b.peer("svd")->failed);
  // Another run's "fault" heartbeat says nothing about this run.
  b.observe_status(status("qpf", StatusKind::heartbeat, 0, "x", "fault", "other-run"), t0);
  EXPECT_FALSE(b.peer("qpf")->failed);
}

TEST(ControlBook, PeersTrackTimesWritersLivelinessAndPublishedCounts) {
  ControlBook b(kRun);
  auto s = status("plant");
  s.published = {PublishedCount{"Profile", 5, 2}};
  auto e = b.observe_status(s, t0);
  EXPECT_TRUE(e.new_writer);
  EXPECT_TRUE(e.forgotten_writers.empty());
  b.set_participant("plant", {1, 2, 3});
  e = b.observe_status(status("plant"), t0 + seconds(2));
  EXPECT_FALSE(e.new_writer);
  const auto* p = b.peer("plant");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->first_seen, t0);
  EXPECT_EQ(p->last_seen, t0 + seconds(2));
  EXPECT_EQ(p->participant[1], 2);
  EXPECT_TRUE(p->published.empty());  // the latest Status's counts, not an accumulation
  // A new writer (the process restarted): the old one is forgotten, the participant unknown.
  e = b.observe_status(status("plant", StatusKind::heartbeat, 0, "", "idle", kRun, 9), t0);
  EXPECT_TRUE(e.new_writer);
  ASSERT_EQ(e.forgotten_writers.size(), 1u);
  EXPECT_EQ(e.forgotten_writers[0], 7u);
  EXPECT_EQ(b.peer("plant")->participant[1], 0);
  // An instance state change (no data) updates liveliness only, and never adds a peer.
  auto gone = status("plant");
  gone.valid_data = false;
  gone.alive = false;
  b.observe_status(gone, t0 + seconds(5));
  EXPECT_FALSE(b.peer("plant")->alive);
  EXPECT_EQ(b.peer("plant")->last_seen, t0);
  gone.component = "stranger";
  b.observe_status(gone, t0);
  EXPECT_EQ(b.peer("stranger"), nullptr);
  // At most kMaxPublished counts are kept.
  auto many = status("svd");
  for (std::size_t i = 0; i < ControlBook::kMaxPublished + 3; ++i)
    many.published.push_back({numbered("t", i), i, 0});
  b.observe_status(many, t0);
  EXPECT_EQ(b.peer("svd")->published.size(), ControlBook::kMaxPublished);
}

TEST(ControlBook, AFloodOfMadeUpIdsEvictsOnlyStaleOnesAndNeverTheRunsComponents) {
  ControlBook b(kRun);
  b.set_run_components({"plant"});
  // The memory fills at t0 (writers 1.. so that evictions can be seen).
  for (std::size_t i = 0; i < ControlBook::kMaxPeers; ++i)
    b.observe_status(status(numbered("fake", i), StatusKind::heartbeat, 0, "", "idle", kRun, i + 1),
                     t0);
  EXPECT_EQ(b.peers().size(), ControlBook::kMaxPeers);
  // Every entry fresh: a new id is not kept, nothing is forgotten.
  auto e = b.observe_status(status("newcomer"), t0 + seconds(5));
  EXPECT_EQ(b.peer("newcomer"), nullptr);
  EXPECT_TRUE(e.forgotten_writers.empty());
  EXPECT_EQ(b.peers().size(), ControlBook::kMaxPeers);
  // The run's own component is kept over the bound.
  b.observe_status(status("plant"), t0 + seconds(5));
  EXPECT_NE(b.peer("plant"), nullptr);
  EXPECT_EQ(b.peers().size(), ControlBook::kMaxPeers + 1);
  // One made-up id keeps sending; the others go quiet. Past kPeerForgottenAfter a new id
  // evicts exactly the stale ones (not the refreshed one, not the run's plant) and is kept.
  b.observe_status(status("fake0", StatusKind::heartbeat, 0, "", "idle", kRun, 1), t0 + seconds(9));
  const auto later = t0 + ControlBook::kPeerForgottenAfter + seconds(1);
  e = b.observe_status(status("newcomer"), later);
  EXPECT_NE(b.peer("newcomer"), nullptr);
  EXPECT_NE(b.peer("fake0"), nullptr);
  EXPECT_NE(b.peer("plant"), nullptr);
  EXPECT_EQ(b.peer("fake1"), nullptr);
  EXPECT_EQ(b.peers().size(), 3u);
  EXPECT_EQ(e.forgotten_writers.size(), ControlBook::kMaxPeers - 1);
  // An id seen exactly kPeerForgottenAfter ago is not stale yet (last_seen >= now - 10 s).
  ControlBook c(kRun);
  for (std::size_t i = 0; i < ControlBook::kMaxPeers; ++i)
    c.observe_status(status(numbered("fake", i)), t0);
  c.observe_status(status("edge"), t0 + ControlBook::kPeerForgottenAfter);
  EXPECT_EQ(c.peer("edge"), nullptr);
}

TEST(ControlBook, OtherOrchestratorsAreBoundedAndTheLeastRecentlySeenGivesWay) {
  ControlBook b(kRun);
  b.observe_orchestrator(kRun, "running", t0);  // our own Status coming back
  EXPECT_TRUE(b.other_runs().empty());
  for (std::size_t i = 0; i < ControlBook::kMaxOtherRuns; ++i)
    b.observe_orchestrator(numbered("r", i), "running", t0 + seconds(static_cast<long>(i)));
  b.observe_orchestrator("r0", "finished", t0 + seconds(100));  // r0 is the freshest now
  b.observe_orchestrator("late", "starting", t0 + seconds(101));
  EXPECT_EQ(b.other_runs().size(), ControlBook::kMaxOtherRuns);
  EXPECT_EQ(b.other_runs().count("r1"), 0u);  // seen least recently
  ASSERT_EQ(b.other_runs().count("r0"), 1u);
  EXPECT_EQ(b.other_runs().at("r0").state, "finished");
  EXPECT_EQ(b.other_runs().at("r0").first_seen, t0);
  EXPECT_EQ(b.other_runs().count("late"), 1u);
}

TEST(ControlBook, ARepeatedRequestIsDroppedWhileQueuedAndAnsweredAgainAfter) {
  ControlBook b(kRun);
  EXPECT_EQ(b.observe_request(request(5)).action, RequestEffect::Action::queued);
  EXPECT_EQ(b.observe_request(request(5)).action, RequestEffect::Action::dropped);
  EXPECT_EQ(b.queued(), 1u);
  const auto r = b.next_request();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->seq, 5u);
  EXPECT_FALSE(b.next_request().has_value());
  b.answered(5, Reply{true, "swap to qpf at sample 40"}, 40);
  const auto again = b.observe_request(request(5));
  EXPECT_EQ(again.action, RequestEffect::Action::answer);
  EXPECT_TRUE(again.answer.ready);
  EXPECT_EQ(again.answer.detail, "swap to qpf at sample 40");
  EXPECT_EQ(again.k, 40u);
  EXPECT_EQ(b.queued(), 0u);  // a repeat is never handled twice
}

TEST(ControlBook, RequestsAreQueuedInOrderUpToTheBoundAndARefusedOneMayComeAgain) {
  ControlBook b(kRun);
  for (unsigned long long seq = 1; seq <= ControlBook::kMaxQueuedRequests; ++seq)
    EXPECT_EQ(b.observe_request(request(seq)).action, RequestEffect::Action::queued);
  const auto full = b.observe_request(request(1000));
  EXPECT_EQ(full.action, RequestEffect::Action::refused);
  EXPECT_FALSE(full.answer.ready);
  EXPECT_NE(full.answer.detail.find("too many requests"), std::string::npos);
  EXPECT_EQ(b.next_request()->seq, 1u);  // oldest first
  // Refused, not remembered: once there is room the same seq is taken.
  EXPECT_EQ(b.observe_request(request(1000)).action, RequestEffect::Action::queued);
}

TEST(ControlBook, TheRequestMemoryForgetsTheLowestSeqFirst) {
  ControlBook b(kRun);
  for (unsigned long long seq = 1; seq <= ControlBook::kMaxRememberedRequests; ++seq) {
    b.observe_request(request(seq));
    b.next_request();
    b.answered(seq, Reply{true, "ok"}, seq);
  }
  EXPECT_EQ(b.observe_request(request(1)).action, RequestEffect::Action::answer);
  // One more: seq 1 is forgotten (a repeat of it is new), the others still answered.
  EXPECT_EQ(b.observe_request(request(ControlBook::kMaxRememberedRequests + 1)).action,
            RequestEffect::Action::queued);
  EXPECT_EQ(b.observe_request(request(2)).action, RequestEffect::Action::answer);
  EXPECT_EQ(b.observe_request(request(1)).action, RequestEffect::Action::queued);
}
