// cdlab-svd / cdlab-qpf over DDS (docs/PROTOCOL.md): design reports, faults on unusable
// models, and the closed loop against experiment::run_in_process bit for bit (lockstep
// determinism, DESIGN §2). The test plays the orchestrator.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cdlab/experiment/in_process.hpp"
#include "controller_harness.hpp"

using namespace cdlab;
using namespace cdlab::testing;

namespace {

bool is_info(const StatusRecord& x, const std::string& who) {
  return x.component == who && x.kind == cdlab_msg_STATUS_INFO;
}

/// The paper-5x5-table1 scenario with a swap svd -> qpf at t = `at` in the svd arm.
std::string with_swap(std::string toml, double at) {
  const std::string arm =
      "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n";
  const auto pos = toml.find(arm);
  if (pos == std::string::npos) return {};
  toml.insert(pos + arm.size(), "[[arms.swaps]]\nat = " + std::to_string(at) + "\nto = \"qpf\"\n");
  return toml;
}

/// Starts identifier (given model), svd and qpf, resets for arm 0 of the scenario and waits
/// until both controllers reported their design.
void bring_up_arm(Harness& h, const std::string& toml, const config::Scenario& s,
                  std::uint64_t seed, bool with_plant) {
  std::vector<std::string> who{"identifier", "svd", "qpf"};
  if (with_plant) who.push_back("plant");
  ASSERT_TRUE(h.wait_up(who, 15s)) << "nodes did not come up\n" << h.dump_log();
  const auto& arm = s.run.arms.front();
  const auto setup = experiment::arm_setup(s, arm);
  const auto reset =
      h.reset(toml, seed, setup.arm, setup.constraint_set, setup.disturbance_on, setup.noise_on);
  for (const auto& c : who) {
    const auto r = h.answer(c, reset);
    ASSERT_TRUE(r) << c << "\n" << h.dump_log();
    ASSERT_EQ(r->kind, cdlab_msg_STATUS_READY) << c << ": " << r->detail;
  }
  for (const char* c : {"svd", "qpf"})
    ASSERT_TRUE(h.wait_status([&](const StatusRecord& x) { return is_info(x, c); }, 10s))
        << c << " reported no design\n"
        << h.dump_log();
}

}  // namespace

// (2) Table 1 model: the SVD node reports mu_total 0.5416 (paper) and 3 controlled
// directions (gain 4.2682 and the pair 0.5342; the third gain's interval contains zero); a
// malformed model gives FAULT and the node stays up.
TEST(ControllerNode, SvdTable1DesignAndMalformedModelFault) {
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  Harness h("ctrl-design");
  auto ident = start_node("cdlab-identifier");
  auto svd = start_node("cdlab-svd");
  auto qpf = start_node("cdlab-qpf");
  ASSERT_TRUE(h.wait_up({"identifier", "svd", "qpf"}, 15s)) << h.dump_log();
  const auto reset = h.reset(toml, 1, "svd", "CS-1", true, false);
  for (const char* c : {"identifier", "svd", "qpf"}) {
    const auto r = h.answer(c, reset);
    ASSERT_TRUE(r) << c;
    EXPECT_EQ(r->kind, cdlab_msg_STATUS_READY) << c << ": " << r->detail;
  }
  ASSERT_TRUE(h.wait_status([](const StatusRecord& x) { return is_info(x, "svd"); }, 10s))
      << h.dump_log();
  const auto j = nlohmann::json::parse(h.found().detail);
  EXPECT_NEAR(j["mu_total"].get<double>(), 0.5416, 1e-3) << h.found().detail;
  EXPECT_EQ(j["controlled_directions"].get<int>(), 3) << h.found().detail;
  std::printf("svd design over DDS (Table 1 model): %s\n", h.found().detail.c_str());
  // One entry per controlled direction (the pair of spatial frequency 1 twice).
  ASSERT_EQ(j["lambda"].size(), 3u);
  ASSERT_EQ(j["mu"].size(), 3u);
  double mu_max = 0.0;
  for (const auto& m : j["mu"]) mu_max = std::max(mu_max, m.get<double>());
  EXPECT_EQ(mu_max, j["mu_total"].get<double>());
  for (const auto& l : j["lambda"]) EXPECT_GE(l.get<double>(), 1.7 * s.plant.theta - 1e-12);

  // QPF: constraint set and move filter alpha = 1 - exp(-Ts / (1.7 theta + tau)) (DESIGN §6).
  ASSERT_TRUE(h.wait_status([](const StatusRecord& x) { return is_info(x, "qpf"); }, 10s));
  const auto q = nlohmann::json::parse(h.found().detail);
  EXPECT_EQ(q["constraint_set"].get<std::string>(), "CS-1");
  EXPECT_NEAR(q["alpha"].get<double>(), 1.0 - std::exp(-0.1 / 2.7), 1e-12);

  // A model with gains of the wrong length: FAULT, the process stays up and keeps beating.
  core::ProcessModel bad = experiment::given_model(s);
  dds::Sample<cdlab_msg_ProcessModel> msg;
  dds::to_message(bad, *msg);
  dds::assign_string(msg->run_id, h.run_id());
  msg->version = 50;
  msg->gains._length = 2;
  h.model_writer().write(msg);
  ASSERT_TRUE(h.wait_status(
      [](const StatusRecord& x) {
        return x.component == "svd" && x.kind == cdlab_msg_STATUS_FAULT;
      },
      5s))
      << h.dump_log();
  EXPECT_NE(h.found().detail.find("gains"), std::string::npos) << h.found().detail;
  const std::size_t after = h.log().size();
  int beats = 0;
  ASSERT_TRUE(h.wait_status(
      [&](const StatusRecord& x) {
        beats += x.component == "svd" && x.kind == cdlab_msg_STATUS_HEARTBEAT ? 1 : 0;
        return beats >= 2;
      },
      3s, after))
      << "heartbeats stopped after the fault";
  EXPECT_TRUE(svd->running());

  // The previous design is still in force: a good model of a new version is reported as
  // unchanged (same content), with the same mu.
  core::ProcessModel good = experiment::given_model(s);
  good.version = 51;
  dds::to_message(good, *msg);
  dds::assign_string(msg->run_id, h.run_id());
  h.model_writer().write(msg);
  const std::size_t before_good = h.log().size();
  ASSERT_TRUE(h.wait_status(
      [&](const StatusRecord& x) {
        return is_info(x, "svd") && x.detail.find("\"model_version\":51") != std::string::npos;
      },
      5s, before_good))
      << h.dump_log();
  const auto j2 = nlohmann::json::parse(h.found().detail);
  EXPECT_TRUE(j2["unchanged"].get<bool>());
  EXPECT_EQ(j2["mu_total"].get<double>(), j["mu_total"].get<double>());

  h.send(cdlab_msg_CONTROL_SHUTDOWN, "*");
  EXPECT_EQ(svd->wait(5s), std::optional<int>(0));
  EXPECT_EQ(qpf->wait(5s), std::optional<int>(0));
  EXPECT_EQ(ident->wait(5s), std::optional<int>(0));
}

// (3) Closed loop, arm "svd" of paper-5x5-table1, plant loop in the test: the applied inputs
// of 100 samples equal experiment::run_in_process's, bit for bit; then a second run with a
// live swap svd -> qpf at sample 50 equals the in-process swap.
TEST(ControllerNode, ClosedLoopSvdArmEqualsInProcessWithTestPlant) {
  const long samples = 100;
  const std::uint64_t seed = 3;
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  const auto want = experiment::run_in_process(s, seed, true).records.front().inputs();
  ASSERT_GE(static_cast<long>(want.size()), samples);

  Harness h("ctrl-loop");
  auto ident = start_node("cdlab-identifier");
  auto svd = start_node("cdlab-svd");
  auto qpf = start_node("cdlab-qpf");
  bring_up_arm(h, toml, s, seed, false);
  if (HasFatalFailure()) return;
  const auto act = h.activate("svd", 0);
  ASSERT_TRUE(h.answer("svd", act));
  const auto got = h.run_plant(s, seed, experiment::arm_setup(s, s.run.arms.front()), samples);
  ASSERT_EQ(static_cast<long>(got.size()), samples) << h.dump_log();
  for (long k = 0; k < samples; ++k)
    ASSERT_TRUE(bit_equal(got[static_cast<std::size_t>(k)], want[static_cast<std::size_t>(k)]))
        << "sample " << k;
  EXPECT_GT(want[static_cast<std::size_t>(samples - 1)].norm(), 0.0);  // the loop acted
  std::printf(
      "svd arm over DDS: u_100 = [%s], |u_100| = %.6f, bit-identical for %ld samples\n",
      [&] {
        std::string t;
        for (Eigen::Index i = 0; i < got.back().size(); ++i)
          t += (i ? ", " : "") + std::to_string(got.back()(i));
        return t;
      }()
          .c_str(),
      got.back().norm(), samples);
  for (const auto& id : h.commands_from()) EXPECT_EQ(id, "svd");
  EXPECT_EQ(h.repeats(), 0);

  // Same run again with a live swap to QPF at t = 5 (sample 50).
  const std::string swap_toml = with_swap(toml, 5.0);
  ASSERT_FALSE(swap_toml.empty());
  const config::Scenario s2 = config::parse_scenario(swap_toml, "swap");
  ASSERT_EQ(s2.run.arms.front().swaps.size(), 1u);
  const auto want2 = experiment::run_in_process(s2, seed, true).records.front().inputs();
  const auto setup = experiment::arm_setup(s2, s2.run.arms.front());
  const auto reset = h.reset(swap_toml, seed, setup.arm, setup.constraint_set, setup.disturbance_on,
                             setup.noise_on);
  for (const char* c : {"identifier", "svd", "qpf"}) {
    const auto r = h.answer(c, reset);
    ASSERT_TRUE(r) << c;
    ASSERT_EQ(r->kind, cdlab_msg_STATUS_READY) << c << ": " << r->detail;
  }
  // A late Profile of the previous arm (same run id) reaching the controllers after their
  // RESET must not be taken for a sample of this arm.
  h.publish_stale_profile(321, s2.plant.n);
  std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(h.answer("svd", h.activate("svd", 0)));
  ASSERT_TRUE(h.answer("qpf", h.activate("qpf", 50)));
  std::this_thread::sleep_for(200ms);  // both controllers have the ACTIVATEs
  const std::size_t before = h.commands_from().size();
  const auto got2 = h.run_plant(s2, seed, setup, samples);
  ASSERT_EQ(static_cast<long>(got2.size()), samples) << h.dump_log();
  for (long k = 0; k < samples; ++k)
    ASSERT_TRUE(bit_equal(got2[static_cast<std::size_t>(k)], want2[static_cast<std::size_t>(k)]))
        << "sample " << k;
  for (long k = 0; k < samples; ++k)
    EXPECT_EQ(h.commands_from()[before + static_cast<std::size_t>(k)], k < 50 ? "svd" : "qpf")
        << "sample " << k;
  // The swap changed the inputs (QPF moves differently from SVD).
  EXPECT_FALSE(bit_equal(got2.back(), got.back()));
  EXPECT_TRUE(h.faults().empty()) << h.dump_log();

  h.send(cdlab_msg_CONTROL_SHUTDOWN, "*");
  EXPECT_EQ(svd->wait(5s), std::optional<int>(0));
  EXPECT_EQ(qpf->wait(5s), std::optional<int>(0));
  EXPECT_EQ(ident->wait(5s), std::optional<int>(0));
}

// Protocol rule 5: a repeated Profile k is answered with the same command, without a second
// step (a second step would move the SVD integrators and break the equality).
TEST(ControllerNode, RepeatedProfilesGetTheSameCommandWithoutSecondStep) {
  const long samples = 60;
  const std::uint64_t seed = 5;
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  const auto want = experiment::run_in_process(s, seed, true).records.front().inputs();
  Harness h("ctrl-repeat");
  auto ident = start_node("cdlab-identifier");
  auto svd = start_node("cdlab-svd");
  auto qpf = start_node("cdlab-qpf");
  bring_up_arm(h, toml, s, seed, false);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(h.answer("svd", h.activate("svd", 0)));
  const auto got =
      h.run_plant(s, seed, experiment::arm_setup(s, s.run.arms.front()), samples, 3s, true);
  ASSERT_EQ(static_cast<long>(got.size()), samples) << h.dump_log();
  EXPECT_EQ(h.mismatched_repeats(), 0);
  for (long k = 0; k < samples; ++k)
    ASSERT_TRUE(bit_equal(got[static_cast<std::size_t>(k)], want[static_cast<std::size_t>(k)]))
        << "sample " << k;
  EXPECT_TRUE(h.faults().empty()) << h.dump_log();
}

// (3) with the real plant process: AppliedInput of 100 samples equals run_in_process.
TEST(ControllerNode, ClosedLoopSvdArmEqualsInProcessWithRealPlant) {
  if (!have_executable("cdlab-plant")) GTEST_SKIP() << "cdlab-plant not built";
  const long samples = 100;
  const std::uint64_t seed = 3;
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  const auto want = experiment::run_in_process(s, seed, true).records.front().inputs();

  Harness h("ctrl-loop-plant");
  auto plant = start_node("cdlab-plant");
  auto ident = start_node("cdlab-identifier");
  auto svd = start_node("cdlab-svd");
  auto qpf = start_node("cdlab-qpf");
  bring_up_arm(h, toml, s, seed, true);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(h.answer("svd", h.activate("svd", 0)));
  h.activate("plant", 0);
  auto compare = [&](const std::vector<Eigen::VectorXd>& expected, long swap_at) {
    ASSERT_TRUE(h.wait_applied(samples - 1, 30s)) << h.dump_log();
    std::vector<Eigen::VectorXd> got(static_cast<std::size_t>(samples));
    std::vector<bool> have(static_cast<std::size_t>(samples), false);
    for (const auto& a : h.applied_log())
      if (a.k < static_cast<unsigned long long>(samples)) {
        EXPECT_FALSE(have[a.k]) << "AppliedInput " << a.k << " twice";
        got[a.k] = a.u;
        have[a.k] = true;
        EXPECT_EQ(a.controller_id, static_cast<long>(a.k) < swap_at ? "svd" : "qpf")
            << "sample " << a.k;
      }
    for (long k = 0; k < samples; ++k) {
      ASSERT_TRUE(have[static_cast<std::size_t>(k)]) << "no AppliedInput " << k;
      ASSERT_TRUE(
          bit_equal(got[static_cast<std::size_t>(k)], expected[static_cast<std::size_t>(k)]))
          << "sample " << k;
    }
  };
  compare(want, samples);
  EXPECT_TRUE(h.faults().empty()) << h.dump_log();

  // Again with a live swap svd -> qpf at sample 50, ownership passing on the real plant.
  const std::string swap_toml = with_swap(toml, 5.0);
  const config::Scenario s2 = config::parse_scenario(swap_toml, "swap");
  const auto want2 = experiment::run_in_process(s2, seed, true).records.front().inputs();
  const auto setup = experiment::arm_setup(s2, s2.run.arms.front());
  const auto reset = h.reset(swap_toml, seed, setup.arm, setup.constraint_set, setup.disturbance_on,
                             setup.noise_on);
  for (const char* c : {"plant", "identifier", "svd", "qpf"}) {
    const auto r = h.answer(c, reset);
    ASSERT_TRUE(r) << c;
    ASSERT_EQ(r->kind, cdlab_msg_STATUS_READY) << c << ": " << r->detail;
  }
  h.clear_applied();
  ASSERT_TRUE(h.answer("svd", h.activate("svd", 0)));
  ASSERT_TRUE(h.answer("qpf", h.activate("qpf", 50)));
  h.activate("plant", 0);
  compare(want2, 50);
  EXPECT_TRUE(h.faults().empty()) << h.dump_log();
  h.send(cdlab_msg_CONTROL_SHUTDOWN, "*");
  EXPECT_EQ(svd->wait(5s), std::optional<int>(0));
  EXPECT_EQ(qpf->wait(5s), std::optional<int>(0));
  EXPECT_EQ(ident->wait(5s), std::optional<int>(0));
  EXPECT_EQ(plant->wait(5s), std::optional<int>(0));
}
