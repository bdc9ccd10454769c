#include <gtest/gtest.h>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/pseudo_svd.hpp"

using namespace cdlab::config;

TEST(ConfigScenario, ShippedScenariosLoadWithDesignNumbers) {
  const Scenario a = load_scenario("paper-5x5");
  EXPECT_EQ(a.plant.n, 5);
  EXPECT_DOUBLE_EQ(a.plant.noise_variance, 0.04);
  EXPECT_DOUBLE_EQ(a.disturbance.rho, 0.8);
  EXPECT_DOUBLE_EQ(a.disturbance.sigma, 0.12);
  EXPECT_EQ(a.run.arms.size(), 3u);
  EXPECT_DOUBLE_EQ(a.constraint_set("CS-2").u_max, 10.0);
  const Scenario b = load_scenario("blown-film-45");
  EXPECT_EQ(b.plant.n, 45);
  ASSERT_EQ(b.plant.parameters.size(), 7);
  for (int j = 0; j < 7; ++j)
    EXPECT_NEAR(b.plant.parameters(j), std::exp(-(j * j) / 8.0), 1e-15);
  EXPECT_EQ(b.identification.actuators, (std::vector<int>{0, 15, 30}));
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
  EXPECT_NO_THROW(parse_scenario(base(), "test.toml"));
  expect_error(base() + "tua = 1.0\n", "plant.tua");
  expect_error(R"([scenario]
name = "t"
[plant]
n = -3
parameters = [1.0]
)", "plant.n");
  expect_error(base() + "tau = -1.0\n", "plant.tau");
  expect_error(base() + "tau = \"one\"\n", "plant.tau");
  expect_error(base() + "[disturbance]\nrho = 1.5\n", "disturbance.rho");
  expect_error(base() + "[identification]\nactuators = [7]\n", "identification.actuators[0]");
  expect_error(base() + "[[arms]]\ncontroller = \"pid\"\n", "arms[0].controller");
  expect_error(base() + "[[arms]]\ncontroller = \"svd\"\nconstraint_set = \"CS-9\"\n",
               "arms[0].constraint_set");
  expect_error(base() + "[constraint_sets.X]\nu_min = 1.0\nu_max = -1.0\nbend_limit = 1.0\n",
               "constraint_sets.X");
  expect_error("[scenario\nname = 1", "test.toml");
}
