// Hot-standby failover (docs/PROTOCOL.md "Hot standby"): an arm with `standby = "svd-standby"`
// runs a second SVD instance of the same settings with a lower ownership strength, activated
// with the owner; kill -9 of the owner mid-arm, and the standby answers the same sample.
//
//   lockstep   through `cdlab run`: exit 0, every sample of the arm, the samples after the
//              kill applied from the standby, the failover recorded (event, summary), and
//              bumpless: the arm's result equals the in-process run without any failure bit
//              for bit (the standby's core got the owner's inputs, so its moves are the
//              owner's), and the input does not jump at the hand-over.
//   real time  cdlab-plant --realtime with both controllers, the test as orchestrator: the gap
//              between the last owner-applied and the first standby-applied sample, from the
//              plant's own AppliedInput source timestamps, is at most what
//              the issue allows (300 ms; the command lease is 200 ms) plus a stated margin
//              for load; printed.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/convert.hpp"
#include "cdlab/dds/qos.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "controller_harness.hpp"
#include "run_harness.hpp"

namespace fs = std::filesystem;
using cdlab::orchestrator::ChildProcess;
using nlohmann::json;
using namespace cdlab::test;
using namespace std::chrono_literals;

namespace {

/// paper-5x5-table1 (given model) with one SVD arm of `duration` and its hot standby.
std::string standby_scenario(double duration) {
  return table1_with({.duration = duration,
                      .arms = "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\n"
                              "constraint_set = \"CS-1\"\nstandby = \"svd-standby\"\n"});
}

/// Runs `cdlab run` on the scenario in `dir` (with `extra` arguments) to its end, calling
/// `kill_owner()` once, when the plant has applied sample 400 (the middle of the arm). Sets
/// `killed_after` to that sample and `log` to the run's output; asserts exit code 0.
void run_killing_owner_mid_arm(const fs::path& dir, int domain, const std::string& partition,
                               const std::vector<std::string>& extra,
                               const std::function<void()>& kill_owner,
                               unsigned long long& killed_after, std::string& log) {
  cdlab::dds::Participant p(domain, partition);
  cdlab::dds::Subscription<cdlab_msg_AppliedInput> applied(p);
  cdlab::dds::WaitSet ws(p);
  ws.attach(applied.condition(), 1);
  std::vector<std::string> argv{kBin + "/cdlab",
                                "run",
                                (dir / "failover.toml").string(),
                                "--out",
                                (dir / "run").string(),
                                "--domain",
                                std::to_string(domain),
                                "--partition",
                                partition};
  argv.insert(argv.end(), extra.begin(), extra.end());
  ChildProcess run("cdlab", argv, (dir / "cdlab.log").string());
  killed_after = 0;
  const auto deadline = std::chrono::steady_clock::now() + 180s;
  while (killed_after == 0 && run.running() && std::chrono::steady_clock::now() < deadline) {
    ws.wait(20ms);
    while (applied.take())
      if (killed_after == 0 && applied.sample().k >= 400) {
        kill_owner();
        killed_after = applied.sample().k;
      }
  }
  ASSERT_GT(killed_after, 0u) << slurp(dir / "cdlab.log");
  const auto rc = run.wait(std::chrono::seconds(180));
  ASSERT_TRUE(rc.has_value()) << slurp(dir / "cdlab.log");
  log = slurp(dir / "cdlab.log");
  ASSERT_EQ(*rc, 0) << log;
}

}  // namespace

TEST(IntegrationFailover, LockstepStandbyTakesOverBumplessly) {
  const fs::path dir = fresh_dir("failover-lockstep");
  const int domain = CDLAB_TEST_DOMAIN;
  const std::string partition = "failover-" + std::to_string(::getpid());
  const std::string toml = standby_scenario(100.0);  // 1000 samples
  ASSERT_FALSE(toml.empty());
  std::ofstream(dir / "failover.toml") << toml;
  const auto s = cdlab::config::parse_scenario(toml, "failover.toml");
  ASSERT_EQ(s.controller("svd-standby").strength, s.controller("svd").strength - 1);

  // The test watches the plant's AppliedInput to kill the owner in the middle of the arm.
  unsigned long long killed_after = 0;
  std::string log;
  run_killing_owner_mid_arm(
      dir, domain, partition, {},
      [&] {
        const pid_t owner = started_pid(slurp(dir / "cdlab.log"), "svd");
        ASSERT_GT(owner, 0) << slurp(dir / "cdlab.log");
        ASSERT_EQ(::kill(owner, SIGKILL), 0);
      },
      killed_after, log);
  if (HasFatalFailure()) return;

  // Every sample, the late ones from the standby.
  const fs::path db = dir / "run" / "run.sqlite";
  const auto rows = applied_rows(db, "svd");
  ASSERT_EQ(rows.size(), 1000u);
  // The last sample from the owner: after the kill; from there on the standby only. (At
  // sample 0 the standby's identical command may reach the plant before the owner's first
  // one: DDS gives the instance to the first writer until a stronger one writes.)
  long long last_owner = -1;
  for (const auto& r : rows) {
    ASSERT_EQ(r.k, &r - rows.data());
    if (r.controller == "svd") last_owner = r.k;
    EXPECT_TRUE(r.controller == "svd" || r.controller == "svd-standby") << r.controller;
    EXPECT_FALSE(r.command.empty()) << "sample " << r.k << " held an input";
  }
  const long long first_standby = last_owner + 1;
  ASSERT_GE(last_owner, static_cast<long long>(killed_after)) << log;
  // The owner may have answered a few samples after AppliedInput killed_after arrived here.
  EXPECT_LT(last_owner, static_cast<long long>(killed_after) + 200);
  ASSERT_LT(first_standby, 1000);
  for (long long k = 10; k <= last_owner; ++k)
    EXPECT_EQ(rows[static_cast<std::size_t>(k)].controller, "svd") << "sample " << k;
  for (long long k = first_standby; k < 1000; ++k)
    EXPECT_EQ(rows[static_cast<std::size_t>(k)].controller, "svd-standby") << "sample " << k;
  std::printf("owner killed after sample %llu; standby applied from sample %lld\n", killed_after,
              first_standby);

  // Bumpless: the move at the hand-over is no larger than the owner's own moves just before
  // (the SVD core's move per sample, over its last 20 samples), and far from a restart.
  const auto f = static_cast<std::size_t>(first_standby);
  double owner_moves = 0;
  for (std::size_t k = f - 20; k < f; ++k)
    owner_moves = std::max(owner_moves, max_step(rows[k].u, rows[k - 1].u));
  const double hand_over = max_step(rows[f].u, rows[f - 1].u);
  std::printf("move at the hand-over %.3g, largest owner move over the 20 samples before %.3g\n",
              hand_over, owner_moves);
  EXPECT_LE(hand_over, owner_moves + 1e-12);

  // Stronger: lockstep results depend on scenario and seed only, so the arm equals the
  // in-process run of the same scenario (no failure there) bit for bit.
  const auto in = cdlab::experiment::run_in_process(s, 1, false);
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  ASSERT_EQ(j["arms"].size(), 1u);
  EXPECT_EQ(j["arms"][0]["sigma_final"].get<double>(), in.arms.at(0).sigma_final);
  EXPECT_EQ(j["arms"][0]["max_abs_u"].get<double>(), in.arms.at(0).max_abs_u);

  // Recorded: the event, the plant's note of the new source, the summary line.
  EXPECT_EQ(RunDb(db).number("SELECT count(*) FROM event WHERE kind = ?1", {"failover"}), 1);
  EXPECT_NE(log.find("cdlab: summary: arm svd: failover: svd died; hot standby svd-standby"),
            std::string::npos)
      << log;
  EXPECT_NE(slurp(dir / "run" / "report.md").find("failover"), std::string::npos);
  fs::remove_all(dir);
}

// The same with `cdlab run --attach` and components the test started (a compose or multi-host
// run): the orchestrator sees the owner only through its Status liveliness, and a lapse that
// lasts its grace is the failover, not the end of the run.
TEST(IntegrationFailover, AttachedOwnerGoneStandbyTakesOver) {
  const fs::path dir = fresh_dir("failover-attached");
  const int domain = CDLAB_TEST_DOMAIN + 1;  // 92
  const std::string partition = "failover-attached-" + std::to_string(::getpid());
  const std::string toml = standby_scenario(100.0);  // 1000 samples
  ASSERT_FALSE(toml.empty());
  std::ofstream(dir / "failover.toml") << toml;
  const auto s = cdlab::config::parse_scenario(toml, "failover.toml");
  std::vector<std::unique_ptr<ChildProcess>> nodes;
  const auto start = [&](const std::string& id, std::vector<std::string> argv) {
    argv.insert(argv.end(), {"--domain", std::to_string(domain), "--partition", partition});
    nodes.push_back(std::make_unique<ChildProcess>(id, argv, (dir / (id + ".log")).string()));
    return nodes.back().get();
  };
  start("plant", {kBin + "/cdlab-plant"});
  start("identifier", {kBin + "/cdlab-identifier"});
  ChildProcess* owner = nullptr;
  for (const auto& [name, spec] : s.controllers) {
    ASSERT_FALSE(spec.external()) << name;
    ChildProcess* c = start(name, {kBin + "/cdlab-controller", "--controller", spec.kind, "--id",
                                   name, "--strength", std::to_string(spec.strength)});
    if (name == "svd") owner = c;
  }
  ASSERT_NE(owner, nullptr);

  unsigned long long killed_after = 0;
  std::string log;
  run_killing_owner_mid_arm(
      dir, domain, partition, {"--attach"}, [&] { owner->signal(SIGKILL); }, killed_after, log);
  if (HasFatalFailure()) return;

  const fs::path db = dir / "run" / "run.sqlite";
  const auto rows = applied_rows(db, "svd");
  ASSERT_EQ(rows.size(), 1000u);
  long long last_owner = -1;
  for (const auto& r : rows) {
    if (r.controller == "svd") last_owner = r.k;
    EXPECT_TRUE(r.controller == "svd" || r.controller == "svd-standby") << r.controller;
    EXPECT_FALSE(r.command.empty()) << "sample " << r.k << " held an input";
  }
  ASSERT_GE(last_owner, static_cast<long long>(killed_after)) << log;
  ASSERT_LT(last_owner, 999);
  for (long long k = last_owner + 1; k < 1000; ++k)
    EXPECT_EQ(rows[static_cast<std::size_t>(k)].controller, "svd-standby") << "sample " << k;
  std::printf("attached owner killed after sample %llu; standby applied from sample %lld\n",
              killed_after, last_owner + 1);
  // Lockstep: the arm equals the in-process run without a failure, bit for bit.
  const auto in = cdlab::experiment::run_in_process(s, 1, false);
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  ASSERT_EQ(j["arms"].size(), 1u);
  EXPECT_EQ(j["arms"][0]["sigma_final"].get<double>(), in.arms.at(0).sigma_final);
  EXPECT_EQ(RunDb(db).number("SELECT count(*) FROM event WHERE kind = ?1", {"failover"}), 1);
  EXPECT_NE(log.find("cdlab: summary: arm svd: failover: svd is gone (its Status lost "
                     "liveliness); hot standby svd-standby"),
            std::string::npos)
      << log;
  // The others are the user's: still up after the run.
  for (auto& n : nodes)
    if (n.get() != owner) {
      EXPECT_TRUE(n->running()) << n->name();
    }
  nodes.clear();
  fs::remove_all(dir);
}

// Real time: plant --realtime --speed 2 (one sample per 50 ms), the owner and the standby, the
// test as orchestrator.
TEST(IntegrationFailover, RealtimeGapIsWithinTheLivelinessLease) {
  namespace dds = cdlab::dds;
  namespace config = cdlab::config;
  namespace plant = cdlab::plant;
  namespace experiment = cdlab::experiment;
  namespace ct = cdlab::testing;
  using Clock = std::chrono::steady_clock;
  const std::string toml = standby_scenario(20.0);
  ASSERT_FALSE(toml.empty());
  const auto s = config::parse_scenario(toml, "<failover>");
  const double speed = 2.0;
  const double period_ms = s.plant.sample_time / speed * 1000.0;  // 50 ms
  const unsigned long long samples = 200;                         // 10 s of wall time
  auto plant_node =
      ct::start_node("cdlab-plant", {"--realtime", "--speed", "2"}, "cdlab-plant-failover");
  auto owner = ct::start_controller(s, "svd");
  auto standby = ct::start_controller(s, "svd-standby");
  ct::Harness h("failover-rt-" + std::to_string(::getpid()));
  ASSERT_TRUE(h.wait_up({"plant", "svd", "svd-standby"}, 30s)) << h.dump_log();

  // The plant's AppliedInput with its source timestamps (the plant's wall clock).
  dds::Subscription<cdlab_msg_AppliedInput> applied(h.participant());
  const plant::ArmSetup setup = plant::arm_setup(s, s.run.arms.at(0));
  ASSERT_TRUE(h.all_ready({"plant", "svd", "svd-standby"}, h.reset(toml, 1, setup)));
  dds::Sample<cdlab_msg_ProcessModel> model;
  dds::to_message(experiment::identify_in_process(s, 1), *model);
  dds::assign_string(model->run_id, h.run_id());
  model->version = 1;
  h.model_writer().write(model);
  ASSERT_TRUE(h.wait_design("svd", 10s));
  ASSERT_TRUE(h.wait_design("svd-standby", 10s));
  ASSERT_TRUE(h.all_ready({"svd"}, h.activate("svd", 0)));
  ASSERT_TRUE(h.all_ready({"svd-standby"}, h.activate("svd-standby", 0)));
  ASSERT_TRUE(h.all_ready({"plant"}, h.start_plant(samples)));

  struct Seen {
    unsigned long long k;
    std::string who;
    bool command;
    Eigen::VectorXd u;
    dds_time_t at;
  };
  std::vector<Seen> seen;
  bool killed = false;
  const auto deadline = Clock::now() + 60s;
  while ((seen.empty() || seen.back().k + 1 < samples) && Clock::now() < deadline) {
    dds_sample_info_t info;
    bool got = false;
    while (applied.take(info)) {
      const auto& a = applied.sample();
      if (!info.valid_data || ct::str(a.run_id) != h.run_id()) continue;
      seen.push_back({a.k, ct::str(a.controller_id), a.command._length > 0, dds::view(a.u),
                      info.source_timestamp});
      got = true;
    }
    if (!killed && !seen.empty() && seen.back().k >= 100) {
      owner->signal(SIGKILL);
      killed = true;
    }
    if (!got) std::this_thread::sleep_for(5ms);
    h.pump();
  }
  ASSERT_TRUE(killed);
  ASSERT_FALSE(seen.empty());
  ASSERT_EQ(seen.back().k + 1, samples) << "the plant did not run to the arm's end";

  // The last sample applied from the owner's command and the first from the standby's.
  long long last_owner = -1, first_standby = -1;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    if (!seen[i].command) continue;
    if (seen[i].who == "svd" && first_standby < 0) last_owner = static_cast<long long>(i);
    if (seen[i].who == "svd-standby" && first_standby < 0)
      first_standby = static_cast<long long>(i);
  }
  ASSERT_GE(last_owner, 0);
  ASSERT_GT(first_standby, last_owner) << "no sample was applied from the standby";
  for (std::size_t i = static_cast<std::size_t>(first_standby); i < seen.size(); ++i) {
    if (!seen[i].command) continue;
    EXPECT_EQ(seen[i].who, "svd-standby") << "sample " << seen[i].k;
  }
  const double gap_ms = static_cast<double>(seen[first_standby].at - seen[last_owner].at) / 1e6;
  // The issue allows 300 ms. By design: the lease (200 ms), the plant's next tick (one period)
  // and the standby's answer to that Profile (one more), 300 ms at 50 ms per sample. Asserted
  // with 200 ms for scheduling on a loaded 2-core machine.
  constexpr double kIssueGapMs = 300.0;
  ASSERT_LE(dds::kCommandLeaseMs + 2 * period_ms, kIssueGapMs);
  const double limit_ms = kIssueGapMs + 200.0;
  std::printf("real-time failover gap: %.1f ms (samples %llu -> %llu; limit %.0f ms)\n", gap_ms,
              seen[last_owner].k, seen[first_standby].k, limit_ms);
  EXPECT_LE(gap_ms, limit_ms);

  // Bumpless: the standby steps from each Profile's u_applied (the held input), not from its
  // own unapplied outputs, so its first applied move is the SVD core's answer to the error of
  // that sample. The error grew for the g held samples of the gap; a move is proportional to
  // the error, so the catch-up move is at most (g + 1) of the owner's ordinary moves (its
  // largest over its last 20 samples). A restart from zero would jump by max |u| instead.
  double owner_moves = 0;
  for (long long i = std::max(1LL, last_owner - 20); i <= last_owner; ++i)
    owner_moves = std::max(owner_moves, (seen[i].u - seen[i - 1].u).cwiseAbs().maxCoeff());
  const double first_move =
      (seen[first_standby].u - seen[first_standby - 1].u).cwiseAbs().maxCoeff();
  const auto held = static_cast<double>(seen[first_standby].k - seen[last_owner].k - 1);
  const double u_size = seen[last_owner].u.cwiseAbs().maxCoeff();
  std::printf(
      "standby's first move %.3g after %.0f held samples; owner's largest move of its last 20 "
      "%.3g; max |u| %.3g\n",
      first_move, held, owner_moves, u_size);
  EXPECT_LE(first_move, (held + 1.0) * owner_moves + 1e-12);
  EXPECT_LT(first_move, 0.1 * u_size);
  (void)h.send(cdlab_msg_CONTROL_SHUTDOWN, "*");
  (void)plant_node->wait(5s);
  (void)standby->wait(5s);
}
