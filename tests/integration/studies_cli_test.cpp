// The real `cdlab sweep`, `cdlab montecarlo --shard` and `cdlab merge` executables
// (docs/STUDIES.md): the files exist, and the merge of the shards is byte for byte the
// unsharded run's JSON. No DDS: studies run in-process.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cdlab/process/child_process.hpp"

namespace fs = std::filesystem;
using cdlab::orchestrator::ChildProcess;

namespace {

const fs::path kCdlab = fs::path(CDLAB_BIN_DIR) / "cdlab";

struct Result {
  int rc = -1;
  std::string log;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class StudiesCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cdlab-studies-cli-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  Result cdlab(std::vector<std::string> args) {
    args.insert(args.begin(), kCdlab.string());
    const fs::path log = dir_ / ("cdlab-" + std::to_string(++calls_) + ".log");
    ChildProcess p("cdlab", args, log.string(), dir_.string());
    const auto rc = p.wait(std::chrono::seconds(240));
    return {rc.value_or(-1), slurp(log)};
  }
  fs::path dir_;
  int calls_ = 0;
};

bool gnuplot_installed() {
  for (const char* d : {"/usr/bin/gnuplot", "/usr/local/bin/gnuplot"})
    if (fs::exists(d)) return true;
  return false;
}

}  // namespace

TEST_F(StudiesCli, SweepShardsMergeToTheUnshardedSweep) {
  const std::vector<std::string> study = {
      "sweep",  "paper-5x5", "--set",  "controllers.qpf.alpha=0.05,0.1", "--runs", "5",
      "--jobs", "2",         "--quiet"};
  auto with = [&](std::vector<std::string> extra) {
    auto a = study;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  const auto whole = cdlab(with({"--out", (dir_ / "whole").string()}));
  ASSERT_EQ(whole.rc, 0) << whole.log;
  ASSERT_TRUE(fs::is_regular_file(dir_ / "whole" / "sweep.json"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "whole" / "sweep.gp"));
  if (gnuplot_installed()) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / "whole" / "sweep.svg"));
    EXPECT_NE(slurp(dir_ / "whole" / "sweep.svg").find("<svg"), std::string::npos);
  }
  // The medians are printed.
  EXPECT_NE(whole.log.find("controllers.qpf.alpha=0.05"), std::string::npos) << whole.log;

  std::vector<std::string> merge = {"merge"};
  for (const char* k : {"2/3", "3/3", "1/3"}) {
    const auto r = cdlab(with({"--shard", k, "--out", (dir_ / "shards").string()}));
    ASSERT_EQ(r.rc, 0) << r.log;
  }
  for (int k = 1; k <= 3; ++k)
    merge.push_back(
        (dir_ / "shards" / ("sweep-shard-" + std::to_string(k) + "-of-3.json")).string());
  merge.insert(merge.end(), {"--out", (dir_ / "merged").string()});
  const auto m = cdlab(merge);
  ASSERT_EQ(m.rc, 0) << m.log;
  EXPECT_EQ(slurp(dir_ / "merged" / "sweep.json"), slurp(dir_ / "whole" / "sweep.json"));
  if (gnuplot_installed()) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / "merged" / "sweep.svg"));
  }

  // One shard short: refused, naming the missing one.
  const auto short_merge =
      cdlab({"merge", merge[1], merge[3], "--out", (dir_ / "refused").string()});
  EXPECT_EQ(short_merge.rc, 2);
  EXPECT_NE(short_merge.log.find("1 of the 3 shards missing: 2"), std::string::npos)
      << short_merge.log;
  EXPECT_FALSE(fs::exists(dir_ / "refused"));
}

TEST_F(StudiesCli, MonteCarloShardsMergeToTheUnshardedRun) {
  const auto whole = cdlab({"montecarlo", "paper-5x5", "--runs", "6", "--first-seed", "3",
                            "--quiet", "--out", (dir_ / "whole").string()});
  ASSERT_EQ(whole.rc, 0) << whole.log;
  for (const char* k : {"1/2", "2/2"}) {
    const auto r = cdlab({"montecarlo", "paper-5x5", "--runs", "6", "--first-seed", "3", "--quiet",
                          "--shard", k, "--out", (dir_ / "shards").string()});
    ASSERT_EQ(r.rc, 0) << r.log;
  }
  const auto m = cdlab({"merge", (dir_ / "shards" / "montecarlo-shard-2-of-2.json").string(),
                        (dir_ / "shards" / "montecarlo-shard-1-of-2.json").string(), "--out",
                        (dir_ / "merged").string()});
  ASSERT_EQ(m.rc, 0) << m.log;
  const std::string a = slurp(dir_ / "whole" / "montecarlo.json");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(slurp(dir_ / "merged" / "montecarlo.json"), a);
}

TEST_F(StudiesCli, BadOptionsAreRefusedNamingThem) {
  const auto bad_set = cdlab({"sweep", "paper-5x5", "--set", "plant.noise_variance=0.02,-1",
                              "--runs", "2", "--quiet", "--out", (dir_ / "x").string()});
  EXPECT_EQ(bad_set.rc, 2);
  EXPECT_NE(bad_set.log.find("--set plant.noise_variance=-1: plant.noise_variance: must be >= 0"),
            std::string::npos)
      << bad_set.log;
  const auto bad_shard = cdlab({"montecarlo", "paper-5x5", "--runs", "2", "--shard", "3/2",
                                "--quiet", "--out", (dir_ / "x").string()});
  EXPECT_EQ(bad_shard.rc, 2);
  EXPECT_NE(bad_shard.log.find("--shard: must be K/N"), std::string::npos) << bad_shard.log;
  EXPECT_FALSE(fs::exists(dir_ / "x"));
}
