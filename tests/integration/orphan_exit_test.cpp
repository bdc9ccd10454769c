// After kill -9 of `cdlab run`, the components it started end by themselves (--parent-pid:
// the parent-death SIGTERM, docs/PROTOCOL.md "Phases of a run" 4). This measures how long
// each of them takes, per process, from the kill to its exit (its /proc entry gone or a
// zombie), over several trials, and prints the numbers ("[ measured ]" lines; the figures in
// bench/README.md "Orphan exit" come from them). The goal is 0.5 s; the assertion allows
// kOrphanAllowed so a loaded CI machine does not fail it, the printed numbers tell the truth.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "cdlab/process/child_process.hpp"
#include "run_harness.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace cdlab::test;
using namespace std::chrono_literals;

namespace {

const int kDomain = CDLAB_TEST_DOMAIN;
constexpr int kTrials = 3;
constexpr double kOrphanGoal = 0.5;     // seconds
constexpr double kOrphanAllowed = 1.5;  // seconds, under load

/// Every "cdlab: started NAME (pid N)" of a `cdlab run` log.
std::map<std::string, pid_t> started(const std::string& log) {
  std::map<std::string, pid_t> out;
  const std::string key = "cdlab: started ";
  for (auto at = log.find(key); at != std::string::npos; at = log.find(key, at + 1)) {
    const auto name_end = log.find(" (pid ", at);
    if (name_end == std::string::npos) break;
    const std::string name = log.substr(at + key.size(), name_end - at - key.size());
    out[name] = started_pid(log, name);
  }
  return out;
}

/// The process is gone: no /proc entry, or a zombie (exited, not yet reaped by init).
bool gone(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  if (!in) return true;
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto paren = stat.rfind(')');
  return paren == std::string::npos || paren + 2 >= stat.size() || stat[paren + 2] == 'Z' ||
         stat[paren + 2] == 'X';
}

}  // namespace

TEST(OrphanExit, ComponentsEndSoonAfterTheOrchestratorIsKilled) {
  const std::string toml = table1_with({.duration = 100000.0});
  ASSERT_FALSE(toml.empty());
  double worst = 0;
  std::vector<double> all;
  for (int trial = 0; trial < kTrials; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const fs::path dir = fresh_dir("orphan-" + std::to_string(trial), "supervision");
    const fs::path scenario = write_file(dir / "long.toml", toml);
    const int domain = kDomain;  // the trials one after another: each ends with none left
    auto run = start_cdlab({"run", scenario.string(), "--out", (dir / "run").string(), "--domain",
                            std::to_string(domain)},
                           dir / "cdlab.log");
    ASSERT_TRUE(wait_for_text(dir / "cdlab.log", "arm svd", 60s, run.get()))
        << slurp(dir / "cdlab.log");
    std::this_thread::sleep_for(500ms);  // the arm runs: samples in flight everywhere
    const auto children = started(slurp(dir / "cdlab.log"));
    ASSERT_GE(children.size(), 3u) << slurp(dir / "cdlab.log");
    for (const auto& [name, pid] : children) ASSERT_GT(pid, 0) << name;

    run->signal(SIGKILL);
    const auto killed = Clock::now();
    std::map<std::string, double> exit_s;
    while (exit_s.size() < children.size() && Clock::now() - killed < 10s) {
      for (const auto& [name, pid] : children)
        if (!exit_s.count(name) && gone(pid))
          exit_s[name] = std::chrono::duration<double>(Clock::now() - killed).count();
      std::this_thread::sleep_for(2ms);
    }
    (void)run->wait(5s);
    std::string line;
    for (const auto& [name, pid] : children) {
      const auto it = exit_s.find(name);
      EXPECT_NE(it, exit_s.end()) << name << " (pid " << pid << ") outlived the kill by 10 s";
      if (it == exit_s.end()) {
        ::kill(pid, SIGKILL);
        continue;
      }
      char buf[64];
      std::snprintf(buf, sizeof buf, " %s %.0f ms", name.c_str(), it->second * 1000);
      line += buf;
      worst = std::max(worst, it->second);
      all.push_back(it->second);
    }
    std::printf("[ measured ] kill -9 of cdlab run, trial %d: components exited after%s\n",
                trial + 1, line.c_str());
    EXPECT_FALSE(any_process_on_domain(domain)) << "a process of domain " << domain << " is left";
    if (!testing::Test::HasFailure()) fs::remove_all(dir);
  }
  std::sort(all.begin(), all.end());
  if (!all.empty())
    std::printf(
        "[ measured ] orphan exit over %d trials: median %.0f ms, worst %.0f ms (goal %.0f ms, "
        "allowed %.0f ms)\n",
        kTrials, all[all.size() / 2] * 1000, worst * 1000, kOrphanGoal * 1000,
        kOrphanAllowed * 1000);
  EXPECT_LE(worst, kOrphanAllowed);
}
