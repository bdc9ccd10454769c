// run::SampleJoin (docs/PROTOCOL.md "Lockstep"): which Profile/AppliedInput pair makes sample k
// of an arm, with the time passed in and no DDS. The cases pin what a wrong rule would get
// wrong: out-of-order halves, repeats counted as samples, a sample past the arm's end joined,
// a sample after the recorder was done joined, a swap reported at the wrong sample.

#include "cdlab/run/sample_join.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace {

using cdlab::run::SampleJoin;
using Fate = SampleJoin::Fate;
using std::chrono::seconds;

const SampleJoin::Clock::time_point t0{seconds(500)};

Eigen::VectorXd v(double x) { return Eigen::VectorXd::Constant(2, x); }

/// Every sample next() hands on now, by k.
std::vector<long long> drain(SampleJoin& j) {
  std::vector<long long> ks;
  while (const auto* s = j.next()) ks.push_back(s->k);
  return ks;
}

}  // namespace

TEST(SampleJoin, HalvesJoinInSampleOrderWhateverOrderTheyArriveIn) {
  SampleJoin j;
  j.begin_arm(10, t0);
  EXPECT_EQ(j.applied(1, v(1), v(1), "svd", t0), Fate::joining);
  EXPECT_EQ(j.profile(1, false, 0.1, v(10), t0), Fate::joining);
  EXPECT_TRUE(drain(j).empty());  // 1 is complete, but 0 is not here yet: a gap holds it
  EXPECT_EQ(j.profile(0, false, 0.0, v(0), t0), Fate::joining);
  EXPECT_TRUE(drain(j).empty());  // half of 0
  j.applied(0, v(2), v(3), "svd", t0);
  const auto* s = j.next();
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->k, 0);
  EXPECT_EQ(s->y_clean(0), 0.0);
  EXPECT_EQ(s->command(0), 2.0);
  EXPECT_EQ(s->applied(0), 3.0);
  EXPECT_EQ(s->controller, "svd");
  s = j.next();
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->k, 1);
  EXPECT_EQ(s->t, 0.1);
  EXPECT_EQ(s->y_clean(0), 10.0);
  EXPECT_EQ(j.next(), nullptr);
  EXPECT_EQ(j.joined(), 2);
  EXPECT_EQ(j.last_k(), 0);  // the last new Profile taken, not the highest
}

TEST(SampleJoin, AHeldInputIsTheSamplesCommand) {
  SampleJoin j;
  j.begin_arm(5, t0);
  j.profile(0, false, 0.0, v(0), t0);
  j.applied(0, Eigen::VectorXd(), v(4), "svd", t0);  // refused: no command, the held input
  const auto* s = j.next();
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->command.size(), 2);
  EXPECT_EQ(s->command(0), 4.0);
}

TEST(SampleJoin, RepeatsAreCountedNotJoinedAndANewAppliedInputResetsThem) {
  SampleJoin j;
  j.begin_arm(5, t0);
  j.profile(0, false, 0.0, v(0), t0);
  EXPECT_EQ(j.profile(0, true, 0.0, v(99), t0 + seconds(1)), Fate::repeat);
  EXPECT_EQ(j.profile(0, true, 0.0, v(99), t0 + seconds(2)), Fate::repeat);
  EXPECT_EQ(j.repeats(), 2);
  EXPECT_EQ(j.last_progress(), t0 + seconds(2));  // a repeat shows the plant is there
  EXPECT_EQ(j.last_applied_progress(), t0);
  j.applied(0, v(1), v(1), "svd", t0 + seconds(3));
  EXPECT_EQ(j.repeats(), 0);
  EXPECT_EQ(j.last_applied_progress(), t0 + seconds(3));
  const auto* s = j.next();
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->y_clean(0), 0.0);  // the repeat's values did not replace the first copy's
  // An AppliedInput of an older sample is no progress and resets nothing.
  j.profile(1, true, 0.1, v(0), t0 + seconds(4));
  j.applied(0, v(1), v(1), "svd", t0 + seconds(5));
  EXPECT_EQ(j.repeats(), 1);
  EXPECT_EQ(j.last_applied_progress(), t0 + seconds(3));
}

TEST(SampleJoin, SamplesPastTheEndAreRecordedOnlyAndWarnedOnce) {
  SampleJoin j;
  j.begin_arm(2, t0);
  EXPECT_EQ(j.profile(2, false, 0.2, v(0), t0), Fate::past_end);
  EXPECT_EQ(j.applied(5, v(0), v(0), "svd", t0), Fate::past_end);
  EXPECT_TRUE(j.warn_past_end());
  EXPECT_FALSE(j.warn_past_end());
  EXPECT_EQ(j.joined(), 0);
  for (long long k = 0; k < 2; ++k) {
    j.profile(k, false, 0.1 * static_cast<double>(k), v(0), t0);
    j.applied(k, v(0), v(0), "svd", t0);
  }
  EXPECT_EQ(drain(j), (std::vector<long long>{0, 1}));
  EXPECT_TRUE(j.complete());
  EXPECT_FALSE(j.ended_early());
  j.begin_arm(2, t0);  // a new arm warns again
  EXPECT_TRUE(j.warn_past_end());
}

TEST(SampleJoin, AfterTheRecorderIsDoneNothingMoreJoins) {
  SampleJoin j;
  j.begin_arm(100, t0);
  for (long long k = 0; k < 3; ++k) {
    j.profile(k, false, 0.0, v(0), t0);
    j.applied(k, v(0), v(0), "svd", t0);
  }
  ASSERT_NE(j.next(), nullptr);
  ASSERT_NE(j.next(), nullptr);
  j.finished();  // settled after sample 1: sample 2, complete already, is dropped
  EXPECT_EQ(j.next(), nullptr);
  EXPECT_TRUE(j.complete());
  EXPECT_TRUE(j.ended_early());
  EXPECT_EQ(j.joined(), 2);
  EXPECT_EQ(j.profile(3, false, 0.3, v(0), t0), Fate::recorded);
  EXPECT_EQ(j.last_k(), 3);  // progress is still followed
  EXPECT_EQ(j.next(), nullptr);
}

TEST(SampleJoin, JoinedSamplesAndThoseOfAPhaseOrAnEndedArmAreRecordedOnly) {
  SampleJoin j;
  j.begin_phase(t0);  // identification
  EXPECT_EQ(j.profile(0, false, 0.0, v(0), t0), Fate::recorded);
  EXPECT_EQ(j.applied(0, v(0), v(0), "identifier", t0), Fate::recorded);
  EXPECT_EQ(j.next(), nullptr);
  EXPECT_FALSE(j.complete());  // a phase is never "complete": it has no samples
  j.begin_arm(5, t0);
  EXPECT_EQ(j.last_k(), -1);
  j.profile(0, false, 0.0, v(0), t0);
  j.applied(0, v(0), v(0), "svd", t0);
  ASSERT_NE(j.next(), nullptr);
  EXPECT_EQ(j.profile(0, false, 0.0, v(0), t0), Fate::recorded);  // joined already
  j.end_arm();
  EXPECT_EQ(j.profile(1, false, 0.1, v(0), t0), Fate::recorded);
  EXPECT_EQ(j.applied(1, v(0), v(0), "svd", t0), Fate::recorded);
  EXPECT_EQ(j.next(), nullptr);
}

TEST(SampleJoin, AnExpectedSwapIsReportedWithItsSampleOnly) {
  SampleJoin j;
  j.begin_arm(10, t0);
  j.expect_swap(2, "svd", "qpf");
  j.expect_swap(4, "qpf", "svd");  // and back
  std::vector<std::string> to;
  for (long long k = 0; k < 6; ++k) {
    j.profile(k, false, 0.0, v(0), t0);
    j.applied(k, v(0), v(0), k >= 2 && k < 4 ? "qpf" : "svd", t0);
    const auto* s = j.next();
    ASSERT_NE(s, nullptr);
    to.push_back(s->swap_to);
  }
  EXPECT_EQ(to, (std::vector<std::string>{"", "", "qpf", "", "svd", ""}));
  j.begin_arm(10, t0);  // a new arm expects none
  j.profile(0, false, 0.0, v(0), t0);
  j.applied(0, v(0), v(0), "svd", t0);
  j.profile(1, false, 0.0, v(0), t0);
  j.applied(1, v(0), v(0), "svd", t0);
  drain(j);
  j.profile(2, false, 0.0, v(0), t0);
  j.applied(2, v(0), v(0), "svd", t0);
  const auto* s = j.next();
  ASSERT_NE(s, nullptr);
  EXPECT_TRUE(s->swap_to.empty());
}
