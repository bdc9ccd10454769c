// The plant's command guard (docs/PROTOCOL.md "Command guard") end to end: during a `cdlab run`
// an intruder on the run's domain and partition answers every Profile with the maximum
// ownership strength and controller_id "intruder". EXCLUSIVE ownership hands it the command
// instance (the real controller's samples no longer reach the plant), yet the plant applies
// none of its commands: it holds the input, counts the refusals, the run record has them in
// table `refused` and the summary of `cdlab run` says so.

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <climits>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/process/child_process.hpp"
#include "run_harness.hpp"

namespace fs = std::filesystem;
using cdlab::orchestrator::ChildProcess;
using namespace cdlab::test;
using namespace std::chrono_literals;

namespace {

/// (controller, count) rows of table refused for arm svd.
std::vector<std::pair<std::string, long long>> refused_rows(const fs::path& db) {
  std::vector<std::pair<std::string, long long>> rows;
  RunDb(db).each_row("SELECT controller, count FROM refused WHERE arm = 'svd'", {},
                     [&](sqlite3_stmt* st) {
                       rows.emplace_back(RunDb::column_text(st, 0), sqlite3_column_int64(st, 1));
                     });
  return rows;
}

constexpr double kIntruderValue = 0.875;  // every entry of every intruder command

}  // namespace

TEST(IntegrationCommandGuard, IntruderWithMaximumStrengthGetsNothingApplied) {
  const fs::path dir = fresh_dir("guard");
  const int domain = CDLAB_TEST_DOMAIN;
  const std::string partition = "guard-" + std::to_string(::getpid());
  // paper-5x5-table1 (given model, no identification run) with one SVD arm: 1000 samples.
  const std::string toml = table1_with(
      {.duration = 100.0,
       .arms = "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n"});
  ASSERT_FALSE(toml.empty());
  std::ofstream(dir / "guard.toml") << toml;

  // The intruder: a plain DDS program on the run's domain and partition.
  cdlab::dds::Participant p(domain, partition);
  cdlab::dds::Subscription<cdlab_msg_Profile> profiles(p);
  cdlab::dds::WaitSet ws(p);
  ws.attach(profiles.condition(), 1);

  ChildProcess run(
      "cdlab",
      {kBin + "/cdlab", "run", (dir / "guard.toml").string(), "--out", (dir / "run").string(),
       "--domain", std::to_string(domain), "--partition", partition},
      (dir / "cdlab.log").string());

  // Wait for the arm's Profiles (sample 100 or later), then answer every Profile for 300
  // samples' worth of Profiles with the strongest writer there can be.
  std::optional<cdlab::dds::Writer<cdlab_msg_ActuatorCommand>> intruder;
  cdlab::dds::Sample<cdlab_msg_ActuatorCommand> cmd;
  long long sent = 0;
  unsigned long long first_k = 0, last_k = 0;
  const auto deadline = std::chrono::steady_clock::now() + 180s;
  while (run.running() && std::chrono::steady_clock::now() < deadline) {
    ws.wait(20ms);
    bool done = false;
    while (profiles.take()) {
      const cdlab_msg_Profile& y = profiles.sample();
      if (!intruder && y.k >= 100 && !y.repeat) {
        intruder.emplace(p, INT32_MAX);
        cdlab::dds::assign_string(cmd->run_id, std::string(y.run_id != nullptr ? y.run_id : ""));
        cdlab::dds::assign_string(cmd->controller_id, "intruder");
        first_k = y.k;
      }
      if (!intruder) continue;
      cmd->k = y.k;
      cdlab::dds::assign(cmd->u, Eigen::VectorXd::Constant(y.y._length, kIntruderValue));
      intruder->write(cmd);
      ++sent;
      last_k = y.k;
      if (y.k >= first_k + 300) done = true;
    }
    if (done) break;
  }
  ASSERT_TRUE(intruder.has_value()) << "the arm never reached sample 100\n"
                                    << slurp(dir / "cdlab.log");
  ASSERT_GE(last_k, first_k + 300) << slurp(dir / "cdlab.log");
  // The intruder goes (its writer is deleted): ownership returns to the run's controller.
  intruder.reset();
  const auto rc = run.wait(std::chrono::seconds(180));
  ASSERT_TRUE(rc.has_value()) << slurp(dir / "cdlab.log");
  ASSERT_EQ(*rc, 0) << slurp(dir / "cdlab.log");
  std::printf("intruder sent %lld commands for samples %llu..%llu\n", sent, first_k, last_k);

  // 0 applied: no sample was applied from the intruder, none carries its command.
  const auto rows = applied_rows(dir / "run" / "run.sqlite", "svd");
  ASSERT_EQ(rows.size(), 1000u);
  long long held_for_intruder = 0;
  for (const auto& r : rows) {
    EXPECT_NE(r.controller, "intruder") << "sample " << r.k;
    bool is_intruders = !r.command.empty();
    for (double v : r.command) is_intruders = is_intruders && v == kIntruderValue;
    EXPECT_FALSE(is_intruders) << "sample " << r.k << " applied the intruder's command";
    if ((r.flags & cdlab_msg_APPLIED_REJECTED) != 0 &&
        r.reason.find("'intruder'") != std::string::npos) {
      ++held_for_intruder;
      EXPECT_TRUE(r.command.empty()) << "sample " << r.k;
    }
  }
  // While it owned the instance the plant held the input at (almost) every one of its
  // samples: the real controller's commands were hidden by ownership.
  EXPECT_GE(held_for_intruder, 250) << "samples held because of the intruder";

  // The count is recorded, per controller_id, and it counts what the intruder sent at most.
  const auto refused = refused_rows(dir / "run" / "run.sqlite");
  ASSERT_EQ(refused.size(), 1u);
  EXPECT_EQ(refused[0].first, "intruder");
  EXPECT_GE(refused[0].second, held_for_intruder);
  EXPECT_LE(refused[0].second, sent);
  // The run's controller itself was never refused, and drove the loop again afterwards.
  EXPECT_EQ(rows.back().controller, "svd");
  EXPECT_FALSE(rows.back().command.empty());

  const std::string log = slurp(dir / "cdlab.log");
  const std::string line =
      "plant refused " + std::to_string(refused[0].second) + " command(s) from 'intruder'";
  EXPECT_NE(log.find(line), std::string::npos) << log;
  EXPECT_NE(slurp(dir / "run" / "report.md").find(line), std::string::npos);
  fs::remove_all(dir);
}
