// PlantLifecycle: the plant's state machine against the protocol written out here by hand
// (docs/PROTOCOL.md "Verbs", "State words"), not against its own table: every legal move is
// listed below and checked from a state reached by legal moves only; every other (state,
// pacing, verb) must be refused, unchanged, with a refusal naming the state and the verb.

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "cdlab/plant/plant_lifecycle.hpp"

namespace {

using cdlab::plant::PlantLifecycle;
using cdlab::plant::PlantPacing;
using cdlab::plant::PlantState;
using cdlab::plant::PlantVerb;
using S = PlantState;
using V = PlantVerb;
using P = PlantPacing;

/// A state and the pacing it runs with (idle, armed, finished, fault: lockstep for a lockstep
/// plant; the pacing of those states does not matter).
struct Where {
  S state;
  P pacing;
  bool realtime;  // the plant's --realtime
};

/// A lifecycle brought to `w` by legal moves only.
PlantLifecycle reach(const Where& w) {
  PlantLifecycle m(w.realtime);
  auto go = [&](V v) {
    auto r = m.apply(v);
    EXPECT_FALSE(r.has_value()) << r->message();
  };
  if (w.state == S::idle) return m;
  go(V::reset);
  if (w.state == S::armed) return m;
  go(w.pacing == P::open_loop ? V::open_loop : V::start);
  switch (w.state) {
    case S::holding:
      go(V::lose_writer);
      break;
    case S::paused:
      go(V::reach_pause);
      break;
    case S::finished:
      go(V::finish);
      break;
    case S::fault:
      go(V::fail);
      break;
    default:
      break;
  }
  return m;
}

// Every place a plant can be: 7 states, the running ones in each pacing they can have.
const std::vector<Where> kPlaces = {
    {S::idle, P::lockstep, false},     {S::armed, P::lockstep, false},
    {S::running, P::lockstep, false},  {S::running, P::realtime, true},
    {S::running, P::open_loop, false}, {S::holding, P::lockstep, false},
    {S::holding, P::realtime, true},   {S::paused, P::lockstep, false},
    {S::finished, P::lockstep, false}, {S::fault, P::lockstep, false},
};

struct Move {
  Where from;
  V verb;
  S to;
  P pacing_after;
};

// The protocol, move by move.
std::vector<Move> expected_moves() {
  std::vector<Move> m;
  const Where idle{S::idle, P::lockstep, false}, armed{S::armed, P::lockstep, false},
      armed_rt{S::armed, P::lockstep, true}, run{S::running, P::lockstep, false},
      run_rt{S::running, P::realtime, true}, open{S::running, P::open_loop, false},
      hold{S::holding, P::lockstep, false}, hold_rt{S::holding, P::realtime, true},
      paused{S::paused, P::lockstep, false}, fin{S::finished, P::lockstep, false},
      fault{S::fault, P::lockstep, false};
  // RESET arms from anywhere; STOP goes idle from anywhere.
  for (const Where& w : kPlaces) {
    m.push_back({w, V::reset, S::armed, w.realtime ? P::realtime : P::lockstep});
    m.push_back({w, V::stop, S::idle, w.pacing});
  }
  // armed: the clock starts (lockstep or real time by the node's option), or open loop.
  m.push_back({armed, V::start, S::running, P::lockstep});
  (void)armed_rt;
  m.push_back({armed, V::open_loop, S::running, P::open_loop});
  m.push_back({armed, V::pause, S::armed, P::lockstep});
  m.push_back({armed, V::resume, S::armed, P::lockstep});
  m.push_back({armed, V::set_constraints, S::armed, P::lockstep});
  // running, lockstep.
  m.push_back({run, V::pause, S::running, P::lockstep});
  m.push_back({run, V::resume, S::running, P::lockstep});
  m.push_back({run, V::open_loop, S::running, P::open_loop});
  m.push_back({run, V::set_constraints, S::running, P::lockstep});
  m.push_back({run, V::stop_at, S::running, P::lockstep});
  m.push_back({run, V::reach_pause, S::paused, P::lockstep});
  m.push_back({run, V::lose_writer, S::holding, P::lockstep});
  m.push_back({run, V::regain_writer, S::running, P::lockstep});
  m.push_back({run, V::finish, S::finished, P::lockstep});
  m.push_back({run, V::fail, S::fault, P::lockstep});
  // running, real time: no pause at a sample.
  m.push_back({run_rt, V::resume, S::running, P::realtime});
  m.push_back({run_rt, V::open_loop, S::running, P::open_loop});
  m.push_back({run_rt, V::set_constraints, S::running, P::realtime});
  m.push_back({run_rt, V::stop_at, S::running, P::realtime});
  m.push_back({run_rt, V::lose_writer, S::holding, P::realtime});
  m.push_back({run_rt, V::regain_writer, S::running, P::realtime});
  m.push_back({run_rt, V::finish, S::finished, P::realtime});
  m.push_back({run_rt, V::fail, S::fault, P::realtime});
  // running, open loop: RESUME closes the loop; no writer is watched, no pause.
  m.push_back({open, V::resume, S::running, P::lockstep});
  m.push_back({open, V::open_loop, S::running, P::open_loop});
  m.push_back({open, V::set_constraints, S::running, P::open_loop});
  m.push_back({open, V::stop_at, S::running, P::open_loop});
  m.push_back({open, V::finish, S::finished, P::open_loop});
  m.push_back({open, V::fail, S::fault, P::open_loop});
  // holding (lockstep and real time).
  for (const Where& h : {hold, hold_rt}) {
    m.push_back({h, V::resume, S::holding, h.pacing});
    m.push_back({h, V::open_loop, S::running, P::open_loop});
    m.push_back({h, V::set_constraints, S::holding, h.pacing});
    m.push_back({h, V::stop_at, S::holding, h.pacing});
    m.push_back({h, V::lose_writer, S::holding, h.pacing});
    m.push_back({h, V::regain_writer, S::running, h.pacing});
    m.push_back({h, V::finish, S::finished, h.pacing});
    m.push_back({h, V::fail, S::fault, h.pacing});
  }
  m.push_back({hold, V::pause, S::holding, P::lockstep});
  m.push_back({hold, V::reach_pause, S::paused, P::lockstep});
  // paused.
  m.push_back({paused, V::pause, S::paused, P::lockstep});
  m.push_back({paused, V::resume, S::running, P::lockstep});
  m.push_back({paused, V::set_constraints, S::paused, P::lockstep});
  m.push_back({paused, V::stop_at, S::paused, P::lockstep});
  m.push_back({paused, V::finish, S::finished, P::lockstep});
  m.push_back({paused, V::fail, S::fault, P::lockstep});
  // finished: only RESET, STOP, and the harmless ones.
  m.push_back({fin, V::resume, S::finished, P::lockstep});
  m.push_back({fin, V::set_constraints, S::finished, P::lockstep});
  m.push_back({fin, V::stop_at, S::finished, P::lockstep});
  (void)idle;
  (void)fault;
  return m;
}

constexpr V kAllVerbs[] = {V::reset,       V::start,           V::pause,         V::resume,
                           V::open_loop,   V::set_constraints, V::stop,          V::stop_at,
                           V::reach_pause, V::lose_writer,     V::regain_writer, V::finish,
                           V::fail};

bool same(const Where& a, const Where& b) {
  return a.state == b.state && a.pacing == b.pacing && a.realtime == b.realtime;
}

}  // namespace

TEST(PlantLifecycle, EveryLegalMoveOfTheProtocolIsTaken) {
  for (const Move& mv : expected_moves()) {
    PlantLifecycle m = reach(mv.from);
    ASSERT_EQ(m.state(), mv.from.state);
    const auto r = m.apply(mv.verb);
    EXPECT_FALSE(r.has_value()) << to_string(mv.from.state) << " (" << to_string(mv.from.pacing)
                                << ") + " << to_string(mv.verb) << ": " << r->message();
    EXPECT_EQ(m.state(), mv.to) << to_string(mv.from.state) << " + " << to_string(mv.verb);
    EXPECT_EQ(m.pacing(), mv.pacing_after)
        << to_string(mv.from.state) << " + " << to_string(mv.verb);
  }
}

TEST(PlantLifecycle, EveryOtherMoveIsRefusedNamingStateAndVerbAndChangesNothing) {
  const auto legal = expected_moves();
  int refused = 0;
  for (const Where& w : kPlaces) {
    for (const V v : kAllVerbs) {
      bool is_legal = false;
      for (const Move& mv : legal)
        if (same(mv.from, w) && mv.verb == v) is_legal = true;
      if (is_legal) continue;
      PlantLifecycle m = reach(w);
      const auto r = m.apply(v);
      ASSERT_TRUE(r.has_value()) << to_string(w.state) << " (" << to_string(w.pacing) << ") took "
                                 << to_string(v) << " to " << to_string(m.state());
      ++refused;
      EXPECT_EQ(m.state(), w.state);
      EXPECT_EQ(m.pacing(), w.pacing);
      const std::string text = r->message();
      EXPECT_NE(text.find(to_string(v)), std::string::npos) << text;
      EXPECT_NE(text.find(std::string("in state ") + to_string(w.state)), std::string::npos)
          << text;
    }
  }
  EXPECT_GT(refused, 40);  // the protocol refuses most (state, verb) pairs
}

TEST(PlantLifecycle, TheRefusalsSayWhatToDo) {
  PlantLifecycle m;
  EXPECT_EQ(m.apply(V::start)->message(),
            "START refused in state idle: the plant is not armed (RESET first)");
  ASSERT_FALSE(m.apply(V::reset));
  ASSERT_FALSE(m.apply(V::start));
  EXPECT_EQ(m.apply(V::start)->message(),
            "START refused in state running: the clock is already running");
  ASSERT_FALSE(m.apply(V::finish));
  EXPECT_EQ(m.apply(V::open_loop)->message(),
            "OPEN_LOOP refused in state finished: the arm is over (RESET first)");
  PlantLifecycle rt(true);
  ASSERT_FALSE(rt.apply(V::reset));
  ASSERT_FALSE(rt.apply(V::start));
  EXPECT_EQ(rt.pacing(), P::realtime);
  EXPECT_EQ(rt.apply(V::pause)->message(),
            "PAUSE refused in state running: only a lockstep plant pauses at a sample");
  ASSERT_FALSE(m.apply(V::reset));
  ASSERT_FALSE(m.apply(V::start));
  ASSERT_FALSE(m.apply(V::fail));
  EXPECT_EQ(m.apply(V::resume)->message(),
            "RESUME refused in state fault: the integration failed (RESET to go on)");
}

TEST(PlantLifecycle, TheWordsAreTheProtocolsAndTheTableHasNoDuplicateRow) {
  const char* words[] = {"idle", "armed", "running", "holding", "paused", "finished", "fault"};
  for (int i = 0; i < cdlab::plant::kPlantStates; ++i)
    EXPECT_STREQ(to_string(static_cast<S>(i)), words[i]);
  std::set<std::tuple<int, int, int>> rows;
  for (const auto& t : PlantLifecycle::transitions())
    EXPECT_TRUE(rows.insert({int(t.from), int(t.verb), int(t.when)}).second)
        << to_string(t.from) << " + " << to_string(t.verb) << " twice";
}

TEST(PlantLifecycle, HelpersFollowTheState) {
  PlantLifecycle m;
  EXPECT_FALSE(m.clock_runs());
  ASSERT_FALSE(m.apply(V::reset));
  ASSERT_FALSE(m.apply(V::start));
  EXPECT_TRUE(m.lockstep());
  EXPECT_FALSE(m.paced());
  ASSERT_FALSE(m.apply(V::reach_pause));
  EXPECT_TRUE(m.clock_runs());
  EXPECT_FALSE(m.lockstep());  // paused: no lockstep bookkeeping of a published Profile
  ASSERT_FALSE(m.apply(V::resume));
  ASSERT_FALSE(m.apply(V::open_loop));
  EXPECT_TRUE(m.paced());
  EXPECT_FALSE(m.lockstep());
  ASSERT_FALSE(m.apply(V::finish));
  EXPECT_FALSE(m.clock_runs());
  EXPECT_FALSE(m.paced());
}
