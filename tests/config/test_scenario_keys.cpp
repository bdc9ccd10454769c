// The key declarations (config/scenario_keys.hpp) and what comes from them: bounds that make
// `cdlab check` refuse what `cdlab run` would (each case below passed check and failed at run
// time before), the messages a user can act on, and the lookup `cdlab sweep --set` asks.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "cdlab/config/controllers.hpp"
#include "cdlab/config/scenario.hpp"
#include "cdlab/config/scenario_keys.hpp"
#include "cdlab/controllers/builtin.hpp"
#include "cdlab/identifier/scenario_setup.hpp"

using namespace cdlab::config;
namespace fs = std::filesystem;

namespace {

/// A valid 5-lane scenario with `plant_extra` in [plant] and `rest` (tables) after it.
std::string scenario(const std::string& plant_extra = "", const std::string& rest = "",
                     const std::string& parameters = "[1.0, 0.9, 0.7]") {
  return "[scenario]\nname = \"t\"\n[plant]\nn = 5\nparameters = " + parameters + "\n" +
         plant_extra + rest + "[[arms]]\ncontroller = \"svd\"\n";
}

const char* kCs1 = "[constraint_sets.CS-1]\nu_min = -1.0\nu_max = 1.0\nbend_limit = ";

/// The key of the ScenarioError parse_scenario raises; a test failure when it parses.
std::string refused(const std::string& text, std::string* what = nullptr) {
  try {
    (void)parse_scenario(text, "t.toml");
  } catch (const ScenarioError& e) {
    if (what != nullptr) *what = e.what();
    return e.key();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return {};
}

void accepted(const std::string& text) {
  EXPECT_NO_THROW((void)parse_scenario(text, "t.toml")) << text;
}

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("cdlab-keys-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string load_error(const std::string& path) {
  try {
    (void)load_scenario(path);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << path << " loaded";
  return {};
}

}  // namespace

// ---- check refuses what run refuses (each value passed check and failed the run before)

TEST(ConfigScenarioKeys, BumpSizeTheConstraintSetForbidsIsRefused) {
  std::string what;
  EXPECT_EQ(refused(scenario("", "[identification]\nalpha = 1e308\n"), &what),
            "identification.alpha");
  EXPECT_NE(what.find("<= 1e+50"), std::string::npos) << what;
  // Within the magnitudes, the identification's constraint set decides.
  EXPECT_EQ(refused(scenario("", "[identification]\nalpha = 1e10\n"), &what),
            "identification.alpha");
  EXPECT_NE(what.find("largest allowed is 1"), std::string::npos) << what;
  // The boundary: a single actuator stepped by alpha bends by 2 alpha (CS-1: l_b = 2, u_max = 1).
  accepted(scenario("", "[identification]\nalpha = 1.0\n"));
  EXPECT_EQ(refused(scenario("", "[identification]\nalpha = 1.01\n")), "identification.alpha");
  accepted(scenario("", std::string(kCs1) + "1.0\n[identification]\nalpha = 0.5\n"));
  EXPECT_EQ(refused(scenario("", std::string(kCs1) + "1.0\n[identification]\nalpha = 0.6\n")),
            "identification.alpha");
  // alpha = 0 picks the largest allowed; a set that allows only a vanishing bump is refused.
  accepted(scenario("", std::string(kCs1) + "1e-40\n[identification]\nalpha = 0.0\n"));
  EXPECT_EQ(refused(scenario("", std::string(kCs1) + "1e-50\n[identification]\nalpha = 0.0\n")),
            "identification.alpha");
  EXPECT_EQ(refused(scenario("", "[identification]\nalpha = 1e-60\n")), "identification.alpha");
}

TEST(ConfigScenarioKeys, CheckAndTheIdentifiersBumpPlanAgree) {
  // The identifier's own rule (ident::scenario_bump_plan validates the plan) against the
  // parser's, on both sides of each limit, with several actuators and a flat web.
  for (const std::string acts : {"[2]", "[0, 2]", "[1, 2]", "[0, 4]"})
    for (const char* periodic : {"true", "false"})
      for (const double alpha : {0.0, 0.25, 0.5, 0.51, 0.99, 1.0, 1.5, 2.0}) {
        const std::string text = scenario("", std::string(kCs1) + "1.0\nperiodic = " + periodic +
                                                  "\n[identification]\nactuators = " + acts +
                                                  "\nalpha = " + std::to_string(alpha) + "\n");
        bool check_ok = true;
        Scenario s;
        try {
          s = parse_scenario(text, "t.toml");
        } catch (const ScenarioError&) {
          check_ok = false;
        }
        bool run_ok = check_ok;
        if (check_ok) {
          try {
            (void)cdlab::ident::scenario_bump_plan(s);
          } catch (const std::exception&) {
            run_ok = false;
          }
        }
        EXPECT_EQ(check_ok, run_ok) << acts << " periodic " << periodic << " alpha " << alpha;
        // And check refuses only what the plan refuses: rebuild with the test's bound off.
        if (!check_ok && alpha > 0) {
          Scenario loose = parse_scenario(scenario(), "t.toml");
          loose.constraint_sets["CS-1"].bend_limit = 1.0;
          loose.constraint_sets["CS-1"].periodic = std::string(periodic) == "true";
          loose.identification.actuators.clear();
          for (const char c : acts)
            if (c >= '0' && c <= '9') loose.identification.actuators.push_back(c - '0');
          loose.identification.alpha = alpha;
          EXPECT_ANY_THROW((void)cdlab::ident::scenario_bump_plan(loose))
              << acts << " periodic " << periodic << " alpha " << alpha;
        }
      }
}

TEST(ConfigScenarioKeys, VanishingBendLimitIsRefused) {
  std::string what;
  EXPECT_EQ(refused(scenario("", std::string(kCs1) + "1e-300\n"), &what),
            "constraint_sets.CS-1.bend_limit");
  EXPECT_NE(what.find(">= 1e-50"), std::string::npos) << what;
  EXPECT_EQ(refused(scenario("", std::string(kCs1) + "0.0\n")), "constraint_sets.CS-1.bend_limit");
  accepted(scenario("", std::string(kCs1) + "1e-50\n[identification]\nalpha = 1e-50\n"));
}

TEST(ConfigScenarioKeys, HugeNoiseVarianceIsRefused) {
  std::string what;
  EXPECT_EQ(refused(scenario("noise_variance = 1e308\n"), &what), "plant.noise_variance");
  EXPECT_NE(what.find("<= 1e+50"), std::string::npos) << what;
  accepted(scenario("noise_variance = 1e50\n"));
  EXPECT_EQ(refused(scenario("noise_variance = 1.1e50\n")), "plant.noise_variance");
}

TEST(ConfigScenarioKeys, TimeConstantFarBelowTheSampleTimeIsRefused) {
  std::string what;
  EXPECT_EQ(refused(scenario("tau = 1e-300\n"), &what), "plant.tau");
  EXPECT_NE(what.find("1e-300"), std::string::npos) << what;
  // CVODE needs fewer than 1e5 steps per sample: Ts / tau <= 1000 (measured to fail at 1e4).
  accepted(scenario("tau = 1e-4\nsample_time = 0.1\n"));
  EXPECT_EQ(refused(scenario("tau = 0.9e-4\nsample_time = 0.1\n"), &what), "plant.sample_time");
  EXPECT_NE(what.find("1000 plant.tau"), std::string::npos) << what;
  // And the other way: a model's tau / Ts <= 1e9.
  // (A given model: bump tests of such a slow plant would exceed the buffered-values limit.)
  const std::string given =
      "[identification]\nmode = \"given\"\nparameters = [1.0, 0.9, 0.7]\n"
      "gain_radius = [0.1, 0.1, 0.1]\n";
  accepted(scenario("tau = 1e8\nsample_time = 0.1\n", given));
  EXPECT_EQ(refused(scenario("tau = 1.1e8\nsample_time = 0.1\n", given)), "plant.tau");
}

TEST(ConfigScenarioKeys, HugeParametersAreRefused) {
  std::string what;
  EXPECT_EQ(refused(scenario("", "", "[1e300, 1e300, 1e300]"), &what), "plant.parameters[0]");
  EXPECT_NE(what.find("1e+300"), std::string::npos) << what;
  accepted(scenario("", "", "[1e50, 1e50, -1e50]"));
  EXPECT_EQ(refused(scenario("", "", "[1.0, -2e50, 0.1]")), "plant.parameters[1]");
}

TEST(ConfigScenarioKeys, GeneralMatrixTheBumpTestsCannotIdentifyIsRefused) {
  const std::string plant =
      "[scenario]\nname = \"g\"\n[plant]\nn = 3\nstructure = \"general\"\n"
      "matrix = [[1.0, 0.2, 0.0], [0.1, 1.0, 0.3], [0.0, 0.2, 1.0]]\n";
  const std::string arms = "[[arms]]\ncontroller = \"svd\"\n";
  std::string what;
  // The default: 5 tests of the centre actuator determine 3 of the 9 gains.
  EXPECT_EQ(refused(plant + arms, &what), "identification.actuators");
  EXPECT_NE(what.find("span only 1 of the n = 3"), std::string::npos) << what;
  EXPECT_EQ(
      refused(plant + "[identification]\ntests = 3\nactuators_per_test = [[0], [1], [0]]\n" + arms,
              &what),
      "identification.actuators_per_test");
  EXPECT_NE(what.find("span only 2"), std::string::npos) << what;
  // Sums of actuators span R^3 too: [0, 1], [1, 2], [0, 2] are independent.
  accepted(plant + "[identification]\ntests = 3\nactuators_per_test = [[0, 1], [1, 2], [0, 2]]\n" +
           arms);
  // [0, 1, 2] is the sum of [0, 1] and [2]: three tests, two directions.
  EXPECT_EQ(refused(plant +
                    "[identification]\ntests = 3\nactuators_per_test = [[0, 1], [2], [0, 1, 2]]\n" +
                    arms),
            "identification.actuators_per_test");
}

TEST(ConfigScenarioKeys, HugeDisturbanceIsRefused) {
  std::string what;
  EXPECT_EQ(refused(scenario("", "[disturbance]\nsigma = 1e308\n"), &what), "disturbance.sigma");
  EXPECT_NE(what.find("<= 1e+50"), std::string::npos) << what;
  accepted(scenario("", "[disturbance]\nsigma = 1e50\n"));
}

// ---- messages a user can act on

TEST(ConfigScenarioKeys, HugeSampleTimeNamesItself) {
  std::string what;
  EXPECT_EQ(refused(scenario("sample_time = 1e308\n"), &what), "plant.sample_time");
  EXPECT_EQ(what.find("-0"), std::string::npos) << what;
  EXPECT_EQ(what.find("scans_per_test"), std::string::npos) << what;
  EXPECT_NE(what.find("1e+308"), std::string::npos) << what;
}

TEST(ConfigScenarioKeys, UnknownControllerNamesTheArmNotATable) {
  const Scenario s = parse_scenario(
      "[scenario]\nname = \"t\"\n[plant]\nn = 5\nparameters = [1.0]\n[[arms]]\ncontroller = "
      "\"svd\"\n[[arms]]\ncontroller = \"pid\"\n",
      "t.toml");
  try {
    validate_controllers(cdlab::controllers::builtin_controllers(), s);
    ADD_FAILURE() << "an arm naming no controller passed";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "arms[1].controller") << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find("no [controllers.pid] table"), std::string::npos) << what;
    EXPECT_NE(what.find("built in: "), std::string::npos) << what;
  }
  // A swap target is named by its swap.
  const Scenario sw = parse_scenario(
      "[scenario]\nname = \"t\"\n[plant]\nn = 5\nparameters = [1.0]\n[[arms]]\ncontroller = "
      "\"svd\"\nswaps = [{at = 10.0, to = \"mpc\"}]\n",
      "t.toml");
  try {
    validate_controllers(cdlab::controllers::builtin_controllers(), sw);
    ADD_FAILURE() << "a swap to no controller passed";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "arms[0].swaps[0].to") << e.what();
  }
  // A table that exists keeps naming its own key.
  const Scenario t = parse_scenario(
      "[scenario]\nname = \"t\"\n[plant]\nn = 5\nparameters = [1.0]\n[controllers.x]\nkind = "
      "\"nope\"\n[[arms]]\ncontroller = \"x\"\n",
      "t.toml");
  try {
    validate_controllers(cdlab::controllers::builtin_controllers(), t);
    ADD_FAILURE() << "an unknown kind passed";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "controllers.x.kind") << e.what();
  }
}

TEST(ConfigScenarioKeys, ScenarioPathThatIsNoRegularFileSaysWhatItIs) {
  TempDir dir;
  const std::string fifo = (dir.path / "fifo.toml").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& path : {std::string("/dev/zero"), fifo, dir.path.string()}) {
    const std::string what = load_error(path);
    EXPECT_NE(what.find("not a regular file"), std::string::npos) << path << ": " << what;
    EXPECT_EQ(what.find("no such"), std::string::npos) << path << ": " << what;
  }
  EXPECT_NE(load_error(dir.path.string()).find("a directory"), std::string::npos);
  EXPECT_NE(load_error("/dev/zero").find("character device"), std::string::npos);
  EXPECT_NE(load_error((dir.path / "missing.toml").string()).find("no such scenario file"),
            std::string::npos);
}

TEST(ConfigScenarioKeys, EmptyScenarioAndMissingTablesAreNamed) {
  TempDir dir;
  const fs::path empty = dir.path / "empty.toml";
  std::ofstream(empty).flush();
  std::string what = load_error(empty.string());
  EXPECT_NE(what.find("is empty"), std::string::npos) << what;
  EXPECT_NE(what.find("[scenario]"), std::string::npos) << what;
  EXPECT_EQ(refused("# only a comment\n\n", &what), "t.toml");
  EXPECT_NE(what.find("is empty"), std::string::npos) << what;
  EXPECT_EQ(refused("[scenario]\nname = \"t\"\n[[arms]]\ncontroller = \"svd\"\n", &what), "plant");
  EXPECT_NE(what.find("missing table [plant]"), std::string::npos) << what;
  EXPECT_EQ(refused("[plant]\nn = 5\nparameters = [1.0]\n", &what), "scenario");
  EXPECT_NE(what.find("missing table [scenario]"), std::string::npos) << what;
}

// ---- the declarations themselves

TEST(ConfigScenarioKeys, EveryDeclarationIsComplete) {
  const auto all = scenario_keys();
  ASSERT_GT(all.size(), 40u);
  for (const KeyDecl* k : all) {
    EXPECT_FALSE(k->doc.empty()) << k->path;
    EXPECT_FALSE(k->sweepable && !k->numeric()) << k->path << ": only numbers sweep";
    // A numeric default the parser would refuse is a declaration bug.
    double d = 0;
    const std::string text(k->default_text);
    if (k->numeric() && !text.empty() && std::sscanf(text.c_str(), "%lf", &d) == 1 &&
        text.find_first_not_of("0123456789.-+e") == std::string::npos) {
      EXPECT_EQ(d, k->default_number) << k->path;
      EXPECT_TRUE(k->lo_open ? d > k->lo : d >= k->lo) << k->path;
      EXPECT_TRUE(k->hi_open ? d < k->hi : d <= k->hi) << k->path;
    }
    if (!k->choices.empty() && !default_string(*k).empty()) {
      EXPECT_NE(std::find(k->choices.begin(), k->choices.end(), default_string(*k)),
                k->choices.end())
          << k->path;
    }
  }
  // The structs take their defaults from the declarations.
  const Scenario s = parse_scenario(scenario(), "t.toml");
  EXPECT_EQ(s.plant.tau, keys::plant_tau.default_number);
  EXPECT_EQ(s.run.max_duration, keys::run_max_duration.default_number);
  EXPECT_EQ(s.identification.tests, keys::id_tests.default_number);
  EXPECT_EQ(s.plant.integration, default_string(keys::plant_integration));
}

TEST(ConfigScenarioKeys, FindKeyMatchesConcretePaths) {
  EXPECT_EQ(find_key({"plant", "tau"}), &keys::plant_tau);
  EXPECT_EQ(find_key({"arms[]", "swaps[]", "at"}), &keys::swap_at);
  EXPECT_EQ(find_key({"arms[3]", "swaps[0]", "at"}), &keys::swap_at);
  EXPECT_EQ(find_key({"constraint_sets", "CS.1", "u_max"}), &keys::cs_u_max);
  EXPECT_EQ(find_key({"controllers", "qpf", "strength"}), &keys::ctl_strength);
  EXPECT_EQ(find_key({"paper", "design", "svd", "mu_total"}), &keys::paper_design_fact);
  EXPECT_EQ(find_key({"controllers", "qpf", "alpha"}), nullptr);  // the controller's own
  EXPECT_EQ(find_key({"plant", "tua"}), nullptr);
  EXPECT_EQ(find_key({"plant"}), nullptr);
  EXPECT_EQ(find_key({"plant", "tau", "x"}), nullptr);
  // What --set may sweep.
  EXPECT_TRUE(find_key({"plant", "noise_variance"})->sweepable);
  EXPECT_FALSE(find_key({"run", "seed"})->sweepable);
  EXPECT_FALSE(find_key({"run", "wait_readers"})->sweepable);
  EXPECT_FALSE(find_key({"controllers", "svd", "strength"})->sweepable);
  EXPECT_FALSE(find_key({"paper", "sigma", "svd"})->sweepable);
}

TEST(ConfigScenarioKeys, DeclaredBoundsAndChoicesMakeTheMessages) {
  std::string what;
  EXPECT_EQ(refused(scenario("integration = \"rk4\"\n"), &what), "plant.integration");
  EXPECT_NE(what.find("must be \"full_state\" or \"modal\", got \"rk4\""), std::string::npos)
      << what;
  EXPECT_EQ(refused(scenario("", "[disturbance]\nrho = 1.0\n"), &what), "disturbance.rho");
  EXPECT_NE(what.find("must be in (-1, 1), got 1"), std::string::npos) << what;
  EXPECT_EQ(refused(scenario("", "[identification]\nalpha = -1.0\n"), &what),
            "identification.alpha");
  EXPECT_NE(what.find("must be >= 0 (0: largest allowed), got -1"), std::string::npos) << what;
  EXPECT_EQ(refused(scenario("", "[controllers.svd]\nstrength = 30\n"), &what),
            "controllers.svd.strength");
  EXPECT_NE(what.find("1..29 (the identifier writes with 30), got 30"), std::string::npos) << what;
  EXPECT_EQ(refused(scenario("", "[run]\nduration = 0.0\n"), &what), "run.duration");
  EXPECT_NE(what.find("must be > 0, got 0"), std::string::npos) << what;
}
