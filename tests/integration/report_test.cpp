// `cdlab report RUN_DIR --out OTHER` (domain ids 250-251): the run folder written again from
// run.sqlite alone equals the one `cdlab run` wrote, byte for byte (every file but run.sqlite
// and logs/); the default writes into RUN_DIR and leaves run.sqlite alone; a folder without a
// record and a file that is no database exit 2 naming the file.

#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>

#include "run_harness.hpp"

namespace fs = std::filesystem;
using namespace cdlab::test;

namespace {

constexpr int kDomain = CDLAB_TEST_DOMAIN;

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
void expect_report_equals_run(const fs::path& dir, std::vector<std::string> run_args,
                              int domain) {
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
  EXPECT_TRUE(slurp(dir / "run" / "run.sqlite") == record);
  EXPECT_FALSE(fs::exists(dir / "run" / "run.sqlite-wal"));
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
