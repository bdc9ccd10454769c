// core::OwnershipTimeline (docs/PROTOCOL.md "Command guard", "Swaps"): which source steers
// sample k. The plant's guard, the command writers, the swap coordinator and the sample joiner
// all answer "who owns k" with it, so each rule here is one they all rely on.

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "cdlab/core/ownership_timeline.hpp"

namespace {

using cdlab::core::OwnershipTimeline;

/// "c3" and the like (appends: GCC 12's -Wrestrict misfires on "c" + std::string).
std::string numbered(const char* prefix, std::size_t i) {
  std::string s = prefix;
  s += std::to_string(i);
  return s;
}

}  // namespace

TEST(OwnershipTimeline, ASourceOwnsFromItsSwitchOnUntilItsSwitchOff) {
  OwnershipTimeline t;
  EXPECT_TRUE(t.empty());
  t.set("svd", 0, true);
  t.set("svd", 50, false);
  t.set("qpf", 50, true);
  EXPECT_TRUE(t.owns("svd", 0));
  EXPECT_TRUE(t.owns("svd", 49));
  EXPECT_FALSE(t.owns("svd", 50));  // off from K, K included
  EXPECT_FALSE(t.owns("qpf", 49));
  EXPECT_TRUE(t.owns("qpf", 50));
  EXPECT_TRUE(t.owns("qpf", 1'000'000));
  EXPECT_FALSE(t.owns("intruder", 10));
  EXPECT_EQ(t.owners_at(10), "'svd'");
  EXPECT_EQ(t.owners_at(50), "'qpf'");
  EXPECT_EQ(t.sources(), 2u);
}

TEST(OwnershipTimeline, SwitchesAreOrderedBySampleNotByArrival) {
  OwnershipTimeline t;
  t.set("svd", 30, false);  // the swap's DEACTIVATE may arrive before the ACTIVATE at 0
  t.set("svd", 0, true);
  EXPECT_TRUE(t.owns("svd", 29));
  EXPECT_FALSE(t.owns("svd", 30));
  // A second switch at the same sample replaces the first.
  t.set("svd", 30, true);
  EXPECT_TRUE(t.owns("svd", 30));
}

TEST(OwnershipTimeline, HotStandbyAndOwnerAreBothOnAndNamedInOrder) {
  OwnershipTimeline t;
  t.set("svd", 0, true);
  t.set("svd-standby", 0, true);
  EXPECT_EQ(t.owners_at(0), "'svd', 'svd-standby'");
  EXPECT_EQ(OwnershipTimeline{}.owners_at(0), "nobody");
  OwnershipTimeline u = t;
  EXPECT_EQ(u, t);
  u.clear();
  EXPECT_TRUE(u.empty());
  EXPECT_NE(u, t);
}

TEST(OwnershipTimeline, SizesAreBounded) {
  OwnershipTimeline t;
  for (std::size_t i = 0; i < OwnershipTimeline::kMaxSources; ++i) t.set(numbered("c", i), 0, true);
  try {
    t.set("one-too-many", 0, true);
    FAIL() << "source " << OwnershipTimeline::kMaxSources + 1 << " was taken";
  } catch (const std::length_error& e) {
    EXPECT_NE(std::string(e.what()).find("one-too-many"), std::string::npos) << e.what();
  }
  OwnershipTimeline s;
  for (std::size_t k = 0; k < OwnershipTimeline::kMaxSwitches; ++k) s.set("svd", k, k % 2 == 0);
  EXPECT_EQ(s.switches("svd"), OwnershipTimeline::kMaxSwitches);
  EXPECT_THROW(s.set("svd", 100000, true), std::length_error);
  s.set("svd", 3, true);  // replacing one is no new switch
  EXPECT_EQ(s.switches("svd"), OwnershipTimeline::kMaxSwitches);
  EXPECT_EQ(s.switches("nobody"), 0u);
  EXPECT_TRUE(s.owns("svd", 3));
}

TEST(OwnershipTimeline, OwnsFromSeesALaterSwitchOnButNotOneThatIsOff) {
  OwnershipTimeline t;
  t.set("qpf", 40, true);
  t.set("svd", 0, true);
  t.set("svd", 40, false);
  EXPECT_FALSE(t.owns("qpf", 10));
  EXPECT_TRUE(t.owns_from("qpf", 10));  // scheduled: a writer must not give up yet
  EXPECT_TRUE(t.owns_from("svd", 39));
  EXPECT_FALSE(t.owns_from("svd", 40));  // off from 40 and never on again
  EXPECT_FALSE(t.owns_from("intruder", 0));
  t.set("svd", 70, true);  // A -> B -> A
  EXPECT_TRUE(t.owns_from("svd", 40));
  EXPECT_FALSE(t.owns("svd", 69));
  EXPECT_TRUE(t.owns("svd", 70));
}

TEST(OwnershipTimeline, OwnerIsTheFirstSourceOnAndEmptyWhenNobodyIs) {
  OwnershipTimeline t;
  EXPECT_TRUE(t.owner(0).empty());
  t.set("svd", 0, true);
  t.set("svd", 30, false);
  t.set("qpf", 30, true);
  t.set("qpf", 60, false);
  EXPECT_EQ(t.owner(0), "svd");
  EXPECT_EQ(t.owner(29), "svd");
  EXPECT_EQ(t.owner(30), "qpf");
  EXPECT_EQ(t.owner(59), "qpf");
  EXPECT_TRUE(t.owner(60).empty());
  t.set("svd-standby", 0, true);  // beside its owner: the owner, first set, is named
  EXPECT_EQ(t.owner(10), "svd");
  EXPECT_EQ(t.owner(60), "svd-standby");
}

TEST(OwnershipTimeline, SwitchedOnAtNamesOnlyASwitchOnExactlyThere) {
  OwnershipTimeline t;
  t.set("svd", 0, true);
  t.set("svd", 30, false);
  t.set("qpf", 30, true);
  EXPECT_EQ(t.switched_on_at(0), "svd");
  EXPECT_EQ(t.switched_on_at(30), "qpf");  // svd's switch at 30 is off
  EXPECT_TRUE(t.switched_on_at(29).empty());
  EXPECT_TRUE(t.switched_on_at(31).empty());  // owned there, but no switch
  t.set("qpf", 30, false);                    // replaced: no swap lands at 30 any more
  EXPECT_TRUE(t.switched_on_at(30).empty());
}

TEST(OwnershipTimeline, NextSwitchAfterIsTheEarliestOfAnySourceStrictlyLater) {
  OwnershipTimeline t;
  EXPECT_FALSE(t.next_switch_after(0).has_value());
  t.set("svd", 0, true);
  t.set("svd", 80, false);
  t.set("qpf", 50, true);
  t.set("qpf", 80, false);
  EXPECT_EQ(t.next_switch_after(0), 50u);  // strictly after: not the switch at 0
  EXPECT_EQ(t.next_switch_after(49), 50u);
  EXPECT_EQ(t.next_switch_after(50), 80u);
  EXPECT_FALSE(t.next_switch_after(80).has_value());
}
