// A RESET the plant refuses changes nothing (docs/PROTOCOL.md "Control handling"): a plant in
// a run that gets a RESET it cannot use (another participant's, with a malformed scenario or
// an unknown constraint set) answers FAULT to that RESET, under the RESET's own run id, and
// stays in its run and state: its heartbeats keep the run id and "running", the run's
// Controls are still answered, the command guard keeps the run's activations, and the loop
// goes on sample by sample.

#include "plant_harness.hpp"

using namespace plant_test;
using cdlab::test::contains;

namespace {

const cdlab::plant::ArmSetup kArm{"svd", "CS-1", true, true};

/// A RESET of run `run` from someone else, with `scenario` as its text.
unsigned long long stranger_reset(PlantHarness& h, const std::string& run,
                                  const std::string& scenario, const std::string& cs = "CS-1") {
  return h.send(cdlab_msg_CONTROL_RESET, "*", run, [&](cdlab_msg_Control& c) {
    cdlab::dds::assign_string(c.scenario_toml, scenario);
    c.seed = 99;
    cdlab::dds::assign_string(c.arm, "svd");
    cdlab::dds::assign_string(c.constraint_set, cs);
  });
}

}  // namespace

TEST(PlantRefusedReset, ARefusedResetLeavesThePlantInItsRun) {
  PlantHarness h;
  ASSERT_EQ(h.reset("in-run", 5, kArm)->kind, cdlab_msg_STATUS_READY);
  // The run says who steers: the harness's commands come as "tester".
  // (Addressed to "tester", which does not exist: nobody answers; the plant reads it.)
  h.send(cdlab_msg_CONTROL_ACTIVATE, "tester", "in-run");
  ASSERT_EQ(h.start()->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.closed_loop(0, 5).size(), 5u);

  const struct {
    const char* what;
    std::string scenario, cs;
  } bad[] = {
      {"not TOML", "this is [ not toml", "CS-1"},
      {"unknown constraint set", paper_5x5_text(), "CS-nope"},
  };
  unsigned long long k = 5;
  for (const auto& b : bad) {
    SCOPED_TRACE(b.what);
    const std::size_t mark = h.status_count();
    const auto seq = stranger_reset(h, std::string("stranger-") + b.what, b.scenario, b.cs);
    const auto refusal = h.answer(seq);
    ASSERT_TRUE(refusal.has_value()) << "no answer to the stranger's RESET";
    EXPECT_EQ(refusal->kind, cdlab_msg_STATUS_FAULT) << refusal->detail;
    EXPECT_EQ(refusal->run_id, std::string("stranger-") + b.what);
    EXPECT_TRUE(contains(refusal->detail, "RESET")) << refusal->detail;
    // Heartbeats: still our run, still running.
    const auto beat = h.wait_status(
        [](const StatusRecord& s) { return s.kind == cdlab_msg_STATUS_HEARTBEAT; }, 2s, mark);
    ASSERT_TRUE(beat.has_value());
    EXPECT_EQ(beat->run_id, "in-run");
    EXPECT_TRUE(beat->state == "running" || beat->state == "holding") << beat->state;
    // The run's Controls are answered as before (another run's would be refused).
    const auto sc = h.set_constraints("CS-1");
    ASSERT_TRUE(sc.has_value());
    EXPECT_EQ(sc->kind, cdlab_msg_STATUS_READY) << sc->detail;
    EXPECT_EQ(sc->run_id, "in-run");
    // The loop goes on where it was, and the guard still takes "tester" (nothing refused).
    ASSERT_EQ(h.closed_loop(k, k + 5).size(), 5u);
    k += 5;
  }
  // The guard kept the run's timeline: a source the run did not activate is still refused
  // (a guard emptied by the stranger's RESET would take anyone).
  const auto p = h.profile(k);
  ASSERT_TRUE(p.has_value());
  h.command(k, -0.5 * p->y, "intruder");
  const auto a = h.next_applied();
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->k, k);
  EXPECT_NE(a->flags & cdlab_msg_APPLIED_REJECTED, 0u) << "the intruder's command was applied";
  EXPECT_TRUE(contains(a->reason, "intruder")) << a->reason;
  ASSERT_EQ(h.closed_loop(k + 1, k + 3).size(), 2u);
  EXPECT_TRUE(h.data_faults().empty()) << h.data_faults().front().detail;
  // A RESET the plant accepts still takes it to the new run.
  ASSERT_EQ(h.reset("next-run", 5, kArm)->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.start()->kind, cdlab_msg_STATUS_READY);
  const auto p0 = h.profile(0);
  ASSERT_TRUE(p0.has_value());
}
