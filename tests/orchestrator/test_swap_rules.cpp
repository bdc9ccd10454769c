// run::SwapRules (docs/PROTOCOL.md "Swaps", "Pause and resume"): the swap coordinator's
// decisions on an operator's request before any Control is sent, with the arms' state passed
// in. The cases pin the rules a wrong version breaks: a sample above 2^63 taken as negative, a
// pending swap landing at sample 0, a finished arm taking swaps, a passed sample accepted.

#include "cdlab/run/swap_rules.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>

namespace {

using cdlab::run::ArmProgress;
using cdlab::run::OperatorRequest;
using cdlab::run::RequestVerb;
using cdlab::run::SwapDecision;
using cdlab::run::SwapRules;
using Action = SwapDecision::Action;

constexpr long long kLead = 20;

/// paper-5x5: instances svd, qpf, loopshaping; arms svd, qpf-cs1, qpf-cs2, loopshaping, ...;
/// 600 s at 0.1 s: 6000 samples an arm.
cdlab::config::Scenario scenario() {
  return cdlab::config::load_scenario(CDLAB_SOURCE_DIR "/scenarios/paper-5x5.toml");
}

OperatorRequest swap(std::string to, std::string arm = "", unsigned long long at = 0) {
  return {1, RequestVerb::swap, std::move(to), std::move(arm), at};
}

/// Arm `index` running, its plant at sample `last_k`.
ArmProgress running(int index, long long last_k = 100) {
  return {.current = index,
          .finished = index,
          .running = true,
          .paused = false,
          .pause_k = 0,
          .last_k = last_k,
          .complete = false,
          .joined = last_k};
}

bool mentions(const SwapDecision& d, const std::string& text) {
  return d.why.find(text) != std::string::npos;
}

}  // namespace

TEST(SwapRules, UnknownInstancesArmsAndStandbyArmsAreRefusedByName) {
  auto s = scenario();
  s.run.arms[2].standby = "qpf-standby";
  const SwapRules rules(s, kLead);
  auto d = rules.decide(swap("mpc"), running(0));
  EXPECT_EQ(d.action, Action::refuse);
  EXPECT_TRUE(mentions(d, "no controller instance \"mpc\"")) << d.why;
  EXPECT_TRUE(mentions(d, "loopshaping, qpf, svd")) << d.why;
  d = rules.decide(swap("qpf", "nope"), running(0));
  EXPECT_EQ(d.action, Action::refuse);
  EXPECT_TRUE(mentions(d, "no arm \"nope\"")) << d.why;
  d = rules.decide(swap("svd", "qpf-cs2"), running(0));
  EXPECT_EQ(d.action, Action::refuse);
  EXPECT_TRUE(mentions(d, "hot standby qpf-standby")) << d.why;
  d = rules.decide(swap("qpf"), ArmProgress{});  // nothing begun, no arm named
  EXPECT_EQ(d.action, Action::refuse);
  EXPECT_TRUE(mentions(d, "no arm is running now; name one")) << d.why;
}

TEST(SwapRules, ASampleOutsideTheArmIsRefusedEvenAbove2To63) {
  const auto s = scenario();
  const SwapRules rules(s, kLead);
  EXPECT_EQ(rules.arm_samples(), 6000);
  auto d = rules.decide(swap("qpf", "", 6000), running(0));
  EXPECT_EQ(d.action, Action::refuse);
  EXPECT_TRUE(mentions(d, "outside arm svd (samples 0..5999")) << d.why;
  d = rules.decide(swap("qpf", "", 5999), running(0));
  EXPECT_EQ(d.action, Action::live);
  d = rules.decide(swap("qpf", "qpf-cs1", std::numeric_limits<unsigned long long>::max()),
                   running(0));
  EXPECT_EQ(d.action, Action::refuse);  // a signed compare would let it through as -1
}

TEST(SwapRules, FinishedArmsAreOverAndLaterArmsGetPendingSwaps) {
  const auto s = scenario();
  const SwapRules rules(s, kLead);
  auto d = rules.decide(swap("qpf", "svd"), running(1));
  EXPECT_EQ(d.action, Action::refuse);
  EXPECT_EQ(d.why, "arm svd is over (running: qpf-cs1)");
  // A later arm: pending, at the request's sample or swap_lead into the arm (never 0).
  d = rules.decide(swap("svd", "loopshaping", 300), running(1));
  EXPECT_EQ(d.action, Action::pending);
  EXPECT_EQ(d.arm, "loopshaping");
  EXPECT_EQ(d.k, 300);
  d = rules.decide(swap("svd", "loopshaping"), running(1));
  EXPECT_EQ(d.action, Action::pending);
  EXPECT_EQ(d.k, kLead);
  // The arm begun but its plant not started yet: pending too.
  ArmProgress before = running(1);
  before.running = false;
  d = rules.decide(swap("svd"), before);
  EXPECT_EQ(d.action, Action::pending);
  EXPECT_EQ(d.arm, "qpf-cs1");
  // The running arm: live; over for the metrics: refused.
  EXPECT_EQ(rules.decide(swap("svd"), running(1)).action, Action::live);
  ArmProgress settled = running(1, 900);
  settled.complete = true;
  d = rules.decide(swap("svd"), settled);
  EXPECT_EQ(d.action, Action::refuse);
  EXPECT_EQ(d.why, "arm qpf-cs1 is over (it ended after sample 899)");
}

TEST(SwapRules, PauseAndResumeActOnTheRunningArmOnly) {
  const auto s = scenario();
  const SwapRules rules(s, kLead);
  OperatorRequest pause{2, RequestVerb::pause, "", "", 0};
  OperatorRequest resume{3, RequestVerb::resume, "", "", 0};
  EXPECT_EQ(rules.decide(pause, ArmProgress{}).action, Action::refuse);
  EXPECT_EQ(rules.decide(pause, running(0)).action, Action::live);
  pause.arm = "qpf-cs1";
  auto d = rules.decide(pause, running(0));
  EXPECT_EQ(d.why, "a pause applies to the running arm, svd, not qpf-cs1");
  pause.arm.clear();
  pause.at_sample = 100;  // the plant is at 100: passed
  d = rules.decide(pause, running(0, 100));
  EXPECT_EQ(d.action, Action::refuse);
  EXPECT_TRUE(mentions(d, "has passed (the plant is at sample 100)")) << d.why;
  pause.at_sample = 101;
  EXPECT_EQ(rules.decide(pause, running(0, 100)).action, Action::live);
  ArmProgress paused = running(0, 100);
  paused.paused = true;
  paused.pause_k = 120;
  d = rules.decide(pause, paused);
  EXPECT_EQ(d.why, "arm svd is paused already (before sample 120)");
  EXPECT_EQ(rules.decide(resume, paused).action, Action::live);
  d = rules.decide(resume, running(0));
  EXPECT_EQ(d.why, "arm svd is not paused");
}

TEST(SwapRules, CandidatesAreTheRequestsSampleOrTheLeadDoublingAheadOfThePlant) {
  const auto s = scenario();
  const SwapRules rules(s, kLead);
  EXPECT_EQ(rules.candidate(77, 3, 500), 77);
  EXPECT_EQ(rules.candidate(0, 0, 500), 520);
  EXPECT_EQ(rules.candidate(0, 1, 500), 540);
  EXPECT_EQ(rules.candidate(0, 2, 500), 580);
  EXPECT_EQ(rules.candidate(0, 0, -1), kLead);  // no Profile yet: from sample 0
  EXPECT_THROW(SwapRules(s, 0), std::invalid_argument);
}
