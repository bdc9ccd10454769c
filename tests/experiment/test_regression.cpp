// Refactoring guard: the in-process experiment (and through the DDS-vs-in-process tests, the
// DDS path) gives exactly the numbers of the release before the controller plug-in refactor.
// The values were recorded with `cdlab montecarlo SCENARIO --runs 1` (seed 1) at commit
// 4c20419, before controllers became plug-ins; any change to them must be explained, not
// re-recorded silently. They are our own numbers, not the paper's (those are compared with
// tolerances in the orchestrator tests).
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"

namespace {

using namespace cdlab;

void expect_arms(const std::string& scenario, const std::map<std::string, double>& want) {
  const auto s = config::load_scenario(scenario);
  const auto res = experiment::run_in_process(s, 1, false);
  int checked = 0;
  for (const auto& a : res.arms) {
    const auto it = want.find(a.name);
    if (it == want.end()) continue;  // an arm added after the recording
    EXPECT_EQ(a.sigma_final, it->second) << scenario << " arm " << a.name;
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<int>(want.size())) << scenario;
}

TEST(ExperimentRegression, Paper5x5Table1Seed1BitIdentical) {
  expect_arms("paper-5x5-table1", {{"svd", 0.025334162682363076},
                                   {"qpf-cs1", 0.03467362537873553},
                                   {"qpf-cs2", 0.07328665371908022}});
}

TEST(ExperimentRegression, Paper5x5Seed1BitIdentical) {
  expect_arms("paper-5x5", {{"svd", 0.025334162682363073},
                            {"qpf-cs1", 0.034642803158025766},
                            {"qpf-cs2", 0.0732358603712997}});
}

TEST(ExperimentRegression, BlownFilm45Seed1BitIdentical) {
  expect_arms("blown-film-45", {{"svd", 0.05650076541482764},
                                {"qpf-cs1", 0.05023350885969215},
                                {"qpf-cs2", 0.038781646110483646}});
}

}  // namespace
