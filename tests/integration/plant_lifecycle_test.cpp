// cdlab-plant's lifecycle verbs (docs/PROTOCOL.md "Verbs", "Control handling"): START with
// until_sample ends the arm by itself ("finished"), STOP returns the plant to idle (STOP with
// at_sample ends a running arm "finished"), PAUSE /
// RESUME hold the lockstep before a sample, a duplicated Control is answered twice but
// executed once, an exception in a handler is a FAULT while the node stays up, and Controls of
// another run or verbs the plant does not implement are refused or ignored as the target says.

#include <thread>

#include "plant_harness.hpp"

using namespace plant_test;
using cdlab::test::contains;

namespace {

const cdlab::plant::ArmSetup kArm{"svd", "CS-1", true, true};

}  // namespace

// (a) START until_sample = 50: Profiles 0..49 and AppliedInputs 0..49, each exactly once, then
// state "finished" and nothing more (no repeat, no sample 50) for 1 s.
TEST(PlantLifecycle, StartUntilSampleFiftyPublishesExactlyFiftySamplesThenFinishes) {
  PlantHarness h;
  const auto ready = h.reset("until", 2, kArm);
  ASSERT_TRUE(ready.has_value());
  ASSERT_EQ(ready->kind, cdlab_msg_STATUS_READY) << ready->detail;
  const auto started = h.start(50);
  ASSERT_TRUE(started.has_value());
  ASSERT_EQ(started->kind, cdlab_msg_STATUS_READY) << started->detail;
  EXPECT_TRUE(contains(started->detail, "until sample 50")) << started->detail;

  const std::size_t before = h.status_count();
  for (unsigned long long k = 0; k < 50; ++k) {
    const auto p = h.next_profile();
    ASSERT_TRUE(p.has_value()) << "no Profile " << k;
    ASSERT_EQ(p->k, k) << "Profiles out of order";
    EXPECT_FALSE(p->repeat) << k;
    h.command(k, -0.5 * p->y);
    const auto a = h.next_applied();
    ASSERT_TRUE(a.has_value()) << "no AppliedInput " << k;
    ASSERT_EQ(a->k, k);
    EXPECT_EQ(a->controller_id, "tester");
  }
  const auto finished = h.wait_status(
      [](const StatusRecord& s) {
        return s.kind == cdlab_msg_STATUS_HEARTBEAT && s.state == "finished";
      },
      3s, before);
  ASSERT_TRUE(finished.has_value()) << "no finished Status";
  EXPECT_TRUE(contains(finished->detail, "after sample 49")) << finished->detail;
  EXPECT_TRUE(h.stays_quiet(1s)) << "the plant went on after until_sample";

  // A command now is dropped: nothing is applied and nothing is refused.
  h.command(50, Eigen::VectorXd::Constant(5, 0.1));
  EXPECT_TRUE(h.stays_quiet(300ms));
  EXPECT_TRUE(h.data_faults().empty()) << h.data_faults().front().detail;
  // Heartbeats keep saying so.
  const std::size_t later = h.status_count();
  EXPECT_TRUE(h.wait_status(
                   [](const StatusRecord& s) {
                     return s.kind == cdlab_msg_STATUS_HEARTBEAT && s.state == "finished";
                   },
                   2s, later)
                  .has_value());
  // The arm is over: START again is refused; a RESET arms the next one from sample 0.
  const auto again = h.start();
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->kind, cdlab_msg_STATUS_FAULT) << again->detail;
  ASSERT_EQ(h.reset("until-2", 2, kArm)->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.start(3)->kind, cdlab_msg_STATUS_READY);
  EXPECT_EQ(h.closed_loop(0, 3).size(), 3u);
  EXPECT_TRUE(h.stays_quiet(500ms));
  EXPECT_EQ(h.repeats(), 0);
}

// (b) STOP: back to idle, no more Profiles (not even repeats), commands dropped, START
// refused until the next RESET.
TEST(PlantLifecycle, StopReturnsThePlantToIdle) {
  PlantHarness h;
  ASSERT_EQ(h.reset("stop", 4, kArm)->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.start()->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.closed_loop(0, 10).size(), 10u);
  ASSERT_TRUE(h.profile(10).has_value());
  const auto stop = h.control(cdlab_msg_CONTROL_STOP);
  ASSERT_TRUE(stop.has_value());
  ASSERT_EQ(stop->kind, cdlab_msg_STATUS_READY) << stop->detail;
  EXPECT_EQ(stop->state, "idle");
  EXPECT_TRUE(contains(stop->detail, "stopped at sample 10")) << stop->detail;
  // Lockstep would re-publish Profile 10 every 200 ms; an idle plant publishes nothing.
  EXPECT_TRUE(h.stays_quiet(1s));
  h.command(10, Eigen::VectorXd::Constant(5, 0.2));
  EXPECT_TRUE(h.stays_quiet(300ms)) << "a command moved a stopped plant";
  EXPECT_TRUE(h.data_faults().empty());
  const std::size_t before = h.status_count();
  EXPECT_TRUE(h.wait_status(
                   [](const StatusRecord& s) {
                     return s.kind == cdlab_msg_STATUS_HEARTBEAT && s.state == "idle";
                   },
                   2s, before)
                  .has_value());
  const auto start = h.start();
  ASSERT_TRUE(start.has_value());
  EXPECT_EQ(start->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_TRUE(contains(start->detail, "not armed")) << start->detail;
  // STOP of an idle plant is fine too.
  EXPECT_EQ(h.control(cdlab_msg_CONTROL_STOP)->kind, cdlab_msg_STATUS_READY);
  // A RESET arms it again: the next arm starts at sample 0.
  ASSERT_EQ(h.reset("stop-2", 4, kArm)->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.start()->kind, cdlab_msg_STATUS_READY);
  const auto p0 = h.next_profile();
  ASSERT_TRUE(p0.has_value());
  EXPECT_EQ(p0->k, 0u);
}

// (b2) STOP with at_sample E (the orchestrator ends a settled arm, docs/PROTOCOL.md): a plant
// past E - 1 stops where it is and is "finished", not idle; one before it runs on to E - 1 as
// if until_sample were E; a plant whose clock does not run takes it as a plain STOP.
TEST(PlantLifecycle, StopAtSampleEndsTheArmFinished) {
  PlantHarness h;
  const auto stop_at = [&](unsigned long long e) {
    return h.control(cdlab_msg_CONTROL_STOP, "plant",
                     [&](cdlab_msg_Control& c) { c.at_sample = e; });
  };
  // Past the end: Profile 10 is out when STOP at 8 comes.
  ASSERT_EQ(h.reset("stop-at", 4, kArm)->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.start(100)->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.closed_loop(0, 10).size(), 10u);
  ASSERT_TRUE(h.profile(10).has_value());
  const auto ended = stop_at(8);
  ASSERT_TRUE(ended.has_value());
  ASSERT_EQ(ended->kind, cdlab_msg_STATUS_READY) << ended->detail;
  EXPECT_EQ(ended->state, "finished");
  EXPECT_TRUE(contains(ended->detail, "arm ended at sample 8")) << ended->detail;
  EXPECT_TRUE(contains(ended->detail, "at sample 10")) << ended->detail;
  // No repeat of Profile 10, and a command for it moves nothing.
  EXPECT_TRUE(h.stays_quiet(1s));
  h.command(10, Eigen::VectorXd::Constant(5, 0.2));
  EXPECT_TRUE(h.stays_quiet(300ms));
  EXPECT_TRUE(h.data_faults().empty());
  EXPECT_EQ(stop_at(8)->state, "finished");  // again: nothing changes
  // Before the end: at sample 5, STOP at 8 lets samples 5..7 run, then the plant finishes.
  ASSERT_EQ(h.reset("stop-at-2", 4, kArm)->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.start(100)->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.closed_loop(0, 5).size(), 5u);
  const auto later = stop_at(8);
  ASSERT_TRUE(later.has_value());
  ASSERT_EQ(later->kind, cdlab_msg_STATUS_READY) << later->detail;
  EXPECT_TRUE(contains(later->detail, "will finish after sample 7")) << later->detail;
  const std::size_t before = h.status_count();
  ASSERT_EQ(h.closed_loop(5, 8).size(), 3u);
  const auto finished = h.wait_status(
      [](const StatusRecord& s) {
        return s.kind == cdlab_msg_STATUS_HEARTBEAT && s.state == "finished";
      },
      3s, before);
  ASSERT_TRUE(finished.has_value()) << "no finished Status";
  EXPECT_TRUE(contains(finished->detail, "after sample 7")) << finished->detail;
  EXPECT_TRUE(h.stays_quiet(1s)) << "the plant went on past sample 7";
  // Armed, clock not started: a plain STOP.
  ASSERT_EQ(h.reset("stop-at-3", 4, kArm)->kind, cdlab_msg_STATUS_READY);
  EXPECT_EQ(stop_at(8)->state, "idle");
}

// (c) A Control written twice with the same (run, seq) gets the first answer twice and is
// executed once: a second START would be refused ("already running") and would publish the
// Profile again; a second PAUSE pauses no more than once.
TEST(PlantLifecycle, DuplicatedControlIsAnsweredTwiceButExecutedOnce) {
  PlantHarness h;
  ASSERT_EQ(h.reset("dup", 6, kArm)->kind, cdlab_msg_STATUS_READY);
  const auto start_seq = h.send(cdlab_msg_CONTROL_START, "plant", "dup");
  h.send_again();
  const auto starts = h.answers(start_seq, 2, 5s);
  ASSERT_EQ(starts.size(), 2u);
  for (const auto& a : starts) {
    EXPECT_EQ(a.kind, cdlab_msg_STATUS_READY) << a.detail;
    EXPECT_EQ(a.detail, starts.front().detail);
  }
  EXPECT_TRUE(contains(starts.front().detail, "clock started")) << starts.front().detail;
  // One Profile 0, then (after the command for 0) Profile 1: START ran once.
  const auto p0 = h.next_profile();
  ASSERT_TRUE(p0.has_value());
  EXPECT_EQ(p0->k, 0u);
  h.command(0, -0.5 * p0->y);
  const auto p1 = h.next_profile();
  ASSERT_TRUE(p1.has_value());
  EXPECT_EQ(p1->k, 1u) << "Profile 0 was published twice";
  EXPECT_FALSE(p1->repeat);
  ASSERT_TRUE(h.next_applied().has_value());
  // A new START (new seq) is executed, and refused: the clock is running.
  const auto fresh = h.start();
  ASSERT_TRUE(fresh.has_value());
  EXPECT_EQ(fresh->kind, cdlab_msg_STATUS_FAULT) << fresh->detail;

  // PAUSE at 8, twice.
  const std::size_t before = h.status_count();
  const auto pause_seq = h.send(cdlab_msg_CONTROL_PAUSE, "plant", "dup",
                                [](cdlab_msg_Control& c) { c.at_sample = 8; });
  h.send_again();
  const auto pauses = h.answers(pause_seq, 2, 5s);
  ASSERT_EQ(pauses.size(), 2u);
  for (const auto& a : pauses) {
    EXPECT_EQ(a.kind, cdlab_msg_STATUS_READY) << a.detail;
    EXPECT_EQ(a.detail, pauses.front().detail);
  }
  // Sample 1 was published already: the loop goes on up to 7, then holds before 8.
  h.command(1, -0.5 * p1->y);
  ASSERT_TRUE(h.next_applied().has_value());
  ASSERT_EQ(h.closed_loop(2, 8).size(), 6u);
  const auto paused = h.wait_status(
      [](const StatusRecord& s) { return s.state == "paused" && !s.detail.empty(); }, 3s, before);
  ASSERT_TRUE(paused.has_value()) << "no paused Status";
  EXPECT_TRUE(contains(paused->detail, "paused before sample 8")) << paused->detail;
  EXPECT_TRUE(h.stays_quiet(500ms)) << "Profile 8 was published during the pause";
  int pause_reports = 0;
  const auto& log = h.poll_status();
  for (std::size_t i = before; i < log.size(); ++i)
    pause_reports += contains(log[i].detail, "paused before sample") ? 1 : 0;
  EXPECT_EQ(pause_reports, 1);
  // A pause at a sample that has passed is refused.
  const auto late = h.pause(5);
  ASSERT_TRUE(late.has_value());
  EXPECT_EQ(late->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_TRUE(contains(late->detail, "has passed")) << late->detail;
  // RESUME: Profile 8 (not a repeat) and the loop goes on.
  const auto resumed = h.control(cdlab_msg_CONTROL_RESUME);
  ASSERT_TRUE(resumed.has_value());
  ASSERT_EQ(resumed->kind, cdlab_msg_STATUS_READY) << resumed->detail;
  const auto p8 = h.next_profile();
  ASSERT_TRUE(p8.has_value());
  EXPECT_EQ(p8->k, 8u);
  EXPECT_FALSE(p8->repeat);
  h.command(8, -0.5 * p8->y);
  ASSERT_TRUE(h.next_applied().has_value());
  ASSERT_TRUE(h.profile(9).has_value());
  EXPECT_TRUE(h.data_faults().empty()) << h.data_faults().front().detail;
}

// (d) An exception inside a handler (an unknown constraint set, a scenario that is not even
// TOML) is a FAULT "<call>: <reason>" and the plant stays up: the running loop goes on after
// the refused SET_CONSTRAINTS, and a good RESET after the bad one works.
TEST(PlantLifecycle, ExceptionInAHandlerIsAFaultAndThePlantStaysUp) {
  PlantHarness h;
  ASSERT_EQ(h.reset("exc", 8, kArm)->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.start()->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.closed_loop(0, 5).size(), 5u);
  const auto bad_cs = h.set_constraints("CS-9");
  ASSERT_TRUE(bad_cs.has_value());
  EXPECT_EQ(bad_cs->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_EQ(bad_cs->detail.rfind("SET_CONSTRAINTS: ", 0), 0u) << bad_cs->detail;
  EXPECT_TRUE(contains(bad_cs->detail, "CS-9")) << bad_cs->detail;
  // Still running with CS-1: a command of 3 is clipped to 1.
  const auto p5 = h.profile(5);
  ASSERT_TRUE(p5.has_value());
  h.command(5, Eigen::VectorXd::Constant(5, 3.0));
  const auto a5 = h.next_applied();
  ASSERT_TRUE(a5.has_value());
  EXPECT_EQ(a5->k, 5u);
  EXPECT_TRUE(a5->flags & cdlab_msg_APPLIED_MINMAX_CLIPPED);
  EXPECT_TRUE(bits_equal(a5->u, Eigen::VectorXd::Constant(5, 1.0)));
  ASSERT_TRUE(h.profile(6).has_value());
  ASSERT_EQ(h.set_constraints("CS-2")->kind, cdlab_msg_STATUS_READY);

  const auto bad = h.reset("exc-2", 8, kArm, "this is = not [ toml");
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_EQ(bad->detail.rfind("RESET: ", 0), 0u) << bad->detail;
  EXPECT_TRUE(h.process().running());
  // A refused RESET changes nothing (docs/PROTOCOL.md "Control handling"): the arm of run exc
  // goes on where it was.
  h.set_run_id("exc");
  const auto beat =
      h.wait_status([](const StatusRecord& s) { return s.kind == cdlab_msg_STATUS_HEARTBEAT; }, 2s,
                    h.status_count());
  ASSERT_TRUE(beat.has_value());
  EXPECT_EQ(beat->run_id, "exc");
  EXPECT_EQ(h.closed_loop(6, 8).size(), 2u);
  const auto good = h.reset("exc-3", 8, kArm);
  ASSERT_TRUE(good.has_value());
  ASSERT_EQ(good->kind, cdlab_msg_STATUS_READY) << good->detail;
  ASSERT_EQ(h.start()->kind, cdlab_msg_STATUS_READY);
  EXPECT_EQ(h.closed_loop(0, 3).size(), 3u);
}

// Controls of another run are refused when addressed to the plant alone and ignored when
// addressed to "*"; a verb the plant does not implement is refused when addressed to it and
// answered READY "nothing to do" when addressed to "*".
TEST(PlantLifecycle, ControlsOfAnotherRunAndUnsupportedVerbs) {
  PlantHarness h;
  ASSERT_EQ(h.reset("mine", 1, kArm)->kind, cdlab_msg_STATUS_READY);
  const auto other = h.answer(h.send(cdlab_msg_CONTROL_START, "plant", "theirs"));
  ASSERT_TRUE(other.has_value());
  EXPECT_EQ(other->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_TRUE(contains(other->detail, "theirs")) << other->detail;
  EXPECT_TRUE(contains(other->detail, "mine")) << other->detail;
  EXPECT_FALSE(h.answer(h.send(cdlab_msg_CONTROL_START, "*", "theirs"), 500ms).has_value());
  EXPECT_TRUE(h.stays_quiet(300ms)) << "another run's START started the clock";

  const auto unsupported = h.control(cdlab_msg_CONTROL_IDENTIFY, "plant");
  ASSERT_TRUE(unsupported.has_value());
  EXPECT_EQ(unsupported->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_TRUE(contains(unsupported->detail, "not a command of plant")) << unsupported->detail;
  const auto broadcast = h.control(cdlab_msg_CONTROL_IDENTIFY, "*");
  ASSERT_TRUE(broadcast.has_value());
  EXPECT_EQ(broadcast->kind, cdlab_msg_STATUS_READY);
  EXPECT_TRUE(contains(broadcast->detail, "nothing to do")) << broadcast->detail;
  // A Control for another component is not answered by the plant.
  EXPECT_FALSE(h.answer(h.send(cdlab_msg_CONTROL_ACTIVATE, "svd", "mine"), 500ms).has_value());
  // Still armed, for run "mine".
  const auto start = h.start();
  ASSERT_TRUE(start.has_value());
  EXPECT_EQ(start->kind, cdlab_msg_STATUS_READY) << start->detail;
  EXPECT_EQ(start->run_id, "mine");
  EXPECT_EQ(h.closed_loop(0, 2).size(), 2u);
}
