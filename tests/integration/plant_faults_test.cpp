// cdlab-plant refuses every bad command (NaN, Inf, wrong length, stale and future sample index)
// with the right FAULT detail, and its output is unaffected: the Profile stream of a run with
// bad commands interleaved is bit-identical to an in-process PlantSimulator (built through the
// same plant:: scenario setup as the node) fed only the valid commands.

#include <cmath>
#include <limits>

#include "cdlab/config/scenario.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "plant_harness.hpp"

using namespace plant_test;
namespace pl = cdlab::plant;

TEST(PlantNode, BadCommandsAreRefusedAndTheOutputIsUnaffected) {
  PlantHarness h;
  const std::string text = paper_5x5_text();
  const auto s = cdlab::config::parse_scenario(text, "paper-5x5");
  const std::uint64_t seed = 11;
  const pl::ArmSetup setup{"svd", "CS-1", true, true};

  const auto ready = h.reset("faults", seed, setup, text);
  ASSERT_TRUE(ready.has_value());
  ASSERT_EQ(ready->kind, cdlab_msg_STATUS_READY) << ready->detail;
  const auto started = h.start();
  ASSERT_TRUE(started.has_value());
  ASSERT_EQ(started->kind, cdlab_msg_STATUS_READY) << started->detail;

  pl::PlantSimulator ref(pl::scenario_plant_settings(s, setup.constraint_set));
  pl::reset_for_arm(ref, s, seed, setup);

  const int n = s.plant.n;
  const unsigned long long samples = 40;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  int clipped = 0;
  for (unsigned long long k = 0;; ++k) {
    const auto p = h.profile(k);
    ASSERT_TRUE(p.has_value()) << "no Profile " << k;
    EXPECT_DOUBLE_EQ(p->t, ref.time()) << k;
    EXPECT_TRUE(bits_equal(p->y, ref.measure())) << "y differs at sample " << k;
    EXPECT_TRUE(bits_equal(p->y_clean, ref.noise_free_output())) << "y_clean differs at " << k;
    EXPECT_TRUE(bits_equal(p->u_applied, ref.applied_input())) << "u_applied differs at " << k;
    if (k == samples) break;

    // A feedback law so that a wrong y would also change every later command.
    Eigen::VectorXd u = -0.4 * p->y;
    if (k == 30) u.setConstant(3.0);  // beyond CS-1: clipped to 1, not rejected
    bool valid = true;
    Eigen::VectorXd bad = u;
    switch (k) {
      case 5:
        bad(2) = nan;
        h.command(k, bad);
        valid = false;
        break;
      case 10:
        bad(1) = inf;
        h.command(k, bad);
        valid = false;
        break;
      case 15:
        h.command(k, Eigen::VectorXd::Constant(n - 1, 0.1));
        valid = false;
        break;
      case 20:
        h.command(17, u);  // stale: refused, the plant keeps waiting for 20
        h.command(k, u);
        break;
      case 25:
        h.command(27, u);  // future: refused, the plant keeps waiting for 25
        h.command(k, u);
        break;
      default:
        h.command(k, u);
    }
    if (valid) ref.apply(u);

    const auto a = h.next_applied();
    ASSERT_TRUE(a.has_value()) << "no AppliedInput " << k;
    EXPECT_EQ(a->k, k);
    EXPECT_TRUE(bits_equal(a->u, ref.applied_input())) << "applied input differs at " << k;
    if (valid) {
      const auto& r = ref.last_limit_result();
      unsigned expected = 0;
      if (r.info.minmax_clipped) expected |= cdlab_msg_APPLIED_MINMAX_CLIPPED;
      if (r.info.bending_enforced) expected |= cdlab_msg_APPLIED_BENDING_ENFORCED;
      EXPECT_EQ(a->flags, expected) << k;
      EXPECT_EQ(a->reason, "") << k;
      EXPECT_TRUE(bits_equal(a->command, u)) << "command as received differs at " << k;
      clipped += (a->flags & cdlab_msg_APPLIED_MINMAX_CLIPPED) ? 1 : 0;
    } else {
      EXPECT_EQ(a->flags, cdlab_msg_APPLIED_REJECTED) << k;
      EXPECT_EQ(a->command.size(), 0) << "a rejected command is not reported as applied";
      EXPECT_NE(a->reason.find("rejected command for sample " + std::to_string(k)),
                std::string::npos)
          << a->reason;
    }
    if (k == 30) {
      EXPECT_TRUE(a->flags & cdlab_msg_APPLIED_MINMAX_CLIPPED);
      EXPECT_TRUE(bits_equal(a->u, Eigen::VectorXd::Constant(n, 1.0)));
    }
    ref.advance();
  }
  EXPECT_GE(clipped, 1);
  EXPECT_EQ(h.repeats(), 0) << "the plant re-published a sample in a prompt lockstep run";

  // Exactly the five bad commands were reported, in order, with what was wrong and who sent it.
  const std::vector<std::pair<unsigned long long, std::string>> expected = {
      {5, "rejected command for sample 5 from tester: not_a_number at actuator 2"},
      {10, "rejected command for sample 10 from tester: infinite at actuator 1"},
      {15, "rejected command for sample 15 from tester: wrong_length (4 values for 5 actuators)"},
      {20, "stale command for sample 17 while at 20 from tester"},
      {25, "future command for sample 27 while at 25 from tester"}};
  const auto faults = h.data_faults();
  ASSERT_EQ(faults.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(faults[i].component, "plant");
    EXPECT_EQ(faults[i].run_id, "faults");
    EXPECT_EQ(faults[i].state, "fault");
    EXPECT_EQ(faults[i].k, expected[i].first);
    EXPECT_NE(faults[i].detail.find(expected[i].second), std::string::npos)
        << "got \"" << faults[i].detail << "\", expected it to contain \"" << expected[i].second
        << "\"";
  }

  const auto bye = h.control(cdlab_msg_CONTROL_SHUTDOWN);
  ASSERT_TRUE(bye.has_value());
  EXPECT_EQ(bye->kind, cdlab_msg_STATUS_READY);
  EXPECT_EQ(h.process().wait(10s), std::optional<int>(0));
}
