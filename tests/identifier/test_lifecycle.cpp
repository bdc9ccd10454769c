// IdentifierLifecycle against the protocol written out by hand (docs/PROTOCOL.md, identifier:
// idle, armed, identifying): every legal move, and every other one refused and changing
// nothing. Above all: STOP ends idle from every state (an attached identifier is ready for
// the next run, not "armed" with an old run's plan).

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cdlab/identifier/identifier_lifecycle.hpp"

namespace {

using cdlab::ident::IdentifierLifecycle;
using S = cdlab::ident::IdentifierState;
using V = cdlab::ident::IdentifierVerb;

IdentifierLifecycle reach(S s) {
  IdentifierLifecycle m;
  if (s == S::idle) return m;
  EXPECT_FALSE(m.apply(V::reset_plan));
  if (s == S::identifying) {
    EXPECT_FALSE(m.apply(V::identify));
  }
  return m;
}

struct Move {
  S from;
  V verb;
  S to;
};

const std::vector<Move> kMoves = {
    {S::idle, V::reset_plan, S::armed},
    {S::idle, V::reset_given, S::idle},
    {S::idle, V::deactivate, S::idle},
    {S::idle, V::stop, S::idle},
    {S::armed, V::reset_plan, S::armed},
    {S::armed, V::reset_given, S::idle},
    {S::armed, V::identify, S::identifying},
    {S::armed, V::deactivate, S::armed},
    {S::armed, V::stop, S::idle},
    {S::identifying, V::reset_plan, S::armed},
    {S::identifying, V::reset_given, S::idle},
    {S::identifying, V::deactivate, S::identifying},
    {S::identifying, V::done, S::idle},
    {S::identifying, V::abort, S::idle},
    {S::identifying, V::stop, S::idle},
};

constexpr V kVerbs[] = {V::reset_plan, V::reset_given, V::identify, V::deactivate,
                        V::done,       V::abort,       V::stop};
constexpr S kStates[] = {S::idle, S::armed, S::identifying};

}  // namespace

TEST(IdentifierLifecycle, EveryLegalMoveIsTaken) {
  for (const Move& mv : kMoves) {
    IdentifierLifecycle m = reach(mv.from);
    ASSERT_EQ(m.state(), mv.from);
    const auto r = m.apply(mv.verb);
    EXPECT_FALSE(r.has_value()) << r->message();
    EXPECT_EQ(m.state(), mv.to) << to_string(mv.from) << " + " << to_string(mv.verb);
  }
}

TEST(IdentifierLifecycle, EveryOtherMoveIsRefusedNamingStateAndVerb) {
  int refused = 0;
  for (const S s : kStates)
    for (const V v : kVerbs) {
      bool legal = false;
      for (const Move& mv : kMoves) legal = legal || (mv.from == s && mv.verb == v);
      if (legal) continue;
      IdentifierLifecycle m = reach(s);
      const auto r = m.apply(v);
      ASSERT_TRUE(r.has_value()) << to_string(s) << " took " << to_string(v);
      EXPECT_EQ(m.state(), s);
      const std::string text = r->message();
      EXPECT_NE(text.find(to_string(v)), std::string::npos) << text;
      EXPECT_NE(text.find(std::string("in state ") + to_string(s)), std::string::npos) << text;
      ++refused;
    }
  EXPECT_EQ(refused, 6);  // idle: IDENTIFY, done, abort; armed: done, abort; identifying: IDENTIFY
  EXPECT_EQ(IdentifierLifecycle::transitions().size(), kMoves.size());
}

TEST(IdentifierLifecycle, AnArmsPlanThatNeverRanDoesNotOutliveTheRun) {
  // Each arm's RESET of everyone builds a bump plan; the run ends with STOP.
  IdentifierLifecycle m;
  ASSERT_FALSE(m.apply(V::reset_plan));
  ASSERT_FALSE(m.apply(V::identify));
  ASSERT_FALSE(m.apply(V::done));
  ASSERT_FALSE(m.apply(V::reset_plan));  // arm 1
  ASSERT_FALSE(m.apply(V::reset_plan));  // arm 2
  EXPECT_EQ(m.state(), S::armed);
  ASSERT_FALSE(m.apply(V::stop));
  EXPECT_EQ(m.state(), S::idle);
  EXPECT_STREQ(to_string(m.state()), "idle");
  EXPECT_EQ(m.apply(V::identify)->message(),
            "IDENTIFY refused in state idle: not armed: no usable RESET (or the plan already ran)");
}
