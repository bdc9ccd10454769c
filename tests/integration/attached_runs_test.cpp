// Two `cdlab run --attach` in a row with the same components, started by hand (a compose
// file or a multi-host set-up, docs/MULTIHOST.md): every component returns to a state that
// is no run's at the end of each run (plant and identifier idle, controllers standby), so the
// second run is not refused ("component identifier is in run ... (state armed)") and both
// succeed. paper-5x5 identifies its model with bump tests (the identifier builds a plan at
// every arm's RESET too), shortened to one short arm.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/process/child_process.hpp"
#include "run_harness.hpp"

namespace fs = std::filesystem;
using cdlab::orchestrator::ChildProcess;
using namespace cdlab::test;

namespace {

const int kDomain = CDLAB_TEST_DOMAIN;

/// paper-5x5 with its [run] and [[arms]] replaced by one short svd arm.
std::string short_paper_5x5() {
  const std::string toml = shipped_scenario("paper-5x5");
  const auto run_at = toml.find("\n[run]");
  if (run_at == std::string::npos) return {};
  return toml.substr(0, run_at + 1) +
         "[run]\nmin_duration = 2.0\nmax_duration = 4.0\nsettle_window = 1.0\n"
         "settle_tolerance = 0.01\nclosed_loop_noise = false\nseed = 1\n\n"
         "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n";
}

/// The state word of each component in `cdlab status` (its lines "ID STATE ...").
std::map<std::string, std::string> states(const std::string& status,
                                          const std::vector<std::string>& ids) {
  std::map<std::string, std::string> out;
  std::istringstream lines(status);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string id, state;
    words >> id >> state;
    for (const auto& want : ids)
      if (id == want) out[id] = state;
  }
  return out;
}

}  // namespace

TEST(AttachedRuns, TwoAttachedRunsInARowBothSucceedAndTheComponentsGoIdleBetween) {
  const fs::path dir = fresh_dir("attached-runs");
  const std::string domain = std::to_string(kDomain);
  const std::string partition = "attached-runs-" + std::to_string(::getpid());
  const std::string toml = short_paper_5x5();
  ASSERT_FALSE(toml.empty()) << "paper-5x5 has no [run] table any more";
  const fs::path scenario = write_file(dir / "short.toml", toml);
  const auto s = cdlab::config::load_scenario(scenario.string());

  std::vector<std::unique_ptr<ChildProcess>> nodes;
  const auto start = [&](const std::string& id, std::vector<std::string> argv) {
    argv.insert(argv.end(), {"--domain", domain, "--partition", partition});
    nodes.push_back(std::make_unique<ChildProcess>(id, argv, (dir / (id + ".log")).string()));
  };
  start("plant", {kBin + "/cdlab-plant"});
  start("identifier", {kBin + "/cdlab-identifier"});
  std::vector<std::string> ids = {"plant", "identifier"};
  for (const auto& [name, spec] : s.controllers) {
    start(name, {kBin + "/cdlab-controller", "--controller", spec.kind, "--id", name, "--strength",
                 std::to_string(spec.strength)});
    ids.push_back(name);
  }

  for (int run = 1; run <= 2; ++run) {
    SCOPED_TRACE("run " + std::to_string(run));
    const std::string n = std::to_string(run);
    ASSERT_EQ(
        run_cdlab({"run", scenario.string(), "--attach", "--out", (dir / ("run" + n)).string(),
                   "--domain", domain, "--partition", partition},
                  dir / ("cdlab" + n + ".log"), 300),
        0)
        << slurp(dir / ("cdlab" + n + ".log"));
    for (auto& c : nodes) ASSERT_TRUE(c->running()) << c->name() << " exited after run " << n;
    // Between the runs: every component is in no run's busy state.
    ASSERT_EQ(run_cdlab({"status", "--domain", domain, "--partition", partition, "--listen", "1"},
                        dir / ("status" + n + ".log"), 30),
              0)
        << slurp(dir / ("status" + n + ".log"));
    const std::string status = slurp(dir / ("status" + n + ".log"));
    const auto seen = states(status, ids);
    for (const auto& id : ids) {
      ASSERT_TRUE(seen.count(id)) << id << " missing in\n" << status;
      const std::string& st = seen.at(id);
      if (id == "plant" || id == "identifier")
        EXPECT_EQ(st, "idle") << id << "\n" << status;
      else
        EXPECT_TRUE(st == "standby" || st == "idle") << id << " is " << st << "\n" << status;
    }
  }
  nodes.clear();
  fs::remove_all(dir);
}
