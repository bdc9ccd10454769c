// cdlab-identifier over DDS (docs/PROTOCOL.md): the test plays the orchestrator. The model the
// node publishes after a lockstep bump-test run must equal experiment::identify_in_process
// for the same scenario and seed bit for bit (lockstep determinism, DESIGN §2).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cdlab/experiment/in_process.hpp"
#include "cdlab/identifier/bump_test_runner.hpp"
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

/// The DONE report of the identifier must carry the model's numbers.
void expect_report(const std::string& detail, const core::ProcessModel& m,
                   const Eigen::VectorXd& truth) {
  const auto j = nlohmann::json::parse(detail);
  for (const char* key : {"params", "gains", "true_gains", "ci_radius", "confident", "tau", "theta",
                          "unsure", "misidentified"})
    EXPECT_TRUE(j.contains(key)) << key << " missing in " << detail;
  ASSERT_EQ(j["gains"].size(), static_cast<std::size_t>(m.gains.size()));
  for (Eigen::Index i = 0; i < m.gains.size(); ++i) {
    EXPECT_EQ(j["gains"][static_cast<std::size_t>(i)].get<double>(), m.gains(i));
    EXPECT_EQ(j["ci_radius"][static_cast<std::size_t>(i)].get<double>(), m.gain_radius(i));
    EXPECT_EQ(j["true_gains"][static_cast<std::size_t>(i)].get<double>(), truth(i));
  }
  int unsure = 0, wrong = 0;
  for (Eigen::Index i = 0; i < m.gains.size(); ++i) {
    unsure += m.confident[static_cast<std::size_t>(i)] ? 0 : 1;
    wrong += (m.gains(i) > 0) != (truth(i) > 0) ? 1 : 0;
  }
  EXPECT_EQ(j["unsure"].get<int>(), unsure);
  EXPECT_EQ(j["misidentified"].get<int>(), wrong);
  EXPECT_EQ(j["tau"].get<double>(), m.tau);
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
  const auto act = h.activate("identifier", 0);
  ASSERT_TRUE(h.answer("identifier", act)) << h.dump_log();

  const long samples = ident::BumpTestRunner(experiment::bump_plan(s)).samples_to_done();
  const auto applied = h.run_plant(s, seed, experiment::identification_setup(s), samples);
  ASSERT_EQ(static_cast<long>(applied.size()), samples) << h.dump_log();
  EXPECT_EQ(h.repeats(), 0);

  Eigen::VectorXd truth;
  const auto model = h.wait_model(10s, &truth);
  ASSERT_TRUE(model) << h.dump_log();
  const core::ProcessModel want = experiment::identify_in_process(s, seed);
  expect_same_model(*model, want);
  EXPECT_TRUE(bit_equal(truth, experiment::true_gains(s)));
  ASSERT_TRUE(h.wait_status(
      [](const StatusRecord& x) {
        return x.component == "identifier" && x.kind == cdlab_msg_STATUS_DONE;
      },
      5s));
  expect_report(h.found().detail, *model, experiment::true_gains(s));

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
  const auto act = h.activate("identifier", 0);
  ASSERT_TRUE(h.answer("identifier", act)) << h.dump_log();
  h.activate("plant", 0);

  Eigen::VectorXd truth;
  const auto model = h.wait_model(50s, &truth);
  ASSERT_TRUE(model) << h.dump_log();
  expect_same_model(*model, experiment::identify_in_process(s, seed));
  EXPECT_TRUE(bit_equal(truth, experiment::true_gains(s)));
  ASSERT_TRUE(h.wait_status(
      [](const StatusRecord& x) {
        return x.component == "identifier" && x.kind == cdlab_msg_STATUS_DONE;
      },
      5s));
  expect_report(h.found().detail, *model, experiment::true_gains(s));
  std::printf("identified over DDS with cdlab-plant (paper-5x5, seed 7): %s\n",
              h.found().detail.c_str());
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
  const core::ProcessModel want = experiment::given_model(s);
  expect_same_model(*model, want);
  EXPECT_EQ(model->version, 1u);
  // Table 1: c = (1.0900, 0.9013, 0.6878) -> gains 4.2682, 0.5342, 0.0567 (paper), the third
  // of the wrong sign against the true -0.0236 and not confident (radius 0.2772).
  EXPECT_NEAR(model->gains(0), 4.2682, 1e-3);
  EXPECT_NEAR(model->gains(1), 0.5342, 1e-3);
  EXPECT_NEAR(model->gains(2), 0.0567, 1e-3);
  ASSERT_TRUE(h.wait_status(
      [](const StatusRecord& x) {
        return x.component == "identifier" && x.kind == cdlab_msg_STATUS_DONE;
      },
      5s));
  expect_report(h.found().detail, *model, truth);
  const auto j = nlohmann::json::parse(h.found().detail);
  EXPECT_EQ(j["misidentified"].get<int>(), 1);
  EXPECT_EQ(j["unsure"].get<int>(), 1);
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
  const auto act = h.activate("identifier", 0);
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
