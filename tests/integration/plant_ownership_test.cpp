// EXCLUSIVE ownership on ActuatorCommand: while the strength-20 writer is alive, the commands of
// a strength-10 writer never reach the plant, even when they arrive first for the sample the
// plant waits for. Once the strong writer gives up the instance the weak one takes over, which
// shows the weak writer's commands did reach the plant's reader all along.

#include <thread>

#include "cdlab/config/scenario.hpp"
#include "plant_harness.hpp"

using namespace plant_test;

TEST(PlantNode, CommandsOfAWriterWithoutOwnershipAreNeverApplied) {
  PlantHarness h;
  cdlab::dds::Writer<cdlab_msg_ActuatorCommand> weak(h.participant(), 10);
  ASSERT_TRUE(weak.wait_for_readers(1, 20s));

  const auto ready = h.reset("ownership", 3, {"svd", "CS-1", true, false});
  ASSERT_TRUE(ready.has_value());
  ASSERT_EQ(ready->kind, cdlab_msg_STATUS_READY) << ready->detail;
  ASSERT_EQ(h.start()->kind, cdlab_msg_STATUS_READY);

  const int n = 5;
  auto strong_u = [n](unsigned long long k) {
    Eigen::VectorXd u(n);
    for (int i = 0; i < n; ++i) u(i) = 0.05 * static_cast<double>((static_cast<int>(k) + i) % 7);
    return u;
  };
  const Eigen::VectorXd weak_u = Eigen::VectorXd::Constant(n, -0.9);

  const unsigned long long samples = 30;
  for (unsigned long long k = 0; k < samples; ++k) {
    ASSERT_TRUE(h.profile(k).has_value()) << "no Profile " << k;
    if (k == 0) {
      // The strong writer claims the instance first (the first writer of an instance owns it
      // until a stronger one writes). Its command must have reached the plant before the weak
      // one is written: until the plant has discovered the strong writer, its samples wait.
      h.command(k, strong_u(k), "strong");
      const auto a = h.next_applied();
      ASSERT_TRUE(a.has_value()) << "no AppliedInput " << k;
      EXPECT_EQ(a->k, k);
      EXPECT_EQ(a->controller_id, "strong") << k;
      EXPECT_TRUE(bits_equal(a->u, strong_u(k))) << k;
      // Were this one accepted, the plant (now at 1) would refuse it as stale.
      h.command(k, weak_u, "weak", &weak);
      continue;
    }
    // The weak command for k arrives first: were it accepted, it would be applied.
    h.command(k, weak_u, "weak", &weak);
    std::this_thread::sleep_for(2ms);
    h.command(k, strong_u(k), "strong");
    const auto a = h.next_applied();
    ASSERT_TRUE(a.has_value()) << "no AppliedInput " << k;
    EXPECT_EQ(a->k, k);
    EXPECT_EQ(a->controller_id, "strong") << k;
    EXPECT_TRUE(bits_equal(a->u, strong_u(k))) << k;
  }
  // Nothing of the weak writer got in: no stale/future faults naming it either.
  EXPECT_TRUE(h.data_faults().empty()) << h.data_faults().front().detail;

  // The strong writer gives up the instance (as a controller does on a swap): the weak one
  // owns the commands from now on.
  ASSERT_TRUE(h.profile(samples).has_value());
  {
    cdlab::dds::Sample<cdlab_msg_ActuatorCommand> key;
    cdlab::dds::assign_string(key->run_id, "ownership");
    h.commands().unregister(*key);
  }
  std::this_thread::sleep_for(50ms);
  h.command(samples, weak_u, "weak", &weak);
  const auto a = h.next_applied();
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->k, samples);
  EXPECT_EQ(a->controller_id, "weak");
  EXPECT_TRUE(bits_equal(a->u, weak_u));
}
