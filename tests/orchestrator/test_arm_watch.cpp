// run::ArmWatch (docs/PROTOCOL.md "Lockstep"): when a running arm fails for want of progress,
// with the time passed in. The cases pin the boundaries (strictly longer than the timeout), the
// order (no progress first) and that silence needs an unanswered, re-published Profile.

#include "cdlab/run/arm_watch.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace {

using cdlab::run::ArmWatch;
using Verdict = ArmWatch::Verdict;
using std::chrono::milliseconds;

const ArmWatch::Clock::time_point t0{std::chrono::seconds(100)};

}  // namespace

TEST(ArmWatch, NoProgressIsStrictlyLongerThanTheProgressTimeout) {
  const ArmWatch w(milliseconds(3000), milliseconds(1000));
  EXPECT_EQ(w.judge(t0 + milliseconds(3000), t0, t0 + milliseconds(3000), 0), Verdict::running);
  EXPECT_EQ(w.judge(t0 + milliseconds(3001), t0, t0 + milliseconds(3001), 0), Verdict::no_progress);
}

TEST(ArmWatch, SilenceNeedsARepublishedProfileAndNoNewAppliedInput) {
  const ArmWatch w(milliseconds(3000), milliseconds(1000));
  const auto now = t0 + milliseconds(2000);
  // No new AppliedInput for 2 s, but nothing re-published: a slow loop, not a silent one.
  EXPECT_EQ(w.judge(now, now, t0, 0), Verdict::running);
  EXPECT_EQ(w.judge(now, now, t0, 1), Verdict::silent);
  EXPECT_EQ(w.judge(now, now, now - milliseconds(1000), 3), Verdict::running);  // not longer
  EXPECT_EQ(w.judge(now, now, now - milliseconds(1001), 3), Verdict::silent);
}

TEST(ArmWatch, NoProgressIsJudgedBeforeSilence) {
  const ArmWatch w(milliseconds(3000), milliseconds(1000));
  EXPECT_EQ(w.judge(t0 + milliseconds(5000), t0, t0, 4), Verdict::no_progress);
}

TEST(ArmWatch, TimeoutsMustBePositive) {
  EXPECT_THROW(ArmWatch(milliseconds(0), milliseconds(1)), std::invalid_argument);
  EXPECT_THROW(ArmWatch(milliseconds(1), milliseconds(-5)), std::invalid_argument);
}
