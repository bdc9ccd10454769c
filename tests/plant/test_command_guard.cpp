// CommandGuard (docs/PROTOCOL.md "Command guard"): who may steer sample k, from the run's
// IDENTIFY / ACTIVATE / DEACTIVATE as the plant sees them on the wire.

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "cdlab/plant/command_guard.hpp"

namespace {

using cdlab::plant::CommandGuard;
using cdlab::plant::GuardSwitch;

constexpr const char* kRun = "run-1";

/// "c3" and the like (appends: GCC 12's -Wrestrict misfires on "c" + std::string).
std::string numbered(const char* prefix, std::size_t i) {
  std::string s = prefix;
  s += std::to_string(i);
  return s;
}

}  // namespace

TEST(CommandGuard, UntilSomebodySaysWhoSteersEverySourceIsTaken) {
  CommandGuard g;
  g.begin(kRun, 1);
  EXPECT_FALSE(g.armed());
  EXPECT_TRUE(g.allows("anyone", 0));
  EXPECT_TRUE(g.observe(GuardSwitch::activate, kRun, 2, "svd", "plant", 0));
  EXPECT_TRUE(g.armed());
  EXPECT_TRUE(g.allows("svd", 0));
  EXPECT_FALSE(g.allows("anyone", 0));
}

TEST(CommandGuard, OwnerSourceAndSampleWindow) {
  CommandGuard g;
  g.begin(kRun, 10);
  ASSERT_TRUE(g.observe(GuardSwitch::identify, kRun, 11, "identifier", "plant", 0));
  ASSERT_TRUE(g.observe(GuardSwitch::deactivate, kRun, 12, "identifier", "plant", 40));
  ASSERT_TRUE(g.observe(GuardSwitch::activate, kRun, 13, "svd", "plant", 40));
  EXPECT_TRUE(g.allows("identifier", 39));
  EXPECT_FALSE(g.allows("identifier", 40));
  EXPECT_FALSE(g.allows("svd", 39));
  EXPECT_TRUE(g.allows("svd", 40));
  EXPECT_EQ(g.allowed_at(39), "'identifier'");
  EXPECT_EQ(g.allowed_at(40), "'svd'");
}

TEST(CommandGuard, OtherRunsRepeatsOlderSeqsAndNonSourcesChangeNothing) {
  CommandGuard g;
  g.begin(kRun, 10);
  EXPECT_FALSE(g.observe(GuardSwitch::activate, "run-0", 20, "svd", "plant", 0));  // other run
  EXPECT_FALSE(g.observe(GuardSwitch::activate, kRun, 10, "svd", "plant", 0));     // the RESET's
  EXPECT_FALSE(g.observe(GuardSwitch::activate, kRun, 9, "svd", "plant", 0));      // older
  EXPECT_FALSE(g.observe(GuardSwitch::activate, "", 30, "svd", "plant", 0));       // no run
  EXPECT_FALSE(g.armed());
  EXPECT_FALSE(g.observe(GuardSwitch::activate, kRun, 11, "*", "plant", 0));
  EXPECT_FALSE(g.observe(GuardSwitch::activate, kRun, 12, "plant", "plant", 0));
  EXPECT_FALSE(g.observe(GuardSwitch::activate, kRun, 13, "", "plant", 0));
  EXPECT_FALSE(g.armed());
  ASSERT_TRUE(g.observe(GuardSwitch::activate, kRun, 14, "svd", "plant", 0));
  // A duplicate on the wire (same seq) is not taken again: a DEACTIVATE with it does nothing.
  EXPECT_FALSE(g.observe(GuardSwitch::deactivate, kRun, 14, "svd", "plant", 0));
  EXPECT_TRUE(g.allows("svd", 5));
  // A new RESET (begin) empties the timeline: nobody activated.
  g.begin("run-2", 1);
  EXPECT_FALSE(g.armed());
  EXPECT_TRUE(g.timeline().empty());
  EXPECT_FALSE(g.observe(GuardSwitch::activate, kRun, 15, "svd", "plant", 0));  // old run now
  EXPECT_EQ(g.run(), "run-2");
}

TEST(CommandGuard, RefusalsAreCountedPerIdBoundedAndCut) {
  CommandGuard g;
  EXPECT_TRUE(g.refuse("intruder", 3));
  EXPECT_FALSE(g.refuse("intruder", 7));
  ASSERT_EQ(g.tallies().size(), 1u);
  EXPECT_EQ(g.tallies()[0].count, 2u);
  EXPECT_EQ(g.tallies()[0].first_k, 3u);
  EXPECT_EQ(g.tallies()[0].last_k, 7u);
  const std::string long_id(100, 'x');
  EXPECT_TRUE(g.refuse(long_id, 8));
  EXPECT_EQ(g.tallies()[1].id.size(), CommandGuard::kMaxIdLength);
  EXPECT_FALSE(g.refuse(long_id + "y", 9));  // the same id once cut
  for (std::size_t i = g.tallies().size(); i < CommandGuard::kMaxTallies; ++i)
    EXPECT_TRUE(g.refuse(numbered("s", i), 10));
  EXPECT_TRUE(g.refuse("past-the-bound-1", 11));  // the first of the others
  EXPECT_FALSE(g.refuse("past-the-bound-2", 12));
  EXPECT_EQ(g.tallies().size(), CommandGuard::kMaxTallies);
  EXPECT_EQ(g.others(), 2u);
  EXPECT_EQ(g.total(), 2u + 2u + CommandGuard::kMaxTallies - 2 + 2u);
  g.clear_tallies();
  EXPECT_EQ(g.total(), 0u);
  EXPECT_TRUE(g.tallies().empty());
}

TEST(CommandGuard, RunIdsAreBounded) {
  CommandGuard g;
  EXPECT_THROW(g.begin(std::string(CommandGuard::kMaxRunIdLength + 1, 'r'), 1), std::length_error);
  g.begin(std::string(CommandGuard::kMaxRunIdLength, 'r'), 1);
  EXPECT_EQ(g.run().size(), CommandGuard::kMaxRunIdLength);
}

TEST(CommandGuard, LockstepVerdictsForTheSampleOtherSamplesAndDuplicates) {
  using V = cdlab::plant::LockstepVerdict;
  CommandGuard g;
  g.begin(kRun, 1);
  // Nobody said who steers: the sample's command of anyone is applied; others are faults.
  EXPECT_EQ(g.judge_lockstep("anyone", 7, 7, -1), V::apply);
  EXPECT_EQ(g.judge_lockstep("anyone", 5, 7, -1), V::stale);
  EXPECT_EQ(g.judge_lockstep("anyone", 9, 7, -1), V::future);
  ASSERT_TRUE(g.observe(GuardSwitch::activate, kRun, 2, "svd", "plant", 0));
  ASSERT_TRUE(g.observe(GuardSwitch::deactivate, kRun, 3, "svd", "plant", 10));
  ASSERT_TRUE(g.observe(GuardSwitch::activate, kRun, 4, "qpf", "plant", 10));
  EXPECT_EQ(g.judge_lockstep("svd", 7, 7, -1), V::apply);
  EXPECT_EQ(g.judge_lockstep("qpf", 7, 7, -1), V::hold_refused);    // not on yet
  EXPECT_EQ(g.judge_lockstep("svd", 10, 10, -1), V::hold_refused);  // off from 10
  EXPECT_EQ(g.judge_lockstep("qpf", 10, 10, -1), V::apply);
  // The re-sent answer to a repeated Profile k - 1 that already moved the plant on.
  EXPECT_EQ(g.judge_lockstep("svd", 6, 7, 6), V::duplicate);
  EXPECT_EQ(g.judge_lockstep("svd", 6, 7, 5), V::stale);  // 6 was not repeated: a stale one
  EXPECT_EQ(g.judge_lockstep("svd", 5, 7, 5), V::stale);  // not the sample just before
  // Another sample from a source of the run is a fault; from a stranger, counted only.
  EXPECT_EQ(g.judge_lockstep("svd", 8, 7, -1), V::future);
  EXPECT_EQ(g.judge_lockstep("intruder", 8, 7, -1), V::count_refused);
  EXPECT_EQ(g.judge_lockstep("intruder", 3, 7, -1), V::count_refused);
  // A source on at kc but not at k (svd's command for 9 while at 10) is still the run's.
  EXPECT_EQ(g.judge_lockstep("svd", 9, 11, -1), V::stale);
  EXPECT_STREQ(to_string(V::duplicate), "duplicate");
}
