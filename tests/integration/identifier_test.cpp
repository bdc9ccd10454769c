// cdlab-identifier over DDS (docs/PROTOCOL.md): the test plays the orchestrator (RESET,
// IDENTIFY, START plant). The model the node publishes after a lockstep bump-test run must
// equal experiment::identify_in_process for the same scenario and seed bit for bit (lockstep
// determinism, docs/DESIGN.md §2), with the scenario's true gains on ProcessModel.

#include <gtest/gtest.h>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "cdlab/identifier/bump_test_runner.hpp"
#include "cdlab/identifier/scenario_setup.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "controller_harness.hpp"

using namespace cdlab;
using namespace cdlab::testing;

namespace {

void expect_same_model(const core::ProcessModel& got, const core::ProcessModel& want) {
  EXPECT_EQ(got.structure, want.structure);
  EXPECT_EQ(got.n, want.n);
  EXPECT_TRUE(bit_equal(got.parameters, want.parameters)) << "parameters";
  EXPECT_TRUE(bit_equal(got.gains, want.gains)) << "gains";
  EXPECT_TRUE(bit_equal(got.gain_radius, want.gain_radius)) << "gain_radius";
  ASSERT_EQ(got.parameter_covariance.size(), want.parameter_covariance.size());
  EXPECT_TRUE(bit_equal(got.parameter_covariance.reshaped(), want.parameter_covariance.reshaped()))
      << "parameter_covariance";
  EXPECT_EQ(got.confident, want.confident);
  EXPECT_EQ(got.tau, want.tau);
  EXPECT_EQ(got.theta, want.theta);
  EXPECT_EQ(got.noise_variance, want.noise_variance);
}

struct Counts {
  int unsure = 0, misidentified = 0;
};

/// Gains whose interval contains zero, and gains of the wrong sign against the truth.
Counts counts(const core::ProcessModel& m, const Eigen::VectorXd& truth) {
  Counts c;
  for (Eigen::Index i = 0; i < m.gains.size(); ++i) {
    c.unsure += m.confident[static_cast<std::size_t>(i)] ? 0 : 1;
    c.misidentified += (m.gains(i) > 0) != (truth(i) > 0) ? 1 : 0;
  }
  return c;
}

/// The DONE Status: a human-readable line (not JSON) naming the model version and the counts
/// of the model on ProcessModel; the numbers themselves are on ProcessModel.
void expect_report(const std::string& detail, const core::ProcessModel& m,
                   const Eigen::VectorXd& truth) {
  ASSERT_FALSE(detail.empty());
  EXPECT_NE(detail.front(), '{') << "DONE detail is JSON: " << detail;
  EXPECT_NE(detail.find("model version " + std::to_string(m.version)), std::string::npos) << detail;
  ASSERT_EQ(truth.size(), m.gains.size());
  const Counts c = counts(m, truth);
  EXPECT_NE(detail.find(std::to_string(m.gains.size()) + " gains"), std::string::npos) << detail;
  EXPECT_NE(detail.find(std::to_string(c.unsure) + " unsure"), std::string::npos) << detail;
  EXPECT_NE(detail.find(std::to_string(c.misidentified) + " misidentified"), std::string::npos)
      << detail;
}

bool is_done(const StatusRecord& x) {
  return x.component == "identifier" && x.kind == cdlab_msg_STATUS_DONE;
}

}  // namespace

// The identifier against a plant loop in the test (PlantSimulator set up as the in-process
// path sets it up): isolates the node from cdlab-plant.
TEST(IdentifierNode, BumpModelOverDdsEqualsInProcessWithTestPlant) {
  const std::string toml = scenario_text("paper-5x5");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5");
  const std::uint64_t seed = 7;
  Harness h("ident-test-plant");
  auto node = start_node("cdlab-identifier");
  ASSERT_TRUE(h.wait_up({"identifier"}, 15s)) << "identifier did not come up";
  const auto reset = h.reset(toml, seed, "identification", "CS-1", false, true);
  const auto r = h.answer("identifier", reset);
  ASSERT_TRUE(r) << h.dump_log();
  ASSERT_EQ(r->kind, cdlab_msg_STATUS_READY) << r->detail;
  const auto act = h.identify("identifier", 0);
  const auto a = h.answer("identifier", act);
  ASSERT_TRUE(a) << h.dump_log();
  ASSERT_EQ(a->kind, cdlab_msg_STATUS_READY) << a->detail;

  const long samples = ident::BumpTestRunner(ident::scenario_bump_plan(s)).samples_to_done();
  const auto applied = h.run_plant(s, seed, plant::identification_setup(s), samples);
  ASSERT_EQ(static_cast<long>(applied.size()), samples) << h.dump_log();
  EXPECT_EQ(h.repeats(), 0);

  Eigen::VectorXd truth;
  const auto model = h.wait_model(10s, &truth);
  ASSERT_TRUE(model) << h.dump_log();
  const core::ProcessModel want = experiment::identify_in_process(s, seed);
  expect_same_model(*model, want);
  EXPECT_TRUE(bit_equal(truth, config::true_gains(s)));
  ASSERT_TRUE(h.wait_status(is_done, 5s));
  expect_report(h.found().detail, *model, config::true_gains(s));
  // The plan is done: the identifier gave up the command instance.
  EXPECT_TRUE(h.wait_no_command_writer(2s));

  h.send(cdlab_msg_CONTROL_SHUTDOWN, "*");
  EXPECT_EQ(node->wait(5s), std::optional<int>(0));
}

// End to end with the real plant process: (1) of the brief.
TEST(IdentifierNode, BumpModelOverDdsEqualsInProcessWithRealPlant) {
  if (!have_executable("cdlab-plant")) GTEST_SKIP() << "cdlab-plant not built";
  const std::string toml = scenario_text("paper-5x5");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5");
  const std::uint64_t seed = 7;
  Harness h("ident-real-plant");
  auto plant = start_node("cdlab-plant");
  auto node = start_node("cdlab-identifier");
  ASSERT_TRUE(h.wait_up({"plant", "identifier"}, 15s)) << "nodes did not come up";
  const auto reset = h.reset(toml, seed, "identification", "CS-1", false, true);
  for (const char* c : {"plant", "identifier"}) {
    const auto r = h.answer(c, reset);
    ASSERT_TRUE(r) << c << "\n" << h.dump_log();
    ASSERT_EQ(r->kind, cdlab_msg_STATUS_READY) << c << ": " << r->detail;
  }
  const auto act = h.identify("identifier", 0);
  ASSERT_TRUE(h.answer("identifier", act)) << h.dump_log();
  const auto start = h.answer("plant", h.start_plant(0));
  ASSERT_TRUE(start) << h.dump_log();
  ASSERT_EQ(start->kind, cdlab_msg_STATUS_READY) << start->detail;

  Eigen::VectorXd truth;
  const auto model = h.wait_model(50s, &truth);
  ASSERT_TRUE(model) << h.dump_log();
  expect_same_model(*model, experiment::identify_in_process(s, seed));
  EXPECT_TRUE(bit_equal(truth, config::true_gains(s)));
  ASSERT_TRUE(h.wait_status(is_done, 5s));
  expect_report(h.found().detail, *model, config::true_gains(s));
  std::printf("identified over DDS with cdlab-plant (paper-5x5, seed 7): %s\n",
              h.found().detail.c_str());
  // The orchestrator stops the plant once the model is in.
  const auto stop = h.answer("plant", h.send(cdlab_msg_CONTROL_STOP, "plant"));
  ASSERT_TRUE(stop) << h.dump_log();
  EXPECT_EQ(stop->kind, cdlab_msg_STATUS_READY) << stop->detail;
  EXPECT_EQ(stop->state, "idle");
  EXPECT_TRUE(h.faults().empty()) << h.dump_log();

  h.send(cdlab_msg_CONTROL_SHUTDOWN, "*");
  EXPECT_EQ(node->wait(5s), std::optional<int>(0));
  EXPECT_EQ(plant->wait(5s), std::optional<int>(0));
}

// mode "given": the model of the scenario at once, DONE with the report, READY.
TEST(IdentifierNode, GivenModelPublishedAtReset) {
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  Harness h("ident-given");
  auto node = start_node("cdlab-identifier");
  ASSERT_TRUE(h.wait_up({"identifier"}, 15s));
  const auto reset = h.reset(toml, 1, "identification", "CS-1", false, true);
  const auto r = h.answer("identifier", reset);
  ASSERT_TRUE(r) << h.dump_log();
  EXPECT_EQ(r->kind, cdlab_msg_STATUS_READY) << r->detail;
  Eigen::VectorXd truth;
  const auto model = h.wait_model(5s, &truth);
  ASSERT_TRUE(model);
  const core::ProcessModel want = ident::scenario_given_model(s);
  expect_same_model(*model, want);
  EXPECT_EQ(model->version, 1u);
  // Table 1: c = (1.0900, 0.9013, 0.6878) -> gains 4.2682, 0.5342, 0.0567 (paper), the third
  // of the wrong sign against the true -0.0236 and not confident (radius 0.2772).
  EXPECT_NEAR(model->gains(0), 4.2682, 1e-3);
  EXPECT_NEAR(model->gains(1), 0.5342, 1e-3);
  EXPECT_NEAR(model->gains(2), 0.0567, 1e-3);
  EXPECT_TRUE(bit_equal(truth, config::true_gains(s)));
  ASSERT_TRUE(h.wait_status(is_done, 5s));
  expect_report(h.found().detail, *model, truth);
  EXPECT_NE(h.found().detail.find("given"), std::string::npos) << h.found().detail;
  const Counts c = counts(*model, truth);
  EXPECT_EQ(c.misidentified, 1);
  EXPECT_EQ(c.unsure, 1);
  // Nothing to identify in mode "given": IDENTIFY is refused.
  const auto id = h.answer("identifier", h.identify("identifier", 0));
  ASSERT_TRUE(id);
  EXPECT_EQ(id->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_NE(id->detail.find("given"), std::string::npos) << id->detail;
  h.send(cdlab_msg_CONTROL_SHUTDOWN, "identifier");
  EXPECT_EQ(node->wait(5s), std::optional<int>(0));
}

// A plan whose bump breaks CS-1 (u_max = 1) is refused with a FAULT naming alpha and the
// limit; no model appears; the node stays up and takes the next RESET.
TEST(IdentifierNode, PlanBreakingTheLimitsFaultsWithoutModel) {
  std::string toml = scenario_text("paper-5x5");
  const std::string key = "alpha = 1.0";
  const auto at = toml.find(key);
  ASSERT_NE(at, std::string::npos);
  toml.replace(at, key.size(), "alpha = 1.5");
  Harness h("ident-limits");
  auto node = start_node("cdlab-identifier");
  ASSERT_TRUE(h.wait_up({"identifier"}, 15s));
  const auto reset = h.reset(toml, 1, "identification", "CS-1", false, true);
  const auto r = h.answer("identifier", reset);
  ASSERT_TRUE(r) << h.dump_log();
  EXPECT_EQ(r->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_NE(r->detail.find("alpha"), std::string::npos) << r->detail;
  EXPECT_NE(r->detail.find("u_max"), std::string::npos) << r->detail;
  EXPECT_FALSE(h.wait_model(500ms));
  // Still up: a good scenario is accepted.
  const auto reset2 = h.reset(scenario_text("paper-5x5"), 1, "identification", "CS-1", false, true);
  const auto r2 = h.answer("identifier", reset2);
  ASSERT_TRUE(r2) << h.dump_log();
  EXPECT_EQ(r2->kind, cdlab_msg_STATUS_READY) << r2->detail;
  EXPECT_TRUE(node->running());
}

// Activated but no plant answers: after 10 s FAULT "plant stopped answering", no model.
TEST(IdentifierNode, SilentPlantFaultsAfterTenSeconds) {
  const std::string toml = scenario_text("paper-5x5");
  Harness h("ident-silent");
  auto node = start_node("cdlab-identifier");
  ASSERT_TRUE(h.wait_up({"identifier"}, 15s));
  const auto reset = h.reset(toml, 1, "identification", "CS-1", false, true);
  ASSERT_TRUE(h.answer("identifier", reset));
  const auto act = h.identify("identifier", 0);
  ASSERT_TRUE(h.answer("identifier", act));
  const auto t0 = Clock::now();
  ASSERT_TRUE(h.wait_status(
      [](const StatusRecord& x) {
        return x.component == "identifier" && x.kind == cdlab_msg_STATUS_FAULT;
      },
      15s));
  const double waited = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_NE(h.found().detail.find("plant stopped answering"), std::string::npos)
      << h.found().detail;
  EXPECT_GE(waited, 9.5);
  EXPECT_LE(waited, 11.5);
  EXPECT_FALSE(h.wait_model(200ms));
  EXPECT_TRUE(node->running());
}
