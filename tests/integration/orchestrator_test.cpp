// End-to-end tests of `cdlab run` with every component as a real process over DDS
// (docs/PROTOCOL.md "Phases of a run", "Swaps"), and of `cdlab check`.

#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/participant.hpp"
#include "cdlab/dds/sample.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "cdlab/process/child_process.hpp"
#include "run_harness.hpp"

namespace fs = std::filesystem;
using cdlab::orchestrator::ChildProcess;
using nlohmann::json;
using namespace cdlab::test;

namespace {

const int kDomain = CDLAB_TEST_DOMAIN;

/// Every arm of the run published each of its samples k = 0 .. E - 1 exactly once, E = the
/// samples it ran (summary.json's duration / Ts: it ends settled or at its maximum,
/// docs/DESIGN.md "Steady state"). An arm that ran to its maximum has nothing past it (the
/// plant stops by itself); one that settled before has a "settled" event at E, and past E
/// only the gap-free run of samples the plant made before the STOP reached it.
void expect_exact_samples(const fs::path& db, const cdlab::config::Scenario& s,
                          const json& summary) {
  const long long max = cdlab::config::arm_samples(s);
  std::map<std::string, long long> ran;
  for (const auto& a : summary["arms"])
    ran[a["name"].get<std::string>()] =
        std::llround(a["duration"].get<double>() / s.plant.sample_time);
  const RunDb run(db);
  for (const auto& arm : s.run.arms) {
    ASSERT_TRUE(ran.count(arm.name)) << arm.name;
    const long long e = ran[arm.name];
    ASSERT_GE(e, cdlab::config::min_arm_samples(s)) << arm.name;
    ASSERT_LE(e, max) << arm.name;
    const auto settled_events =
        run.query("SELECT count(*) FROM event WHERE arm = ?1 AND kind = 'settled' AND k = " +
                      std::to_string(e),
                  {arm.name});
    ASSERT_TRUE(settled_events.has_value());
    EXPECT_EQ((*settled_events)[0][0], e < max ? "1" : "0") << arm.name;
    for (const char* table : {"profile", "applied"}) {
      const auto in =
          run.query("SELECT count(*), count(DISTINCT k), min(k), max(k) FROM " +
                        std::string(table) + " WHERE arm = ?1 AND k < " + std::to_string(e),
                    {arm.name});
      ASSERT_TRUE(in.has_value()) << table;
      EXPECT_EQ((*in)[0], (std::vector<std::string>{std::to_string(e), std::to_string(e), "0",
                                                    std::to_string(e - 1)}))
          << table << " of arm " << arm.name;
      const auto past =
          run.query("SELECT count(*), count(DISTINCT k), coalesce(max(k), -1) FROM " +
                        std::string(table) + " WHERE arm = ?1 AND k >= " + std::to_string(e),
                    {arm.name});
      ASSERT_TRUE(past.has_value()) << table;
      const long long n = std::stoll((*past)[0][0]);
      if (e == max) {
        EXPECT_EQ(n, 0) << table << " of arm " << arm.name << " past its maximum";
      }
      EXPECT_EQ((*past)[0][1], (*past)[0][0]) << table << " of arm " << arm.name;
      if (n > 0) {
        EXPECT_EQ(std::stoll((*past)[0][2]), e + n - 1) << table << " of arm " << arm.name;
      }
    }
  }
}

/// summary.json's design facts of one instance equal the in-process design report's.
void expect_same_design(const json& facts, const cdlab::core::DesignReport& report,
                        const std::string& instance) {
  for (const auto& f : report.facts) {
    ASSERT_TRUE(facts.contains(f.name)) << instance << "." << f.name;
    const json& j = facts[f.name];
    const json& values = j.is_object() ? j["values"] : j;
    if (f.values.size() == 1) {
      EXPECT_EQ(values.get<double>(), f.values.front()) << instance << "." << f.name;
    } else if (!f.values.empty() || f.text.empty()) {
      EXPECT_EQ(values.get<std::vector<double>>(), f.values) << instance << "." << f.name;
    }
    if (!f.text.empty()) {
      const json& text = j.is_object() ? j["text"] : j;
      EXPECT_EQ(text.get<std::string>(), f.text) << instance << "." << f.name;
    }
  }
}

/// A component started by the test (--attach runs): a built-in controller node or a cdlab
/// executable, with the DDS options of the test.
std::unique_ptr<ChildProcess> start_component(const std::string& id, std::vector<std::string> argv,
                                              int domain, const std::string& partition,
                                              const fs::path& dir) {
  argv.insert(argv.end(), {"--domain", std::to_string(domain), "--partition", partition});
  return std::make_unique<ChildProcess>(id, argv, (dir / (id + ".log")).string());
}

}  // namespace

// paper-5x5-table1: the paper's mu, the ordering SVD < QPF CS-1 < QPF CS-2, QPF within its
// limits, the DDS numbers and designs equal the in-process cores' bit for bit (lockstep
// determinism), and every arm has exactly its samples (the plant stops by itself at the
// maximum, or by STOP where the arm settled).
TEST(IntegrationOrchestrator, Table1EndToEndMatchesPaperAndInProcess) {
  const fs::path dir = fresh_dir("table1");
  const int domain = kDomain;
  ASSERT_EQ(run_cdlab({"run", "paper-5x5-table1", "--seed", "1", "--out", (dir / "run").string(),
                       "--domain", std::to_string(domain)},
                      dir / "cdlab.log", 600),
            0)
      << slurp(dir / "cdlab.log");
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  EXPECT_NEAR(j["designs"]["svd"]["mu_total"].get<double>(), 0.5416, 0.001);  // paper: 0.5416
  EXPECT_EQ(j["designs"]["svd"]["controlled_directions"].get<int>(), 3);
  std::map<std::string, json> arm;
  for (const auto& a : j["arms"]) arm[a["name"]] = a;
  const double svd = arm["svd"]["sigma_final"], cs1 = arm["qpf-cs1"]["sigma_final"],
               cs2 = arm["qpf-cs2"]["sigma_final"];
  EXPECT_LT(svd, cs1);
  EXPECT_LT(cs1, cs2);
  EXPECT_EQ(arm["qpf-cs1"]["constraint_violations"].get<int>(), 0);
  EXPECT_EQ(arm["qpf-cs2"]["constraint_violations"].get<int>(), 0);
  // The Monte Carlo path (in-process cores) gives the same numbers for the same seed.
  const auto s = cdlab::config::load_scenario("paper-5x5-table1");
  const auto in = cdlab::experiment::run_in_process(s, 1, false);
  ASSERT_EQ(arm.size(), in.arms.size());
  for (const auto& a : in.arms) {
    ASSERT_TRUE(arm.count(a.name)) << a.name;
    EXPECT_EQ(arm[a.name]["sigma_final"].get<double>(), a.sigma_final) << a.name;
    EXPECT_EQ(arm[a.name]["sigma_initial"].get<double>(), a.sigma_initial) << a.name;
    EXPECT_EQ(arm[a.name]["max_abs_u"].get<double>(), a.max_abs_u) << a.name;
    EXPECT_EQ(arm[a.name]["settled"].get<bool>(), a.settled) << a.name;
    EXPECT_EQ(arm[a.name]["duration"].get<double>(), a.duration) << a.name;
    EXPECT_EQ(arm[a.name]["sigma_window_min"].get<double>(), a.sigma_window_min) << a.name;
    EXPECT_EQ(arm[a.name]["sigma_window_max"].get<double>(), a.sigma_window_max) << a.name;
    EXPECT_EQ(arm[a.name]["two_sigma_final"].get<double>(), a.two_sigma_final) << a.name;
  }
  // Every instance's design over DDS is the in-process design.
  ASSERT_EQ(j["designs"].size(), s.controllers.size());
  for (const auto& [instance, report] : in.designs) {
    ASSERT_TRUE(j["designs"].contains(instance)) << instance;
    expect_same_design(j["designs"][instance], report, instance);
  }
  expect_exact_samples(dir / "run" / "run.sqlite", s, j);
  const std::string report = slurp(dir / "run" / "report.md");
  EXPECT_TRUE(contains(report, "## Controller designs")) << report;
  EXPECT_TRUE(contains(report, "| mu_total | 0.5416 | 1 | 0.5416 |")) << report;
  EXPECT_TRUE(fs::exists(dir / "run" / "run.sqlite"));
  EXPECT_TRUE(fs::exists(dir / "run" / "figures" / "final_profiles.gp"));
  EXPECT_FALSE(any_process_on_domain(domain));
  fs::remove_all(dir);
}

// Steady state over DDS (docs/DESIGN.md "Steady state"): min 20, max 33, a 10-unit window at
// 1%. Arms that settle at a check before 33 end there (the orchestrator STOPs the plant that
// ran ahead; those samples enter no metric), an arm that does not runs to its off-grid maximum
// and is unsettled; every number, flag and length equals the in-process run's bit for bit.
TEST(IntegrationOrchestrator, SettledArmsEndEarlyAndEqualInProcess) {
  const fs::path dir = fresh_dir("settle");
  std::string toml = table1_with({.duration = 20.0, .settle_window = 10.0});
  ASSERT_FALSE(toml.empty());
  const std::string fixed = "[run]\nduration = ";
  const auto at = toml.find(fixed);
  ASSERT_NE(at, std::string::npos);
  toml.replace(at, fixed.size(),
               "[run]\nmax_duration = 33.0\nsettle_tolerance = 0.01\nmin_duration = ");
  std::ofstream(dir / "settle.toml") << toml;
  const auto s = cdlab::config::load_scenario((dir / "settle.toml").string());
  ASSERT_DOUBLE_EQ(s.run.min_duration, 20.0);
  ASSERT_DOUBLE_EQ(s.run.max_duration, 33.0);
  // The in-process run decides what the DDS run must show; this scenario has both kinds.
  const auto in = cdlab::experiment::run_in_process(s, 1, false);
  int early = 0, unsettled = 0;
  for (const auto& a : in.arms) {
    early += a.settled && a.duration < 33.0 - 1e-9;
    unsettled += !a.settled;
  }
  ASSERT_GT(early, 0) << "no arm of the scenario settles before its maximum";
  ASSERT_GT(unsettled, 0) << "every arm of the scenario settles";
  ASSERT_EQ(run_cdlab({"run", (dir / "settle.toml").string(), "--seed", "1", "--out",
                       (dir / "run").string(), "--domain", "188"},
                      dir / "cdlab.log", 600),
            0)
      << slurp(dir / "cdlab.log");
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  std::map<std::string, json> arm;
  for (const auto& a : j["arms"]) arm[a["name"]] = a;
  ASSERT_EQ(arm.size(), in.arms.size());
  for (const auto& a : in.arms) {
    ASSERT_TRUE(arm.count(a.name)) << a.name;
    const json& d = arm[a.name];
    EXPECT_EQ(d["settled"].get<bool>(), a.settled) << a.name;
    EXPECT_EQ(d["duration"].get<double>(), a.duration) << a.name;
    EXPECT_EQ(d["sigma_final"].get<double>(), a.sigma_final) << a.name;
    EXPECT_EQ(d["two_sigma_final"].get<double>(), a.two_sigma_final) << a.name;
    EXPECT_EQ(d["sigma_window_min"].get<double>(), a.sigma_window_min) << a.name;
    EXPECT_EQ(d["sigma_window_max"].get<double>(), a.sigma_window_max) << a.name;
    EXPECT_EQ(d["max_abs_u"].get<double>(), a.max_abs_u) << a.name;
    EXPECT_EQ(d["max_bending"].get<double>(), a.max_bending) << a.name;
    EXPECT_EQ(d["constraint_violations"].get<int>(), a.constraint_violations) << a.name;
  }
  expect_exact_samples(dir / "run" / "run.sqlite", s, j);
  const std::string log = slurp(dir / "cdlab.log");
  for (const auto& a : in.arms)
    EXPECT_TRUE(contains(log, "arm " + a.name + (a.settled ? " settled" : " did NOT settle")))
        << log;
  EXPECT_FALSE(any_process_on_domain(188));
  fs::remove_all(dir);
}

// `cdlab run blown-film-45` on `domain`, logging to dir/cdlab.log, returned once its first
// closed-loop arm (svd) runs.
std::unique_ptr<ChildProcess> run_until_first_arm(const fs::path& dir, int domain) {
  auto run = start_cdlab(
      {"run", "blown-film-45", "--out", (dir / "run").string(), "--domain", std::to_string(domain)},
      dir / "cdlab.log");
  if (!wait_for_text(dir / "cdlab.log", "arm svd", std::chrono::seconds(120), run.get()))
    return nullptr;
  return run;
}

// Killing a component mid-run ends the run with its name in the error and no orphans.
TEST(IntegrationOrchestrator, KilledComponentEndsRunWithItsName) {
  const fs::path dir = fresh_dir("kill");
  const int domain = kDomain + 1;
  // Once the first closed-loop arm runs, kill the controller in charge (svd), by the pid
  // `cdlab run` reported for it.
  const auto run = run_until_first_arm(dir, domain);
  ASSERT_TRUE(run) << slurp(dir / "cdlab.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const pid_t svd = started_pid(slurp(dir / "cdlab.log"), "svd");
  ASSERT_GT(svd, 0) << slurp(dir / "cdlab.log");
  ASSERT_EQ(::kill(svd, SIGKILL), 0);
  const auto rc = run->wait(std::chrono::seconds(60));
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 1);
  const std::string log = slurp(dir / "cdlab.log");
  EXPECT_TRUE(contains(log, "component svd died")) << log;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_FALSE(any_process_on_domain(domain));
  fs::remove_all(dir);
}

// kill -9 of the orchestrator: its children get the parent-death signal (--parent-pid) and
// none of the run's processes is left 2 s later (no orphan stepping at full speed).
TEST(IntegrationOrchestrator, KilledOrchestratorLeavesNoComponentBehind) {
  const fs::path dir = fresh_dir("orphans");
  const int domain = kDomain + 7;
  const auto run = run_until_first_arm(dir, domain);
  ASSERT_TRUE(run) << slurp(dir / "cdlab.log");
  ASSERT_TRUE(any_process_on_domain(domain));  // the components are there (the check can fail)
  ::kill(run->pid(), SIGKILL);                 // the orchestrator alone, not its process group
  (void)run->wait(std::chrono::seconds(5));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  EXPECT_FALSE(any_process_on_domain(domain)) << slurp(dir / "cdlab.log");
  fs::remove_all(dir);
}

// A scheduled swap QPF -> SVD at t = 30: at the scheduled sample, recorded, and bumpless (the
// applied input does not jump by more than the controllers' normal move size).
TEST(IntegrationOrchestrator, ScheduledSwapIsBumplessAtItsSample) {
  const fs::path dir = fresh_dir("swap");
  const std::string toml = table1_with(
      {.arms = "[[arms]]\nname = \"swap\"\ncontroller = \"qpf\"\nconstraint_set = \"CS-1\"\n"
               "swaps = [{at = 30.0, to = \"svd\"}]\n"});
  ASSERT_FALSE(toml.empty());
  std::ofstream(dir / "swap.toml") << toml;
  ASSERT_EQ(run_cdlab({"run", (dir / "swap.toml").string(), "--out", (dir / "run").string(),
                       "--domain", std::to_string(kDomain + 2)},
                      dir / "cdlab.log", 600),
            0)
      << slurp(dir / "cdlab.log");
  const auto rows = applied_rows(dir / "run" / "run.sqlite", "swap");
  ASSERT_EQ(rows.size(), 600u);
  const long long K = 300;  // t = 30 / Ts = 0.1
  double normal = 0;        // largest move elsewhere in the arm (after the first second)
  for (std::size_t i = 11; i < rows.size(); ++i) {
    if (rows[i].k == K) continue;
    normal = std::max(normal, max_step(rows[i].u, rows[i - 1].u));
  }
  for (const auto& r : rows) {
    EXPECT_EQ(r.controller, r.k < K ? "qpf" : "svd") << r.k;
  }
  EXPECT_LE(max_step(rows[K].u, rows[K - 1].u), normal);
  const std::string report = slurp(dir / "run" / "report.md");
  EXPECT_TRUE(contains(report, "swap to svd at k = 300: sample applied from svd")) << report;
  fs::remove_all(dir);
}

// `cdlab swap` from another process switches a running run: at the announced sample, from
// the applied input, recorded. A swap for a later arm is kept for it; a sample that has passed
// and a controller that is not an instance of the scenario are refused (Status FAULT).
TEST(IntegrationOrchestrator, LiveSwapFromAnotherProcess) {
  const fs::path dir = fresh_dir("live");
  // A long first arm so the request lands while it runs.
  const std::string toml = table1_with({.duration = 600.0});
  ASSERT_FALSE(toml.empty());
  std::ofstream(dir / "live.toml") << toml;
  const std::string domain = std::to_string(kDomain + 3);
  const std::string partition = "live-" + std::to_string(::getpid());
  ChildProcess run("cdlab",
                   {kBin + "/cdlab", "run", (dir / "live.toml").string(), "--out",
                    (dir / "run").string(), "--domain", domain, "--partition", partition},
                   (dir / "cdlab.log").string());
  ASSERT_TRUE(wait_for_text(dir / "cdlab.log", "arm svd", std::chrono::seconds(120), &run))
      << slurp(dir / "cdlab.log");
  auto swap = [&](const std::vector<std::string>& args, const std::string& log) {
    std::vector<std::string> argv{"swap"};
    argv.insert(argv.end(), args.begin(), args.end());
    argv.insert(argv.end(), {"--domain", domain, "--partition", partition});
    return run_cdlab(argv, dir / log, 30);
  };
  ASSERT_EQ(swap({"--to", "qpf"}, "swap.log"), 0) << slurp(dir / "swap.log");
  const std::string answer = slurp(dir / "swap.log");
  const auto at = answer.find("at sample ");
  ASSERT_NE(at, std::string::npos) << answer;
  const long long K = std::stoll(answer.substr(at + 10));
  EXPECT_TRUE(contains(answer, "swap to qpf at sample " + std::to_string(K) + " of arm svd"))
      << answer;
  // A swap for a later arm at a chosen sample: kept, and sent before that arm starts.
  ASSERT_EQ(swap({"--to", "svd", "--arm", "qpf-cs1", "--at-sample", "100"}, "swap2.log"), 0)
      << slurp(dir / "swap2.log");
  EXPECT_TRUE(contains(slurp(dir / "swap2.log"), "at sample 100 of arm qpf-cs1"));
  // A swap for a sample that has passed is refused with a reason.
  EXPECT_EQ(swap({"--to", "svd", "--at-sample", "1"}, "swap3.log"), 1);
  EXPECT_TRUE(
      contains(slurp(dir / "swap3.log"), "refused the swap: sample 1 of arm svd has passed"))
      << slurp(dir / "swap3.log");
  // A controller that is not an instance of the scenario is refused, naming the instances.
  const auto s = cdlab::config::load_scenario((dir / "live.toml").string());
  EXPECT_EQ(swap({"--to", "nosuch"}, "swap4.log"), 1);
  const std::string unknown = slurp(dir / "swap4.log");
  std::string instances;
  for (const auto& [name, spec] : s.controllers)
    instances += (instances.empty() ? "" : ", ") + name;
  EXPECT_TRUE(contains(unknown, "no controller instance \"nosuch\"")) << unknown;
  EXPECT_TRUE(contains(unknown, "(instances: " + instances + ")")) << unknown;
  // So is an arm the scenario does not have.
  EXPECT_EQ(swap({"--to", "qpf", "--arm", "nosuch"}, "swap5.log"), 1);
  EXPECT_TRUE(contains(slurp(dir / "swap5.log"), "no arm \"nosuch\"")) << slurp(dir / "swap5.log");
  const auto rc = run.wait(std::chrono::seconds(600));
  ASSERT_TRUE(rc.has_value());
  ASSERT_EQ(*rc, 0) << slurp(dir / "cdlab.log");
  const auto rows = applied_rows(dir / "run" / "run.sqlite", "svd");
  ASSERT_GT(rows.size(), static_cast<std::size_t>(K + 1));
  for (const auto& r : rows) EXPECT_EQ(r.controller, r.k < K ? "svd" : "qpf") << r.k;
  const auto rows2 = applied_rows(dir / "run" / "run.sqlite", "qpf-cs1");
  ASSERT_GT(rows2.size(), 101u);
  for (const auto& r : rows2) EXPECT_EQ(r.controller, r.k < 100 ? "qpf" : "svd") << r.k;
  const std::string report = slurp(dir / "run" / "report.md");
  EXPECT_TRUE(contains(report, "to qpf at k = " + std::to_string(K))) << report;
  expect_exact_samples(dir / "run" / "run.sqlite", s,
                       json::parse(slurp(dir / "run" / "summary.json")));
  fs::remove_all(dir);
}

// Status is keyed by component id and anyone may write it: a process that makes up thousands
// of component ids on the run's partition (before the run and while it runs) must not stop it
// or change its numbers (the orchestrator keeps at most 256 peers and forgets stale ones).
TEST(IntegrationOrchestrator, AFloodOfMadeUpComponentIdsDoesNotStopARun) {
  const fs::path dir = fresh_dir("flood");
  const std::string toml = table1_with({.duration = 20.0});
  ASSERT_FALSE(toml.empty());
  std::ofstream(dir / "flood.toml") << toml;
  const int domain = kDomain + 8;
  const std::string partition = "flood-" + std::to_string(::getpid());
  std::atomic<bool> stop{false};
  std::atomic<long> written{0};
  std::thread flood([&] {
    cdlab::dds::Participant p(domain, partition);
    cdlab::dds::Writer<cdlab_msg_Status> w(p);
    cdlab::dds::Sample<cdlab_msg_Status> st;
    cdlab::dds::assign_string(st->run_id, "not-a-run");
    cdlab::dds::assign_string(st->state, "idle");
    cdlab::dds::assign_string(st->detail, "");
    st->kind = cdlab_msg_STATUS_HEARTBEAT;
    for (long i = 0; !stop; ++i) {
      cdlab::dds::assign_string(st->component_id, "fake-" + std::to_string(i % 5000));
      w.write(st);
      ++written;
      if (i % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const int rc = run_cdlab({"run", (dir / "flood.toml").string(), "--out", (dir / "run").string(),
                            "--domain", std::to_string(domain), "--partition", partition},
                           dir / "cdlab.log", 300);
  stop = true;
  flood.join();
  ASSERT_EQ(rc, 0) << slurp(dir / "cdlab.log");
  EXPECT_GT(written.load(), 5000) << "the flood did not flood";
  const auto s = cdlab::config::load_scenario((dir / "flood.toml").string());
  expect_exact_samples(dir / "run" / "run.sqlite", s,
                       json::parse(slurp(dir / "run" / "summary.json")));
  fs::remove_all(dir);
}

// `cdlab run --attach` with components the test started: the run uses them, and after it
// they stay up and idle (STOP *): no Profile arrives for 2 s after the run ended.
TEST(IntegrationOrchestrator, AttachedComponentsStayIdleAfterTheRun) {
  const fs::path dir = fresh_dir("attach");
  const int domain = kDomain + 4;
  const std::string partition = "attach-" + std::to_string(::getpid());
  const auto s = cdlab::config::load_scenario("paper-5x5-table1");
  std::vector<std::unique_ptr<ChildProcess>> nodes;
  nodes.push_back(start_component("plant", {kBin + "/cdlab-plant"}, domain, partition, dir));
  nodes.push_back(
      start_component("identifier", {kBin + "/cdlab-identifier"}, domain, partition, dir));
  for (const auto& [name, spec] : s.controllers) {
    ASSERT_FALSE(spec.external()) << name;
    nodes.push_back(start_component(name,
                                    {kBin + "/cdlab-controller", "--controller", spec.kind, "--id",
                                     name, "--strength", std::to_string(spec.strength)},
                                    domain, partition, dir));
  }
  ASSERT_EQ(run_cdlab({"run", "paper-5x5-table1", "--attach", "--out", (dir / "run").string(),
                       "--domain", std::to_string(domain), "--partition", partition},
                      dir / "cdlab.log", 600),
            0)
      << slurp(dir / "cdlab.log");
  for (auto& n : nodes) EXPECT_TRUE(n->running()) << n->name() << " exited after the run";
  ASSERT_EQ(run_cdlab({"status", "--domain", std::to_string(domain), "--partition", partition,
                       "--listen", "2"},
                      dir / "status.log", 30),
            0)
      << slurp(dir / "status.log");
  const std::string status = slurp(dir / "status.log");
  EXPECT_TRUE(contains(status, "profiles: 0, applied inputs: 0")) << status;
  std::istringstream lines(status);
  std::string line;
  bool plant_seen = false;
  while (std::getline(lines, line))
    if (line.rfind("plant ", 0) == 0) {
      plant_seen = true;
      EXPECT_TRUE(contains(line, " idle ")) << line;
    }
  EXPECT_TRUE(plant_seen) << status;
  expect_exact_samples(dir / "run" / "run.sqlite", s,
                       json::parse(slurp(dir / "run" / "summary.json")));
  nodes.clear();
  fs::remove_all(dir);
}

// An external controller ([controllers.NAME] command = ...) is started from its command with
// its args, --id and --strength, and drives its arm.
TEST(IntegrationOrchestrator, ExternalControllerRunsFromItsCommand) {
  const fs::path dir = fresh_dir("external");
  const std::string toml = table1_with(
      {.duration = 20.0,
       .arms = "[controllers.ext]\nkind = \"svd\"\ncommand = \"" + kBin +
               "/cdlab-controller\"\nargs = [\"--controller\", \"svd\"]\n"
               "lambda_min_factor = 1.7\n\n"
               "[[arms]]\nname = \"ext\"\ncontroller = \"ext\"\nconstraint_set = \"CS-1\"\n"});
  ASSERT_FALSE(toml.empty());
  std::ofstream(dir / "ext.toml") << toml;
  ASSERT_EQ(run_cdlab({"run", (dir / "ext.toml").string(), "--out", (dir / "run").string(),
                       "--domain", std::to_string(kDomain + 5)},
                      dir / "cdlab.log", 600),
            0)
      << slurp(dir / "cdlab.log");
  const auto rows = applied_rows(dir / "run" / "run.sqlite", "ext");
  ASSERT_EQ(rows.size(), 200u);
  for (const auto& r : rows) EXPECT_EQ(r.controller, "ext") << r.k;
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  EXPECT_NEAR(j["designs"]["ext"]["mu_total"].get<double>(), 0.5416, 0.001);
  EXPECT_TRUE(fs::exists(dir / "run" / "logs" / "ext.log"));
  EXPECT_FALSE(any_process_on_domain(kDomain + 5));
  fs::remove_all(dir);
}

// `cdlab check` validates the controllers' settings with the controllers' own rules, and
// runs an external controller's --check-scenario.
TEST(IntegrationOrchestrator, CheckValidatesControllerSettings) {
  const fs::path dir = fresh_dir("check");
  const std::string toml = shipped_scenario("paper-5x5-table1");
  ASSERT_EQ(run_cdlab({"check", "paper-5x5-table1"}, dir / "ok.log", 60), 0)
      << slurp(dir / "ok.log");
  // [controllers.qpf] beta = 0 is refused by QPF's own validation, naming the key.
  const auto beta = toml.find("beta = 1e-6");
  ASSERT_NE(beta, std::string::npos);
  std::string bad = toml;
  bad.replace(beta, std::string("beta = 1e-6").size(), "beta = 0");
  std::ofstream(dir / "beta.toml") << bad;
  EXPECT_EQ(run_cdlab({"check", (dir / "beta.toml").string()}, dir / "beta.log", 60), 2);
  EXPECT_TRUE(contains(slurp(dir / "beta.log"), "controllers.qpf.beta")) << slurp(dir / "beta.log");
  // `cdlab run` refuses it before starting anything.
  EXPECT_EQ(run_cdlab({"run", (dir / "beta.toml").string(), "--out", (dir / "run").string(),
                       "--domain", std::to_string(kDomain + 6)},
                      dir / "run.log", 60),
            2);
  EXPECT_TRUE(contains(slurp(dir / "run.log"), "controllers.qpf.beta")) << slurp(dir / "run.log");
  EXPECT_FALSE(fs::exists(dir / "run" / "run.sqlite"));
  // An external controller's own check: its kind is not what the executable serves, so its
  // --check-scenario exits 2 and `cdlab check` names the instance and the exit code.
  const auto arms = toml.find("[[arms]]");
  ASSERT_NE(arms, std::string::npos);
  std::string ext = toml;
  ext.insert(arms, "[controllers.ext]\nkind = \"mine\"\ncommand = \"" + kBin +
                       "/cdlab-controller\"\nargs = [\"--controller\", \"svd\"]\n\n");
  std::ofstream(dir / "ext.toml") << ext;
  EXPECT_EQ(run_cdlab({"check", (dir / "ext.toml").string()}, dir / "ext.log", 60), 2);
  const std::string ext_log = slurp(dir / "ext.log");
  EXPECT_TRUE(contains(ext_log, "controllers.ext")) << ext_log;
  EXPECT_TRUE(contains(ext_log, "exit code 2")) << ext_log;
  // A command that does not exist is named before anything runs.
  std::string missing = toml;
  missing.insert(arms, "[controllers.ext]\ncommand = \"/nonexistent/controller\"\n\n");
  std::ofstream(dir / "missing.toml") << missing;
  EXPECT_EQ(run_cdlab({"check", (dir / "missing.toml").string()}, dir / "missing.log", 60), 2);
  EXPECT_TRUE(contains(slurp(dir / "missing.log"), "controllers.ext.command"))
      << slurp(dir / "missing.log");
  fs::remove_all(dir);
}
