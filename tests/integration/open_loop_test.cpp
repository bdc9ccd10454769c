// A stranger on the run's domain and partition answers every Profile (maximum ownership
// strength, controller_id "stranger"); the guard refuses every one of its commands. Whether an
// input is then held or the run's controller's command applied is a race (see below), so the
// run either never closes its loop (docs/DESIGN.md §10 "Failed arms": `cdlab run` writes the
// folder, names the arm as failed, never the winner, and exits 1) or closes it (exit 0, no
// failed arm); in both the verdict must agree with the record and the refused source with its
// count must be reported. The run's seed is 2^64 - 1: the record keeps
// it as given and `cdlab report` shows it.

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <climits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/process/child_process.hpp"
#include "run_harness.hpp"

namespace fs = std::filesystem;
using cdlab::orchestrator::ChildProcess;
using namespace cdlab::test;
using namespace std::chrono_literals;

TEST(IntegrationOpenLoop, StrangerIsReportedAndTheVerdictAgreesWithTheRecord) {
  const fs::path dir = fresh_dir("open-loop");
  const int domain = CDLAB_TEST_DOMAIN;
  const std::string partition = "open-loop-" + std::to_string(::getpid());
  const std::string seed = "18446744073709551615";
  // paper-5x5-table1 (given model: no identification) with one SVD arm of at most 200 samples.
  const std::string toml = table1_with(
      {.duration = 20.0,
       .settle_window = 5.0,
       .arms = "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n"});
  ASSERT_FALSE(toml.empty());
  std::ofstream(dir / "open.toml") << toml;

  cdlab::dds::Participant p(domain, partition);
  cdlab::dds::Subscription<cdlab_msg_Profile> profiles(p);
  // The run's Controls name its run id (the command instance's key) before the plant's first
  // sample: the stranger writes that instance from then on, so it owns it at the plant's
  // reader before the run's controller writes its first command.
  cdlab::dds::Subscription<cdlab_msg_Control> controls(p);
  cdlab::dds::WaitSet ws(p);
  ws.attach(profiles.condition(), 1);
  cdlab::dds::Writer<cdlab_msg_ActuatorCommand> stranger(p, INT32_MAX);
  cdlab::dds::Sample<cdlab_msg_ActuatorCommand> cmd;
  cdlab::dds::assign_string(cmd->controller_id, "stranger");

  ChildProcess run(
      "cdlab",
      {kBin + "/cdlab", "run", (dir / "open.toml").string(), "--out", (dir / "run").string(),
       "--domain", std::to_string(domain), "--partition", partition, "--seed", seed},
      (dir / "cdlab.log").string());
  // Until the first Profile: commands for sample 0 of the run, as soon as a Control names the
  // run (the guard refuses them), which make the stranger the instance's owner at the plant's
  // reader before sample 0. Then: an answer to every Profile, in the run, for its sample.
  bool answering = false;
  long long sent = 0;
  std::string run_id;
  const auto deadline = std::chrono::steady_clock::now() + 180s;
  while (run.running() && std::chrono::steady_clock::now() < deadline) {
    ws.wait(10ms);
    while (controls.take()) {
      const cdlab_msg_Control& c = controls.sample();
      if (run_id.empty() && c.run_id != nullptr && c.run_id[0] != '\0') run_id = c.run_id;
    }
    if (!answering && !run_id.empty()) {
      cdlab::dds::assign_string(cmd->run_id, run_id);
      cmd->k = 0;
      cdlab::dds::assign(cmd->u, Eigen::VectorXd::Zero(5));
      stranger.write(cmd);
    }
    while (profiles.take()) {
      const cdlab_msg_Profile& y = profiles.sample();
      answering = true;
      cdlab::dds::assign_string(cmd->run_id, std::string(y.run_id != nullptr ? y.run_id : ""));
      cmd->k = y.k;
      cdlab::dds::assign(cmd->u, Eigen::VectorXd::Constant(y.y._length, 0.5));
      stranger.write(cmd);
      ++sent;
    }
  }
  const auto rc = run.wait(std::chrono::seconds(60));
  const std::string log = slurp(dir / "cdlab.log");
  ASSERT_TRUE(rc.has_value()) << log;
  ASSERT_GT(sent, 0) << log;

  // Whether the stranger's command or the controller's reaches the plant first for a sample is
  // a race between two processes (measured: on some runs every input was held, on others the
  // controller's commands were applied throughout). Either way the verdict must agree with the
  // record, and the refused source must be reported.
  const auto rows = applied_rows(dir / "run" / "run.sqlite", "svd");
  ASSERT_FALSE(rows.empty()) << log;
  long long held = 0;
  for (const auto& r : rows) held += r.command.empty() ? 1 : 0;
  const bool open_loop = held == static_cast<long long>(rows.size());
  std::printf("[ measured ] %lld of %zu inputs held (%s)\n", held, rows.size(),
              open_loop ? "open loop" : "closed loop");
  const std::string report = slurp(dir / "run" / "report.md");
  const auto summary = nlohmann::json::parse(slurp(dir / "run" / "summary.json"));
  EXPECT_NE(report.find("**Refused commands**"), std::string::npos) << report;
  EXPECT_NE(report.find("command(s) from 'stranger'"), std::string::npos) << report;
  ASSERT_TRUE(summary.contains("refused_commands")) << summary.dump();
  EXPECT_NE(summary["refused_commands"][0].get<std::string>().find("'stranger'"),
            std::string::npos);
  if (open_loop) {
    EXPECT_EQ(*rc, 1) << log;
    EXPECT_NE(log.find("cdlab run: FAILED: " + std::string("paper-5x5-table1") +
                       ": arm svd never closed the loop: none of its "),
              std::string::npos)
        << log;
    EXPECT_NE(log.find("OPEN LOOP"), std::string::npos) << log;
    EXPECT_NE(report.find("- **Failed: arm svd** never closed the loop"), std::string::npos)
        << report;
    EXPECT_NE(report.find("- **No winner:**"), std::string::npos) << report;
    EXPECT_EQ(report.find("**Winner:"), std::string::npos) << report;
    EXPECT_EQ(report.find("Every arm settled"), std::string::npos) << report;
    ASSERT_TRUE(summary.contains("failed_arms")) << summary.dump();
    EXPECT_EQ(summary["failed_arms"][0]["arm"], "svd");
  } else {
    EXPECT_EQ(*rc, 0) << log;
    EXPECT_EQ(log.find("OPEN LOOP"), std::string::npos) << log;
    EXPECT_EQ(report.find("never closed the loop"), std::string::npos) << report;
    EXPECT_FALSE(summary.contains("failed_arms")) << summary.dump();
  }

  // The seed as given, in the record and in `cdlab report`'s folder.
  std::string stored;
  RunDb(dir / "run" / "run.sqlite").each_row("SELECT seed FROM run", {}, [&](sqlite3_stmt* st) {
    stored = RunDb::column_text(st, 0);
  });
  EXPECT_EQ(stored, seed);
  ChildProcess again(
      "cdlab report",
      {kBin + "/cdlab", "report", (dir / "run").string(), "--out", (dir / "again").string()},
      (dir / "report.log").string());
  const auto rc2 = again.wait(std::chrono::seconds(60));
  ASSERT_TRUE(rc2.has_value());
  EXPECT_EQ(*rc2, 0) << slurp(dir / "report.log");
  EXPECT_NE(slurp(dir / "report.log").find("(seed " + seed + ")"), std::string::npos)
      << slurp(dir / "report.log");
  const std::string again_md = slurp(dir / "again" / "report.md");
  EXPECT_NE(again_md.find("Seed " + seed + " "), std::string::npos);
  EXPECT_EQ(again_md.find("- **Failed: arm svd** never closed the loop") != std::string::npos,
            open_loop);
  EXPECT_EQ(slurp(dir / "again" / "summary.json"), slurp(dir / "run" / "summary.json"));
  fs::remove_all(dir);
}
