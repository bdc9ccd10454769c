// Lockstep determinism: two runs (two RESETs) with the same seed publish bit-identical Profile
// streams over 100 samples of closed loop with measurement noise on; a different seed differs.

#include "plant_harness.hpp"

using namespace plant_test;

namespace {

// Runs `samples` closed-loop samples (u = -0.5 y) and returns every Profile 0..samples.
std::vector<ProfileRecord> closed_loop_run(PlantHarness& h, const std::string& run_id,
                                           std::uint64_t seed, unsigned long long samples) {
  std::vector<ProfileRecord> out;
  const auto ready = h.reset(run_id, seed, {"svd", "CS-1", true, true});
  EXPECT_TRUE(ready.has_value() && ready->kind == cdlab_msg_STATUS_READY);
  const auto started = h.start();
  EXPECT_TRUE(started.has_value() && started->kind == cdlab_msg_STATUS_READY);
  for (unsigned long long k = 0; k <= samples; ++k) {
    auto p = h.profile(k);
    if (!p) {
      ADD_FAILURE() << "no Profile " << k << " in run " << run_id;
      return out;
    }
    if (k < samples) h.command(k, -0.5 * p->y);
    out.push_back(std::move(*p));
  }
  return out;
}

}  // namespace

TEST(PlantNode, SameSeedGivesBitIdenticalProfilesDifferentSeedDiffers) {
  PlantHarness h;
  const unsigned long long samples = 100;
  const auto a = closed_loop_run(h, "det-a", 7, samples);
  const auto b = closed_loop_run(h, "det-b", 7, samples);
  const auto c = closed_loop_run(h, "det-c", 8, samples);
  ASSERT_EQ(a.size(), samples + 1);
  ASSERT_EQ(b.size(), samples + 1);
  ASSERT_EQ(c.size(), samples + 1);
  int differing = 0;
  for (std::size_t k = 0; k <= samples; ++k) {
    EXPECT_EQ(a[k].k, k);
    EXPECT_TRUE(bits_equal(a[k].y, b[k].y)) << "y differs at " << k;
    EXPECT_TRUE(bits_equal(a[k].y_clean, b[k].y_clean)) << "y_clean differs at " << k;
    EXPECT_TRUE(bits_equal(a[k].u_applied, b[k].u_applied)) << "u_applied differs at " << k;
    EXPECT_EQ(a[k].limited, b[k].limited) << k;
    differing += bits_equal(a[k].y, c[k].y) ? 0 : 1;
  }
  // Seed 8 draws another disturbance and other noise: every sample differs.
  EXPECT_EQ(differing, static_cast<int>(samples + 1));
  // And the noise really is on: consecutive samples of y - y_clean differ.
  EXPECT_FALSE(bits_equal(a[1].y - a[1].y_clean, a[2].y - a[2].y_clean));
  EXPECT_GT((a[0].y - a[0].y_clean).norm(), 0.0);
}
