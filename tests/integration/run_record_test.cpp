// The run record survives its readers and a kill -9 of the orchestrator
// (orchestrator/record/include/ cdlab/record/run_record.hpp): RunRecord on its own (batches, close,
// reset of an old file), and `cdlab run` with a reader polling run.sqlite from this process.

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "cdlab/process/child_process.hpp"
#include "cdlab/record/run_record.hpp"
#include "run_harness.hpp"

namespace fs = std::filesystem;
using cdlab::orchestrator::ChildProcess;
using cdlab::orchestrator::RunRecord;
using namespace cdlab::test;
using namespace std::chrono_literals;

namespace {

/// The samples arm `arm` ran, from the summary.json in `run_dir`: an arm ends settled or at its
/// maximum (docs/DESIGN.md "Steady state"); -1 when the summary has no such arm.
long long arm_samples_run(const std::filesystem::path& run_dir, const std::string& arm) {
  const auto j = nlohmann::json::parse(slurp(run_dir / "summary.json"));
  for (const auto& a : j["arms"])
    if (a["name"] == arm) return std::llround(a["duration"].get<double>() / 0.1);  // Ts = 0.1
  return -1;
}

}  // namespace

namespace {

const int kDomain = CDLAB_TEST_DOMAIN;

/// A thread polling `db` the way a monitoring tool does: opens it read-only, reads the
/// profile rows of `arm`, closes it, every 5 ms.
class PollingReader {
 public:
  PollingReader(fs::path db, std::string arm)
      : db_(std::move(db)), arm_(std::move(arm)), thread_([this] { loop(); }) {}
  ~PollingReader() { stop(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  /// Profile rows of the arm in the latest successful poll (-1 before one).
  long long seen() const { return seen_; }
  long long polls_with_rows() const { return polls_with_rows_; }

 private:
  void loop() {
    while (!stop_) {
      if (fs::exists(db_)) {
        RunDb r(db_);
        const long long n = r.number("SELECT count(*) FROM profile WHERE arm = ?1", {arm_});
        if (n >= 0) seen_ = n;
        if (n > 0) ++polls_with_rows_;
      }
      std::this_thread::sleep_for(5ms);
    }
  }
  fs::path db_;
  std::string arm_;
  std::atomic<bool> stop_{false};
  std::atomic<long long> seen_{-1};
  std::atomic<long long> polls_with_rows_{0};
  std::thread thread_;
};

bool leftovers(const fs::path& db) {
  return fs::exists(db.string() + "-wal") || fs::exists(db.string() + "-shm");
}

Eigen::VectorXd vec(double base) { return Eigen::VectorXd::LinSpaced(5, base, base + 1.0); }

}  // namespace

// ------------------------------------------------------------------------- RunRecord alone

// Samples become visible to a reader in batches: not one by one, at the latest after
// kBatchRows rows or kBatchAge (commit_if_due), at once with an event.
TEST(RunRecord, CommitsSamplesInBoundedBatches) {
  const fs::path dir = fresh_dir("batch", "record");
  const fs::path db = dir / "run.sqlite";
  RunRecord rec(db.string());
  RunDb r(db);
  const auto profiles = [&] { return r.number("SELECT count(*) FROM profile"); };
  ASSERT_EQ(profiles(), 0);
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < 10; ++k) rec.profile("a", k, 0.1 * k, vec(k), vec(-k));
  rec.commit_if_due();
  if (std::chrono::steady_clock::now() - start < RunRecord::kBatchAge) {
    EXPECT_EQ(profiles(), 0) << "a batch younger than kBatchAge is not committed yet";
  }
  std::this_thread::sleep_for(RunRecord::kBatchAge + 10ms);
  rec.commit_if_due();  // what the run loop calls on every pump, also when no sample comes
  EXPECT_EQ(profiles(), 10);
  // A full batch commits by itself, however young.
  for (int k = 10; k < 10 + RunRecord::kBatchRows; ++k)
    rec.profile("a", k, 0.1 * k, vec(k), vec(k));
  EXPECT_EQ(profiles(), 10 + RunRecord::kBatchRows);
  // An event commits at once, with the samples before it.
  rec.profile("a", 9999, 0.0, vec(0), vec(0));
  rec.event("a", 9999, 0.0, "fault", "x");
  EXPECT_EQ(r.number("SELECT count(*) FROM event"), 1);
  EXPECT_EQ(r.number("SELECT max(k) FROM profile"), 9999);
  fs::remove_all(dir);
}

// close() leaves run.sqlite alone, in rollback-journal mode, with every row; a reader that
// keeps the file open makes close() wait kCloseTimeout, not fail, and loses nothing.
TEST(RunRecord, CloseLeavesOnlyTheDatabase) {
  const fs::path dir = fresh_dir("close", "record");
  const fs::path db = dir / "run.sqlite";
  {
    RunRecord rec(db.string());
    for (int k = 0; k < 1000; ++k) rec.profile("a", k, 0.1 * k, vec(k), vec(k));
    EXPECT_TRUE(fs::exists(db.string() + "-wal"));  // WAL mode while it runs
    rec.close();
    EXPECT_FALSE(leftovers(db));
    rec.close();  // idempotent
  }
  RunDb r(db);
  EXPECT_EQ(r.text("PRAGMA journal_mode"), "delete");
  EXPECT_EQ(r.number("SELECT count(DISTINCT k) FROM profile"), 1000);

  const fs::path db2 = dir / "held.sqlite";
  RunRecord rec(db2.string());
  for (int k = 0; k < 300; ++k) rec.profile("a", k, 0.1 * k, vec(k), vec(k));
  rec.commit();
  RunDb held(db2);
  ASSERT_EQ(held.number("SELECT count(*) FROM profile"), 300);  // holds the file open from now
  for (int k = 300; k < 400; ++k) rec.profile("a", k, 0.1 * k, vec(k), vec(k));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_NO_THROW(rec.close());
  EXPECT_GE(std::chrono::steady_clock::now() - start, RunRecord::kCloseTimeout);
  EXPECT_EQ(held.number("SELECT count(*) FROM profile"), 400);
  fs::remove_all(dir);
}

// An existing file is emptied: an old record (old tables gone, file shrunk), and a file that
// is no database at all.
TEST(RunRecord, ReplacesAnOldRecordAndAForeignFile) {
  const fs::path dir = fresh_dir("reset", "record");
  const fs::path db = dir / "run.sqlite";
  {
    RunRecord rec(db.string());
    const Eigen::VectorXd big = Eigen::VectorXd::Constant(45, 1.0 / 3.0);
    for (int k = 0; k < 3000; ++k) rec.profile("old", k, 0.1 * k, big, big);
    rec.close();
  }
  const auto old_size = fs::file_size(db);
  {
    RunDb w(db, SQLITE_OPEN_READWRITE);  // a table the record does not know
    ASSERT_EQ(sqlite3_exec(w.handle(), "CREATE TABLE notes(x)", nullptr, nullptr, nullptr),
              SQLITE_OK);
  }
  {
    RunRecord rec(db.string());
    rec.profile("new", 0, 0.0, vec(0), vec(0));
    rec.close();
  }
  {
    RunDb r(db);
    EXPECT_EQ(r.number("SELECT count(*) FROM profile"), 1);
    EXPECT_EQ(r.number("SELECT count(*) FROM profile WHERE arm = 'old'"), 0);
    EXPECT_EQ(r.number("SELECT count(*) FROM sqlite_schema WHERE name = 'notes'"), 0);
    EXPECT_EQ(r.text("PRAGMA integrity_check"), "ok");
  }
  EXPECT_LT(fs::file_size(db) * 10, old_size) << "the old record's pages were not given back";

  std::ofstream(db, std::ios::trunc) << std::string(10000, 'x');  // not a database
  {
    RunRecord rec(db.string());
    rec.event("-", 0, 0.0, "phase", "after a foreign file");
    rec.close();
  }
  RunDb r(db);
  EXPECT_EQ(r.number("SELECT count(*) FROM event"), 1);
  EXPECT_EQ(r.text("PRAGMA integrity_check"), "ok");
  fs::remove_all(dir);
}

TEST(RunRecord, ErrorNamesThePath) {
  const std::string bad = "/nonexistent-cdlab-dir/run.sqlite";
  try {
    RunRecord rec(bad);
    FAIL() << "opened " << bad;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

// --------------------------------------------------------------------------- `cdlab run`

// A reader polling run.sqlite during 10 runs into the same folder never makes a run fail
// (before: "database is locked" / "disk I/O error" in 5 of 10), every run's record is complete
// and no run leaves run.sqlite-wal or -shm behind, though the reader polls on.
TEST(IntegrationRunRecord, PollingReaderNeverFailsARun) {
  const fs::path dir = fresh_dir("poll", "record");
  const std::string toml = table1_with(
      {.duration = 60.0,
       .arms = "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n\n"
               "[[arms]]\nname = \"qpf\"\ncontroller = \"qpf\"\nconstraint_set = \"CS-1\"\n"});
  ASSERT_FALSE(toml.empty());
  std::ofstream(dir / "poll.toml") << toml;
  const fs::path db = dir / "run" / "run.sqlite";
  PollingReader reader(db, "svd");
  for (int i = 0; i < 10; ++i) {
    const fs::path log = dir / ("cdlab-" + std::to_string(i) + ".log");
    ASSERT_EQ(run_cdlab({"run", (dir / "poll.toml").string(), "--out", (dir / "run").string(),
                         "--domain", std::to_string(kDomain)},
                        log),
              0)
        << "run " << i << ":\n"
        << slurp(log);
    EXPECT_FALSE(leftovers(db)) << "run " << i << ":\n" << slurp(log);
    RunDb r(db);
    for (const char* arm : {"svd", "qpf"})
      for (const char* table : {"profile", "applied"}) {
        const ArmRows rows = rows_of(r, table, arm);
        EXPECT_EQ(rows.count, 600) << "run " << i << " " << table << " " << arm;
        EXPECT_EQ(rows.distinct_k, 600) << "run " << i << " " << table << " " << arm;
      }
  }
  reader.stop();
  EXPECT_GT(reader.polls_with_rows(), 10) << "the reader never overlapped the runs";
  fs::remove_all(dir);
}

// kill -9 of `cdlab run` mid-arm: the record opens, passes integrity_check, and holds a
// gap-free prefix k = 0..K of the arm, at least every row a reader had seen before the kill.
// The next run into the same folder then starts from an empty record.
TEST(IntegrationRunRecord, KilledOrchestratorLeavesAConsistentPrefix) {
  const fs::path dir = fresh_dir("kill", "record");
  const int domain = kDomain + 1;
  const long long samples = 100000;  // far more than run before the kill
  const std::string toml = table1_with(
      {.duration = 0.1 * static_cast<double>(samples),
       .arms = "[[arms]]\nname = \"long\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n"});
  ASSERT_FALSE(toml.empty());
  std::ofstream(dir / "long.toml") << toml;
  const fs::path db = dir / "run" / "run.sqlite";
  long long seen = -1;
  {
    PollingReader reader(db, "long");
    ChildProcess run("cdlab",
                     {kBin + "/cdlab", "run", (dir / "long.toml").string(), "--out",
                      (dir / "run").string(), "--domain", std::to_string(domain)},
                     (dir / "cdlab.log").string());
    const auto deadline = std::chrono::steady_clock::now() + 120s;
    while (reader.seen() < 3000 && run.running() && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(1ms);
    seen = reader.seen();  // committed: a reader sees nothing else
    ASSERT_GE(seen, 3000) << slurp(dir / "cdlab.log");
    ASSERT_EQ(::kill(run.pid(), SIGKILL), 0);  // the orchestrator alone
    ASSERT_TRUE(run.wait(10s).has_value());
  }
  {
    RunDb r(db, SQLITE_OPEN_READWRITE);  // as the next user opens it: recovers the WAL
    ASSERT_TRUE(r.is_open());
    EXPECT_EQ(r.text("PRAGMA integrity_check"), "ok");
    for (const char* table : {"profile", "applied"}) {
      const ArmRows rows = rows_of(r, table, "long");
      EXPECT_EQ(rows.min_k, 0) << table;
      EXPECT_EQ(rows.distinct_k, rows.max_k + 1) << table << ": a gap in k = 0.." << rows.max_k;
      EXPECT_LT(rows.max_k, samples - 1) << table << ": the arm was not cut short";
    }
    const ArmRows profile = rows_of(r, "profile", "long");
    EXPECT_GE(profile.count, seen) << "rows a reader had seen are gone";
    // In lockstep the plant publishes Profile k only after AppliedInput k-1: the prefixes end
    // together (one batch of rows apart at most).
    const ArmRows applied = rows_of(r, "applied", "long");
    EXPECT_LE(std::abs(profile.max_k - applied.max_k), RunRecord::kBatchRows);
  }
  ASSERT_EQ(run_cdlab({"run", "paper-5x5-table1", "--out", (dir / "run").string(), "--domain",
                       std::to_string(domain)},
                      dir / "again.log"),
            0)
      << slurp(dir / "again.log");
  RunDb r(db);
  EXPECT_EQ(r.number("SELECT count(*) FROM profile WHERE arm = 'long'"), 0);
  // Every sample of the arm, gap-free (a settled arm has the plant's few past its end too).
  const ArmRows svd = rows_of(r, "profile", "svd");
  EXPECT_EQ(svd.min_k, 0);
  EXPECT_EQ(svd.distinct_k, svd.max_k + 1);
  EXPECT_GE(svd.distinct_k, arm_samples_run(dir / "run", "svd"));
  EXPECT_GT(arm_samples_run(dir / "run", "svd"), 0);
  EXPECT_FALSE(leftovers(db));
  fs::remove_all(dir);
}

// A finished run leaves run.sqlite only, in rollback-journal mode, complete and consistent.
TEST(IntegrationRunRecord, FinishedRunLeavesNoWalBehind) {
  const fs::path dir = fresh_dir("finish", "record");
  ASSERT_EQ(run_cdlab({"run", "paper-5x5-table1", "--out", (dir / "run").string(), "--domain",
                       std::to_string(kDomain + 2)},
                      dir / "cdlab.log"),
            0)
      << slurp(dir / "cdlab.log");
  const fs::path db = dir / "run" / "run.sqlite";
  EXPECT_FALSE(leftovers(db));
  RunDb r(db);
  EXPECT_EQ(r.text("PRAGMA journal_mode"), "delete");
  EXPECT_EQ(r.text("PRAGMA integrity_check"), "ok");
  for (const char* arm : {"svd", "qpf-cs1", "qpf-cs2", "loopshaping"}) {
    const ArmRows rows = rows_of(r, "applied", arm);
    const long long ran = arm_samples_run(dir / "run", arm);
    EXPECT_GT(ran, 0) << arm;
    EXPECT_EQ(rows.min_k, 0) << arm;
    EXPECT_EQ(rows.distinct_k, rows.max_k + 1) << arm;
    EXPECT_GE(rows.distinct_k, ran) << arm;
  }
  fs::remove_all(dir);
}
