#include <gtest/gtest.h>

#include "cdlab/config/controllers.hpp"
#include "cdlab/config/scenario.hpp"
#include "cdlab/controllers/builtin.hpp"
#include "cdlab/core/pseudo_svd.hpp"

using namespace cdlab::config;

TEST(ConfigScenario, ShippedScenariosLoadWithDesignNumbers) {
  const Scenario a = load_scenario("paper-5x5");
  EXPECT_EQ(a.plant.n, 5);
  EXPECT_DOUBLE_EQ(a.plant.noise_variance, 0.04);
  EXPECT_DOUBLE_EQ(a.disturbance.rho, 0.8);
  EXPECT_DOUBLE_EQ(a.disturbance.sigma, 0.12);
  // svd, qpf-cs1, qpf-cs2, loopshaping (the paper's, identified model), then the oracle arms
  // qpf-cs1-true, qpf-cs2-true (model = "true").
  ASSERT_EQ(a.run.arms.size(), 6u);
  for (std::size_t i = 0; i < a.run.arms.size(); ++i)
    EXPECT_EQ(a.run.arms[i].model, i < 4 ? "identified" : "true") << a.run.arms[i].name;
  EXPECT_EQ(a.run.arms[5].constraint_set, "CS-2");
  EXPECT_EQ(a.controller("svd").strength, 20);
  EXPECT_EQ(a.controller("loopshaping").kind, "loopshaping");
  EXPECT_DOUBLE_EQ(a.constraint_set("CS-2").u_max, 10.0);
  const Scenario b = load_scenario("blown-film-45");
  EXPECT_EQ(b.plant.n, 45);
  ASSERT_EQ(b.plant.parameters.size(), 7);
  for (int j = 0; j < 7; ++j) EXPECT_NEAR(b.plant.parameters(j), std::exp(-(j * j) / 8.0), 1e-15);
  EXPECT_EQ(b.identification.actuators, (std::vector<int>{0, 15, 30}));
  ASSERT_EQ(b.run.arms.size(), 6u);
  EXPECT_EQ(b.run.arms[4].name, "qpf-cs1-true");
  EXPECT_EQ(b.run.arms[4].model, "true");
  const Scenario c = load_scenario("paper-5x5-table1");
  EXPECT_EQ(c.identification.mode, "given");
  EXPECT_EQ(c.identification.gain_radius.size(), cdlab::core::distinct_gain_count(5));
}

namespace {
std::string base() {
  return R"([scenario]
name = "t"
[plant]
n = 5
parameters = [1.0, 0.9, 0.7]
)";
}
std::string with_arm(const std::string& extra = "") {
  return base() + extra + "[[arms]]\ncontroller = \"qpf\"\n";
}
void expect_error(const std::string& text, const std::string& key) {
  try {
    parse_scenario(text, "test.toml");
    FAIL() << "no error for key " << key;
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
  }
}
}  // namespace

TEST(ConfigScenario, ErrorsNameTheKey) {
  EXPECT_NO_THROW(parse_scenario(with_arm(), "test.toml"));
  expect_error(base(), "arms");
  expect_error(base() + "tua = 1.0\n", "plant.tua");
  expect_error(R"([scenario]
name = "t"
[plant]
n = -3
parameters = [1.0]
)",
               "plant.n");
  expect_error(base() + "tau = -1.0\n", "plant.tau");
  expect_error(base() + "tau = \"one\"\n", "plant.tau");
  expect_error(base() + "[disturbance]\nrho = 1.5\n", "disturbance.rho");
  expect_error(base() + "[identification]\nactuators = [7]\n", "identification.actuators[0]");
  expect_error(base() + "[[arms]]\ncontroller = \"My PID!\"\n", "arms[0].controller");
  expect_error(base() + "[[arms]]\ncontroller = \"plant\"\n", "arms[0].controller");
  expect_error(base() + "[[arms]]\ncontroller = \"svd\"\nconstraint_set = \"CS-9\"\n",
               "arms[0].constraint_set");
  expect_error(base() + "[constraint_sets.X]\nu_min = 1.0\nu_max = -1.0\nbend_limit = 1.0\n",
               "constraint_sets.X");
  expect_error("[scenario\nname = 1", "test.toml");
}

TEST(ConfigScenario, PlantIntegrationChoice) {
  // full_state unless the scenario asks for the modal integration; anything else is refused.
  EXPECT_EQ(parse_scenario(with_arm(), "test.toml").plant.integration, "full_state");
  EXPECT_EQ(parse_scenario(with_arm("integration = \"modal\"\n"), "test.toml").plant.integration,
            "modal");
  expect_error(with_arm("integration = \"rk4\"\n"), "plant.integration");
  expect_error(with_arm("integration = 1\n"), "plant.integration");
}

TEST(ConfigScenario, ControllerTables) {
  // The old per-controller tables are refused with a pointer to the new place.
  try {
    parse_scenario(with_arm("[qpf]\nbeta = 1e-6\n"), "test.toml");
    FAIL() << "[qpf] accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "qpf");
    EXPECT_NE(std::string(e.what()).find("[controllers.qpf]"), std::string::npos) << e.what();
  }
  expect_error(with_arm("[controllers.pi]\nargs = [1]\n"), "controllers.pi.args[0]");
  expect_error(with_arm("[controllers.pi]\nstrength = 30\n"), "controllers.pi.strength");
  expect_error(with_arm("[controllers.Pi]\n"), "controllers.Pi");
  const Scenario s = parse_scenario(
      with_arm("[controllers.fast]\nkind = \"qpf\"\nalpha = 0.1\n"
               "[controllers.pi]\ncommand = \"bin/pi\"\nargs = [\"-v\"]\nkp = 0.5\n"),
      "/tmp/scen/test.toml");
  // An arm's controller without a table is the built-in kind of that name.
  ASSERT_TRUE(s.controllers.count("qpf"));
  EXPECT_EQ(s.controller("qpf").kind, "qpf");
  EXPECT_TRUE(s.controller("qpf").settings.empty());
  EXPECT_EQ(s.controller("fast").kind, "qpf");
  EXPECT_DOUBLE_EQ(s.controller("fast").settings.number("alpha", 0), 0.1);
  EXPECT_EQ(s.controller("pi").command, "/tmp/scen/bin/pi");  // relative to the file
  EXPECT_EQ(s.controller("pi").args, (std::vector<std::string>{"-v"}));
  EXPECT_TRUE(s.controller("pi").external());
  EXPECT_THROW((void)s.controller("nope"), ScenarioError);
}

namespace {
void expect_controller_error(const std::string& tables, const std::string& key) {
  const Scenario s = parse_scenario(with_arm(tables), "test.toml");
  try {
    validate_controllers(cdlab::controllers::builtin_controllers(), s);
    FAIL() << "no error for key " << key;
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
  }
}
}  // namespace

// `cdlab check` validates settings with the cores' own validate(): what used to pass the
// check and fail at RESET (qpf.beta = 0, a lambda factor of -1) is refused up front.
TEST(ConfigScenario, ControllerSettingsValidatedByTheCores) {
  EXPECT_NO_THROW(validate_controllers(cdlab::controllers::builtin_controllers(),
                                       parse_scenario(with_arm(), "test.toml")));
  expect_controller_error("[controllers.qpf]\nbeta = 0.0\n", "controllers.qpf.beta");
  expect_controller_error("[controllers.qpf]\nbta = 1.0\n", "controllers.qpf.bta");
  expect_controller_error("[controllers.qpf]\nalpha = 1.5\n", "controllers.qpf.alpha");
  expect_controller_error("[controllers.svd]\nlambda_min_factor = -1.0\n",
                          "controllers.svd.lambda_min_factor");
  expect_controller_error("[controllers.x]\nkind = \"nosuch\"\n", "controllers.x.kind");
  // An external controller is validated by its own executable (--check-scenario).
  EXPECT_NO_THROW(validate_controllers(
      cdlab::controllers::builtin_controllers(),
      parse_scenario(with_arm("[controllers.pi]\ncommand = \"pi\"\nkp = 1.0\n"), "t.toml")));
}

// [run]: the fixed clock `duration` (min = max), or min_duration / max_duration with the
// settle window and tolerance (docs/DESIGN.md "Steady state").
TEST(ConfigScenario, RunHorizonsAndSettleRule) {
  const auto run = [](const std::string& keys) { return with_arm("[run]\n" + keys); };
  // Defaults: a fixed 60 with a 10 window, tolerance 0.02.
  const Scenario d = parse_scenario(with_arm(), "test.toml");
  EXPECT_DOUBLE_EQ(d.run.min_duration, 60.0);
  EXPECT_DOUBLE_EQ(d.run.max_duration, 60.0);
  EXPECT_DOUBLE_EQ(d.run.settle_tolerance, 0.02);
  EXPECT_EQ(arm_samples(d), 600);
  EXPECT_EQ(min_arm_samples(d), 600);
  EXPECT_EQ(settle_window_samples(d), 100);
  // duration = D is min = max = D.
  const Scenario fixed = parse_scenario(run("duration = 25.0\nsettle_window = 5.0\n"), "t");
  EXPECT_DOUBLE_EQ(fixed.run.min_duration, 25.0);
  EXPECT_DOUBLE_EQ(fixed.run.max_duration, 25.0);
  EXPECT_EQ(settle_window_samples(fixed), 50);
  // min / max / tolerance.
  const Scenario s = parse_scenario(
      run("min_duration = 60.0\nmax_duration = 600.0\nsettle_tolerance = 0.015\n"), "t");
  EXPECT_DOUBLE_EQ(s.run.min_duration, 60.0);
  EXPECT_DOUBLE_EQ(s.run.max_duration, 600.0);
  EXPECT_DOUBLE_EQ(s.run.settle_tolerance, 0.015);
  EXPECT_EQ(min_arm_samples(s), 600);
  EXPECT_EQ(arm_samples(s), 6000);
  // Only a minimum: the maximum is the minimum (a fixed clock at min_duration).
  const Scenario only_min = parse_scenario(run("min_duration = 30.0\n"), "t");
  EXPECT_DOUBLE_EQ(only_min.run.max_duration, 30.0);
  // Tolerance 0 is allowed (settled only when exactly equal).
  EXPECT_DOUBLE_EQ(parse_scenario(run("settle_tolerance = 0.0\n"), "t").run.settle_tolerance, 0.0);

  // duration together with min_/max_duration is refused, naming duration and the other key.
  for (const char* other : {"min_duration", "max_duration"}) {
    try {
      parse_scenario(run("duration = 60.0\n" + std::string(other) + " = 60.0\n"), "t");
      ADD_FAILURE() << "duration with " << other << " accepted";
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.key(), "run.duration");
      EXPECT_NE(std::string(e.what()).find(std::string("run.") + other), std::string::npos)
          << e.what();
    }
  }
  expect_error(run("min_duration = 100.0\nmax_duration = 50.0\n"), "run.min_duration");
  // The default minimum (60) above an explicit maximum.
  expect_error(run("max_duration = 30.0\n"), "run.min_duration");
  expect_error(run("min_duration = 0.0\n"), "run.min_duration");
  expect_error(run("min_duration = 10.0\nmax_duration = -1.0\n"), "run.max_duration");
  expect_error(run("min_duration = 20.0\nmax_duration = 100.0\nsettle_window = 25.0\n"),
               "run.settle_window");
  expect_error(run("settle_tolerance = -0.01\n"), "run.settle_tolerance");
  expect_error(run("settle_tolerance = inf\n"), "run.settle_tolerance");
  expect_error(run("settle_tolerance = nan\n"), "run.settle_tolerance");
  expect_error(run("settle_tolerance = \"2%\"\n"), "run.settle_tolerance");
  // The sample bounds hold for the maximum (limits::kMaxArmSamples) and the minimum.
  expect_error(run("min_duration = 10.0\nmax_duration = 1e7\n"), "run.max_duration");
  EXPECT_NO_THROW(parse_scenario(run("min_duration = 10.0\nmax_duration = 1e6\n"), "t"));
  expect_error(run("min_duration = 0.01\nmax_duration = 10.0\nsettle_window = 0.01\n"),
               "run.min_duration");
  expect_error(run("min_durration = 10.0\n"), "run.min_durration");

  // The start gate (docs/INTEROP.md): off by default, bounded, with a positive timeout.
  EXPECT_EQ(d.run.wait_readers, 0);
  EXPECT_DOUBLE_EQ(d.run.wait_readers_timeout, 30.0);
  const Scenario gate = parse_scenario(run("wait_readers = 2\nwait_readers_timeout = 5.5\n"), "t");
  EXPECT_EQ(gate.run.wait_readers, 2);
  EXPECT_DOUBLE_EQ(gate.run.wait_readers_timeout, 5.5);
  expect_error(run("wait_readers = -1\n"), "run.wait_readers");
  expect_error(run("wait_readers = 65\n"), "run.wait_readers");
  expect_error(run("wait_readers = 1.5\n"), "run.wait_readers");
  expect_error(run("wait_readers_timeout = 0.0\n"), "run.wait_readers_timeout");
  expect_error(run("wait_readers_timeout = nan\n"), "run.wait_readers_timeout");
  expect_error(run("wait_readers_timeout = 1e7\n"), "run.wait_readers_timeout");

  // Swaps lie inside the minimum: they happen in every run.
  const std::string swaps_text = base() +
                                 "[run]\nmin_duration = 20.0\nmax_duration = 100.0\n"
                                 "[[arms]]\ncontroller = \"svd\"\nswaps = [{ at = AT, to = "
                                 "\"qpf\" }]\n";
  const auto swap_at = [&](const std::string& at) {
    std::string t = swaps_text;
    return t.replace(t.find("AT"), 2, at);
  };
  EXPECT_NO_THROW(parse_scenario(swap_at("19.8"), "t"));
  expect_error(swap_at("20.0"), "arms[0].swaps[0].at");
  expect_error(swap_at("50.0"), "arms[0].swaps[0].at");
  // 19.97 is below min_duration but rounds to sample 200, the first one the arm may lack.
  expect_error(swap_at("19.97"), "arms[0].swaps[0].at");
}
