// End-to-end tests of `cdlab run` with every component as a real process over DDS.

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "cdlab/orchestrator/child_process.hpp"

namespace fs = std::filesystem;
using cdlab::orchestrator::ChildProcess;
using nlohmann::json;

namespace {

const std::string kBin = CDLAB_BIN_DIR;
const int kDomain = CDLAB_TEST_DOMAIN;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("cdlab-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int run_cdlab(const std::vector<std::string>& args, const fs::path& log, int timeout_s = 600) {
  std::vector<std::string> argv{kBin + "/cdlab"};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess p("cdlab", argv, log.string());
  const auto rc = p.wait(std::chrono::seconds(timeout_s));
  return rc.value_or(-1);
}

// No process of this test's domain may survive it.
bool any_process_on_domain(int domain) {
  const std::string cmd = "pgrep -f -- '--domai[n] " + std::to_string(domain) + " ' >/dev/null";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace

// paper-5x5-table1: the paper's mu, the ordering SVD < QPF CS-1 < QPF CS-2, QPF within its
// limits, and the DDS numbers equal the in-process cores' bit for bit (lockstep determinism).
TEST(IntegrationOrchestrator, Table1EndToEndMatchesPaperAndInProcess) {
  const fs::path dir = fresh_dir("table1");
  const int domain = kDomain;
  ASSERT_EQ(run_cdlab({"run", "paper-5x5-table1", "--seed", "1", "--out", (dir / "run").string(),
                       "--domain", std::to_string(domain)},
                      dir / "cdlab.log"),
            0)
      << slurp(dir / "cdlab.log");
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  EXPECT_NEAR(j["svd"]["mu"].get<double>(), 0.5416, 0.001);  // paper: 0.5416
  EXPECT_EQ(j["svd"]["controlled_directions"].get<int>(), 3);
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
  for (const auto& a : in.arms) {
    EXPECT_EQ(arm[a.name]["sigma_final"].get<double>(), a.sigma_final) << a.name;
    EXPECT_EQ(arm[a.name]["sigma_initial"].get<double>(), a.sigma_initial) << a.name;
    EXPECT_EQ(arm[a.name]["max_abs_u"].get<double>(), a.max_abs_u) << a.name;
  }
  EXPECT_TRUE(fs::exists(dir / "run" / "report.md"));
  EXPECT_TRUE(fs::exists(dir / "run" / "run.sqlite"));
  EXPECT_TRUE(fs::exists(dir / "run" / "figures" / "final_profiles.gp"));
  EXPECT_FALSE(any_process_on_domain(domain));
  fs::remove_all(dir);
}

// Killing a component mid-run ends the run with its name in the error and no orphans.
TEST(IntegrationOrchestrator, KilledComponentEndsRunWithItsName) {
  const fs::path dir = fresh_dir("kill");
  const int domain = kDomain + 1;
  ChildProcess run("cdlab",
                   {kBin + "/cdlab", "run", "blown-film-45", "--out", (dir / "run").string(),
                    "--domain", std::to_string(domain)},
                   (dir / "cdlab.log").string());
  // Wait until the first closed-loop arm runs, then kill the controller in charge (SVD).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (slurp(dir / "cdlab.log").find("arm svd") == std::string::npos) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << slurp(dir / "cdlab.log");
    ASSERT_TRUE(run.running()) << slurp(dir / "cdlab.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::string kill = "pkill -KILL -f -- 'cdlab-sv[d] --domain " + std::to_string(domain) + " '";
  ASSERT_EQ(std::system(kill.c_str()), 0);
  const auto rc = run.wait(std::chrono::seconds(60));
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 1);
  const std::string log = slurp(dir / "cdlab.log");
  EXPECT_NE(log.find("cdlab-svd"), std::string::npos) << log;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_FALSE(any_process_on_domain(domain));
  fs::remove_all(dir);
}

namespace {
struct AppliedRow {
  long long k;
  std::string controller;
  std::vector<double> u;
};
std::vector<AppliedRow> applied_rows(const fs::path& db, const std::string& arm) {
  sqlite3* h = nullptr;
  std::vector<AppliedRow> rows;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) return rows;
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(h, "SELECT k, controller, u FROM applied WHERE arm = ? ORDER BY k", -1, &st,
                     nullptr);
  sqlite3_bind_text(st, 1, arm.c_str(), -1, SQLITE_TRANSIENT);
  while (sqlite3_step(st) == SQLITE_ROW)
    rows.push_back({sqlite3_column_int64(st, 0),
                    reinterpret_cast<const char*>(sqlite3_column_text(st, 1)),
                    json::parse(reinterpret_cast<const char*>(sqlite3_column_text(st, 2)))
                        .get<std::vector<double>>()});
  sqlite3_finalize(st);
  sqlite3_close(h);
  return rows;
}
double max_step(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}
}  // namespace

// A scheduled swap QPF -> SVD at t = 30: at the scheduled sample, recorded, and bumpless (the
// applied input does not jump by more than the controllers' normal move size).
TEST(IntegrationOrchestrator, ScheduledSwapIsBumplessAtItsSample) {
  const fs::path dir = fresh_dir("swap");
  std::string toml = slurp(fs::path(CDLAB_SOURCE_DIR) / "scenarios" / "paper-5x5-table1.toml");
  const auto cut = toml.find("[[arms]]");
  toml = toml.substr(0, cut) +
         "[[arms]]\nname = \"swap\"\ncontroller = \"qpf\"\nconstraint_set = \"CS-1\"\n"
         "swaps = [{at = 30.0, to = \"svd\"}]\n\n" + toml.substr(toml.find("[paper]"));
  std::ofstream(dir / "swap.toml") << toml;
  ASSERT_EQ(run_cdlab({"run", (dir / "swap.toml").string(), "--out", (dir / "run").string(),
                       "--domain", std::to_string(kDomain + 2)},
                      dir / "cdlab.log"),
            0)
      << slurp(dir / "cdlab.log");
  const auto rows = applied_rows(dir / "run" / "run.sqlite", "swap");
  ASSERT_GE(rows.size(), 600u);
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
  EXPECT_NE(report.find("swap"), std::string::npos);
  fs::remove_all(dir);
}

// `cdlab swap` from another process switches a running run: at the announced sample, from
// the applied input, recorded.
TEST(IntegrationOrchestrator, LiveSwapFromAnotherProcess) {
  const fs::path dir = fresh_dir("live");
  std::string toml = slurp(fs::path(CDLAB_SOURCE_DIR) / "scenarios" / "paper-5x5-table1.toml");
  // A long first arm so the request lands while it runs.
  const auto run_at = toml.find("duration = 60.0");
  ASSERT_NE(run_at, std::string::npos);
  toml.replace(run_at, std::string("duration = 60.0").size(), "duration = 600.0");
  std::ofstream(dir / "live.toml") << toml;
  const std::string domain = std::to_string(kDomain + 3);
  const std::string partition = "live-" + std::to_string(::getpid());
  ChildProcess run("cdlab",
                   {kBin + "/cdlab", "run", (dir / "live.toml").string(), "--out",
                    (dir / "run").string(), "--domain", domain, "--partition", partition},
                   (dir / "cdlab.log").string());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (slurp(dir / "cdlab.log").find("arm svd") == std::string::npos) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << slurp(dir / "cdlab.log");
    ASSERT_TRUE(run.running()) << slurp(dir / "cdlab.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ChildProcess swap("cdlab swap",
                    {kBin + "/cdlab", "swap", "--to", "qpf", "--domain", domain, "--partition",
                     partition},
                    (dir / "swap.log").string());
  const auto swap_rc = swap.wait(std::chrono::seconds(30));
  ASSERT_TRUE(swap_rc.has_value());
  ASSERT_EQ(*swap_rc, 0) << slurp(dir / "swap.log");
  const std::string answer = slurp(dir / "swap.log");
  const auto at = answer.find("at sample ");
  ASSERT_NE(at, std::string::npos) << answer;
  const long long K = std::stoll(answer.substr(at + 10));
  // A swap for a later arm at a chosen sample: kept, and sent before that arm starts.
  ChildProcess later("cdlab swap",
                     {kBin + "/cdlab", "swap", "--to", "svd", "--arm", "qpf-cs1", "--at-sample",
                      "100", "--domain", domain, "--partition", partition},
                     (dir / "swap2.log").string());
  const auto later_rc = later.wait(std::chrono::seconds(30));
  ASSERT_TRUE(later_rc.has_value());
  ASSERT_EQ(*later_rc, 0) << slurp(dir / "swap2.log");
  EXPECT_NE(slurp(dir / "swap2.log").find("at sample 100 of arm qpf-cs1"), std::string::npos);
  // A swap for a sample that has passed is refused with a reason.
  ChildProcess late("cdlab swap",
                    {kBin + "/cdlab", "swap", "--to", "svd", "--at-sample", "1", "--domain",
                     domain, "--partition", partition},
                    (dir / "swap3.log").string());
  const auto late_rc = late.wait(std::chrono::seconds(30));
  ASSERT_TRUE(late_rc.has_value());
  EXPECT_EQ(*late_rc, 1);
  EXPECT_NE(slurp(dir / "swap3.log").find("refused"), std::string::npos) << slurp(dir / "swap3.log");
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
  EXPECT_NE(report.find("to qpf at k = " + std::to_string(K)), std::string::npos) << report;
  fs::remove_all(dir);
}
