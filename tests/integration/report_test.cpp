// `cdlab report RUN_DIR --out OTHER` (domain ids 214-215): the run folder written again from
// run.sqlite alone equals the one `cdlab run` wrote, byte for byte (every file but run.sqlite
// and logs/); the default writes into RUN_DIR and leaves run.sqlite alone; a folder without a
// record, a file that is no database, a partial record and one of an older cdlab exit 2
// naming the file.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <set>
#include <string>

#include "run_harness.hpp"

namespace fs = std::filesystem;
using namespace cdlab::test;

namespace {

constexpr int kDomain = CDLAB_TEST_DOMAIN;

/// Runs `sql` on the database at `db`; false on any SQLite error.
bool exec_sql(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  bool ok = sqlite3_open(db.c_str(), &h) == SQLITE_OK;
  ok = ok && sqlite3_exec(h, sql.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK;
  sqlite3_close(h);
  return ok;
}

/// Every regular file under `root` but run.sqlite and logs/, relative to it.
std::set<std::string> outputs(const fs::path& root) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const fs::path rel = fs::relative(e.path(), root);
    if (*rel.begin() == "logs" || rel == "run.sqlite" || !e.is_regular_file()) continue;
    out.insert(rel.string());
  }
  return out;
}

/// `cdlab run ARGS --out dir/run`, then `cdlab report dir/run --out dir/again`: the same files
/// with the same bytes.
void expect_report_equals_run(const fs::path& dir, std::vector<std::string> run_args, int domain) {
  run_args.insert(run_args.end(),
                  {"--out", (dir / "run").string(), "--domain", std::to_string(domain)});
  run_args.insert(run_args.begin(), "run");
  ASSERT_EQ(run_cdlab(run_args, dir / "run.log", 600), 0) << slurp(dir / "run.log");
  ASSERT_EQ(run_cdlab({"report", (dir / "run").string(), "--out", (dir / "again").string()},
                      dir / "report.log", 120),
            0)
      << slurp(dir / "report.log");
  const auto live = outputs(dir / "run");
  EXPECT_EQ(outputs(dir / "again"), live);
  EXPECT_TRUE(live.count("summary.json") && live.count("report.md") &&
              live.count("figures/gains.dat"));
  for (const auto& f : live)
    EXPECT_TRUE(slurp(dir / "run" / f) == slurp(dir / "again" / f)) << f << " differs";
  EXPECT_FALSE(fs::exists(dir / "again" / "run.sqlite"));
  EXPECT_FALSE(fs::exists(dir / "again" / "logs"));
}

}  // namespace

TEST(IntegrationReport, Paper5x5Seed3RegeneratesTheRunFolderByteForByte) {
  const fs::path dir = fresh_dir("paper5x5", "report");
  expect_report_equals_run(dir, {"paper-5x5", "--seed", "3"}, kDomain);
  if (HasFailure()) return;

  // The default writes into the run folder itself: the outputs come back, run.sqlite and
  // logs/ are not touched.
  const std::string record = slurp(dir / "run" / "run.sqlite");
  const std::string summary = slurp(dir / "run" / "summary.json");
  fs::remove(dir / "run" / "summary.json");
  fs::remove_all(dir / "run" / "figures");
  ASSERT_EQ(run_cdlab({"report", (dir / "run").string()}, dir / "inplace.log", 120), 0)
      << slurp(dir / "inplace.log");
  EXPECT_EQ(slurp(dir / "run" / "summary.json"), summary);
  EXPECT_EQ(outputs(dir / "run"), outputs(dir / "again"));
  for (const auto& f : outputs(dir / "again"))
    EXPECT_TRUE(slurp(dir / "run" / f) == slurp(dir / "again" / f)) << f << " differs in place";
  EXPECT_TRUE(slurp(dir / "run" / "run.sqlite") == record);
  EXPECT_FALSE(fs::exists(dir / "run" / "run.sqlite-wal"));

  // The real record made partial (its last arm never ended, no end of the run), and one of an
  // older cdlab (no result_model): exit 2, saying so.
  for (const auto& [sql, expected] :
       {std::pair<std::string, std::string>{
            "DELETE FROM event WHERE kind = 'phase' AND detail = 'finished'; DELETE FROM "
            "arm_end WHERE rowid = (SELECT max(rowid) FROM arm_end)",
            "records a run that did not finish"},
        {"DROP TABLE result_model", "has no table result_model"}}) {
    fs::remove_all(dir / "broken");
    fs::create_directories(dir / "broken");
    fs::copy_file(dir / "run" / "run.sqlite", dir / "broken" / "run.sqlite");
    ASSERT_TRUE(exec_sql(dir / "broken" / "run.sqlite", sql)) << sql;
    EXPECT_EQ(run_cdlab({"report", (dir / "broken").string()}, dir / "broken.log", 60), 2) << sql;
    const std::string log = slurp(dir / "broken.log");
    EXPECT_TRUE(contains(log, (dir / "broken" / "run.sqlite").string() + ": " + expected)) << log;
    EXPECT_FALSE(fs::exists(dir / "broken" / "summary.json"));
  }
  fs::remove_all(dir);
}

// A general (pseudo-SVD) plant: 45 actuators, its own directions in the model (u, v).
TEST(IntegrationReport, BlownFilm45RegeneratesTheRunFolderByteForByte) {
  const fs::path dir = fresh_dir("blownfilm", "report");
  expect_report_equals_run(dir, {"blown-film-45"}, kDomain + 1);
  if (!HasFailure()) fs::remove_all(dir);
}

TEST(IntegrationReport, RefusesAFolderWithoutARecordAndAFileThatIsNoDatabase) {
  const fs::path dir = fresh_dir("errors", "report");
  EXPECT_EQ(run_cdlab({"report", dir.string()}, dir / "none.log", 60), 2);
  EXPECT_TRUE(contains(slurp(dir / "none.log"), (dir / "run.sqlite").string() + ": no such file"))
      << slurp(dir / "none.log");
  write_file(dir / "run.sqlite", std::string(4096, 'x') + "PRIVATE\n");
  EXPECT_EQ(run_cdlab({"report", dir.string()}, dir / "notdb.log", 60), 2);
  const std::string log = slurp(dir / "notdb.log");
  EXPECT_TRUE(contains(log, "not an SQLite database")) << log;
  EXPECT_FALSE(contains(log, "PRIVATE")) << log;
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  fs::remove_all(dir);
}
