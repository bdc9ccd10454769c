// Studies beyond one run: the sweep's --set, shards and their merge (docs/STUDIES.md).

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/merge.hpp"
#include "cdlab/experiment/montecarlo.hpp"
#include "cdlab/experiment/sweep.hpp"

using namespace cdlab;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

experiment::MonteCarloOptions options(int runs, int shard = 1, int of = 1) {
  experiment::MonteCarloOptions o;
  o.runs = runs;
  o.jobs = 2;
  o.first_seed = 11;
  o.progress = false;
  o.shard = {shard, of};
  return o;
}

// A shard as it travels: written to text and read back.
json through_text(const json& j) { return json::parse(j.dump()); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

std::vector<experiment::SweepSetting> sets(const std::vector<std::string>& args) {
  std::vector<experiment::SweepSetting> out;
  for (const auto& a : args) out.push_back(experiment::parse_set(a));
  return out;
}

}  // namespace

TEST(StudiesShard, ParseAndRangesCoverEverySeedOnce) {
  EXPECT_EQ(experiment::parse_shard("3/4").index, 3);
  EXPECT_EQ(experiment::parse_shard("3/4").count, 4);
  for (const char* bad : {"0/4", "5/4", "1/0", "a/b", "1/", "/2", "1/2/3", "-1/2", "1 /2", ""})
    EXPECT_NE(error_of([&] { experiment::parse_shard(bad); }).find("--shard"), std::string::npos)
        << bad;
  for (const int runs : {1, 7, 40, 1001})
    for (const int n : {1, 2, 3, 7}) {
      if (n > runs) {
        EXPECT_NE(error_of([&] {
                    experiment::shard_range(runs, {1, n});
                  }).find("more shards"),
                  std::string::npos);
        continue;
      }
      std::vector<int> seen(static_cast<std::size_t>(runs), 0);
      for (int k = 1; k <= n; ++k) {
        const auto [b, e] = experiment::shard_range(runs, {k, n});
        EXPECT_LT(b, e);
        for (int i = b; i < e; ++i) ++seen[static_cast<std::size_t>(i)];
      }
      for (int c : seen) EXPECT_EQ(c, 1);
    }
}

// Non-finite values and doubles without a short decimal form come back from a shard file to
// the bit (JSON itself has no NaN; nlohmann would write null).
TEST(StudiesShard, OutcomesRoundTripExactly) {
  experiment::SeedOutcome o;
  o.seed = 18446744073709551615ull;
  o.gains = Eigen::Vector3d(0.1 + 0.2, -1.0 / 3.0, std::numeric_limits<double>::denorm_min());
  o.gain_radius = Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 1e308, 0.0);
  o.true_gains = Eigen::Vector3d(std::numeric_limits<double>::infinity(),
                                 -std::numeric_limits<double>::infinity(), 5e-324);
  o.arms = {{std::nextafter(0.05, 1.0), 0.1, true},
            {std::numeric_limits<double>::quiet_NaN(), 2.0, false}};
  const auto back =
      experiment::outcome_from_json(through_text(experiment::outcome_json(o)), 2, "x");
  EXPECT_EQ(back.seed, o.seed);
  for (Eigen::Index i = 0; i < 3; ++i) {
    EXPECT_EQ(std::memcmp(&back.gains(i), &o.gains(i), sizeof(double)), 0);
    EXPECT_TRUE(back.gain_radius(i) == o.gain_radius(i) ||
                (std::isnan(back.gain_radius(i)) && std::isnan(o.gain_radius(i))));
    EXPECT_EQ(back.true_gains(i), o.true_gains(i));
  }
  EXPECT_EQ(back.arms[0].sigma_final, o.arms[0].sigma_final);
  EXPECT_TRUE(std::isnan(back.arms[1].sigma_final));
  EXPECT_FALSE(back.arms[1].settled);
}

// The test: 4 shards merged give the unsharded montecarlo.json byte for byte.
TEST(StudiesMerge, FourMonteCarloShardsEqualTheUnshardedRun) {
  const auto s = config::load_scenario("paper-5x5");
  const int runs = 10;
  const std::string whole = experiment::run_montecarlo(s, options(runs)).dump(2);
  std::vector<json> docs;
  std::vector<std::string> names;
  std::set<std::uint64_t> seeds;
  // Given out of order: the merge orders them by index.
  for (const int k : {3, 1, 4, 2}) {
    docs.push_back(through_text(experiment::run_montecarlo_shard(s, options(runs, k, 4))));
    names.push_back("shard" + std::to_string(k));
    for (const auto& r : docs.back()["results"]) seeds.insert(r["seed"].get<std::uint64_t>());
  }
  EXPECT_EQ(seeds.size(), static_cast<std::size_t>(runs));
  EXPECT_EQ(*seeds.begin(), 11u);
  EXPECT_EQ(*seeds.rbegin(), 20u);
  const auto m = experiment::merge_shards(docs, names);
  EXPECT_EQ(m.kind, "montecarlo");
  EXPECT_EQ(m.scenario, "paper-5x5");
  EXPECT_EQ(m.document.dump(2), whole);
  // The new per-arm fields are there.
  for (const auto& a : m.document["arms"]) {
    EXPECT_TRUE(a.contains("settled_share"));
    EXPECT_TRUE(a.contains("two_sigma_final_median"));
    EXPECT_GE(a["sigma_final_q75"].get<double>(), a["sigma_final_median"].get<double>());
  }
}

TEST(StudiesMerge, FourSweepShardsEqualTheUnshardedSweep) {
  const auto s = config::load_scenario("paper-5x5");
  const experiment::Sweep sw(
      s, sets({"controllers.qpf.alpha=0.05,0.1", "plant.noise_variance=0.02,0.04"}));
  ASSERT_EQ(sw.combinations(), 4u);
  const int runs = 6;
  const json whole = experiment::run_sweep(sw, options(runs));
  std::vector<json> docs;
  std::vector<std::string> names;
  for (int k = 1; k <= 4; ++k) {
    docs.push_back(through_text(experiment::run_sweep_shard(sw, options(runs, k, 4))));
    names.push_back("s" + std::to_string(k));
  }
  const auto m = experiment::merge_shards(docs, names);
  EXPECT_EQ(m.kind, "sweep");
  EXPECT_EQ(m.document.dump(2), whole.dump(2));

  // Independently: the point alpha = 0.1, noise 0.02 is the Monte Carlo of the scenario
  // file with those two values written in by hand.
  std::string text = s.source;
  const auto qpf = text.find("[controllers.qpf]");
  ASSERT_NE(qpf, std::string::npos);
  text.insert(text.find('\n', qpf) + 1, "alpha = 0.1\n");
  const auto nv = text.find("noise_variance = 0.04");
  ASSERT_NE(nv, std::string::npos);
  text.replace(nv, 21, "noise_variance = 0.02");
  const auto by_hand = config::parse_scenario(text, "by-hand");
  const json mc = experiment::run_montecarlo(by_hand, options(runs));
  const json& point = whole["points"][2];  // first key slowest: (0.1, 0.02) is the third
  EXPECT_EQ(point["values"]["controllers.qpf.alpha"].get<double>(), 0.1);
  EXPECT_EQ(point["values"]["plant.noise_variance"].get<double>(), 0.02);
  EXPECT_EQ(point["arms"].dump(), mc["arms"].dump());
  EXPECT_EQ(point["beats"].dump(), mc["beats"].dump());
  // And alpha changed something: the points at 0.05 and 0.1 differ for QPF.
  EXPECT_NE(whole["points"][0]["arms"][1].dump(), point["arms"][1].dump());
}

TEST(StudiesMerge, RefusesShardsThatAreNotOneStudy) {
  const auto s = config::load_scenario("paper-5x5");
  const int runs = 4;
  std::vector<json> sh;
  for (int k = 1; k <= 3; ++k)
    sh.push_back(through_text(experiment::run_montecarlo_shard(s, options(runs, k, 3))));
  const std::vector<std::string> n3 = {"a.json", "b.json", "c.json"};
  ASSERT_NO_THROW(experiment::merge_shards(sh, n3));

  // Missing and duplicate shards.
  EXPECT_NE(error_of([&] {
              experiment::merge_shards({sh[0], sh[2]}, {"a.json", "c.json"});
            }).find("1 of the 3 shards missing: 2"),
            std::string::npos);
  const auto dup = error_of([&] {
    experiment::merge_shards({sh[0], sh[1], sh[1]}, {"a.json", "b.json", "b2.json"});
  });
  EXPECT_NE(dup.find("b.json and b2.json are both shard 2/3"), std::string::npos) << dup;

  // Another scenario.
  const auto t = config::load_scenario("paper-5x5-table1");
  const json other = through_text(experiment::run_montecarlo_shard(t, options(runs, 2, 3)));
  const auto sc = error_of([&] { experiment::merge_shards({sh[0], other, sh[2]}, n3); });
  EXPECT_NE(sc.find("b.json is of scenario paper-5x5-table1, a.json of paper-5x5"),
            std::string::npos)
      << sc;
  // Same name, another text.
  json edited = sh[1];
  edited["scenario_digest"] = experiment::scenario_digest(s.source + "\n# edited\n");
  EXPECT_NE(error_of([&] {
              experiment::merge_shards({sh[0], edited, sh[2]}, n3);
            }).find("different texts of scenario paper-5x5"),
            std::string::npos);
  // Another seed range (--first-seed 12).
  auto o = options(runs, 2, 3);
  o.first_seed = 12;
  const json shifted = through_text(experiment::run_montecarlo_shard(s, o));
  const auto range = error_of([&] { experiment::merge_shards({sh[0], shifted, sh[2]}, n3); });
  EXPECT_NE(range.find("b.json is of the study of seeds 12..15, a.json of seeds 11..14"),
            std::string::npos)
      << range;
  // Another shard count.
  const json of2 = through_text(experiment::run_montecarlo_shard(s, options(runs, 2, 2)));
  EXPECT_NE(error_of([&] {
              experiment::merge_shards({sh[0], of2, sh[2]}, n3);
            }).find("b.json is shard 2/2, a.json shard 1/3"),
            std::string::npos);
  // A sweep shard among Monte Carlo ones; sweeps with other settings.
  const experiment::Sweep sw1(s, sets({"controllers.qpf.alpha=0.05,0.1"}));
  const experiment::Sweep sw2(s, sets({"controllers.qpf.alpha=0.05,0.2"}));
  const json w1 = through_text(experiment::run_sweep_shard(sw1, options(runs, 1, 2)));
  const json w2 = through_text(experiment::run_sweep_shard(sw2, options(runs, 2, 2)));
  EXPECT_NE(error_of([&] {
              experiment::merge_shards({sh[0], w1}, {"a.json", "w.json"});
            }).find("w.json is a sweep shard, a.json a montecarlo shard"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              experiment::merge_shards({w1, w2}, {"w1.json", "w2.json"});
            }).find("their --set settings differ"),
            std::string::npos);
}

// Shard files are untrusted: every field is type-checked, errors name the file and the field
// and never quote the file.
TEST(StudiesMerge, RefusesMalformedShardFilesNamingFileAndField) {
  const auto s = config::load_scenario("paper-5x5");
  const json good = through_text(experiment::run_montecarlo_shard(s, options(4, 1, 2)));
  auto refused = [&](const std::function<void(json&)>& edit) {
    json j = good;
    edit(j);
    return error_of([&] { experiment::merge_shards({j}, {"bad.json"}); });
  };
  EXPECT_EQ(refused([](json& j) { j["results"][1]["arms"][0]["sigma_final"] = "SECRET"; }),
            "bad.json: results[1].arms[0].sigma_final: must be a number (or \"nan\", \"inf\", "
            "\"-inf\")");
  EXPECT_EQ(refused([](json& j) {
              j["results"][0]["gains"] = json::array({1.0, 2.0});
            }),
            "bad.json: results[0]: gains, gain_radius and true_gains differ in length");
  EXPECT_EQ(refused([](json& j) { j["results"][0]["seed"] = 99; }),
            "bad.json: results[0].seed: must be 11 (seed 1 of the study)");
  EXPECT_EQ(refused([](json& j) { j["results"].erase(1); }),
            "bad.json: results: has 1 results, shard 1/2 of 4 runs has 2");
  EXPECT_EQ(refused([](json& j) { j["header"]["runs"] = -3; }),
            "bad.json: header.runs: must be in 1..1000000");
  EXPECT_EQ(refused([](json& j) { j["header"]["scenario"] = "../../etc SECRET"; }),
            "bad.json: header.scenario: must be a name of 1-64 characters A-Z, a-z, 0-9, '.', "
            "'_', '-'");
  EXPECT_EQ(refused([](json& j) { j["shard"]["index"] = 3; }),
            "bad.json: shard.index: must be in 1..2");
  EXPECT_EQ(refused([](json& j) { j.erase("results"); }), "bad.json: results: missing");
  EXPECT_EQ(refused([](json& j) { j["format"] = "SECRET"; }),
            "bad.json: format: not a cdlab shard file (expected \"cdlab-shard-1\")");
  EXPECT_EQ(refused([](json& j) { j["results"][0]["arms"][0]["settled"] = 1; }),
            "bad.json: results[0].arms[0].settled: must be true or false");

  // From disk: not JSON, too deep, not a file.
  const fs::path dir = fs::temp_directory_path() / ("cdlab-studies-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "garbage.json") << "{\"format\": SECRET-TOKEN}";
  const auto g =
      error_of([&] { experiment::merge_shard_files({(dir / "garbage.json").string()}); });
  EXPECT_NE(g.find("garbage.json: not valid JSON (error at byte"), std::string::npos) << g;
  EXPECT_EQ(g.find("SECRET"), std::string::npos) << g;
  std::ofstream(dir / "deep.json") << std::string(100, '[') << std::string(100, ']');
  EXPECT_NE(error_of([&] {
              experiment::merge_shard_files({(dir / "deep.json").string()});
            }).find("deep.json: nests deeper than a shard file does"),
            std::string::npos);
  EXPECT_NE(
      error_of([&] { experiment::merge_shard_files({dir.string()}); }).find("not a regular file"),
      std::string::npos);
  fs::remove_all(dir);
}

TEST(StudiesSet, ParsingErrorsNameTheSet) {
  auto err = [](const std::string& a) { return error_of([&] { experiment::parse_set(a); }); };
  EXPECT_EQ(err("plant.tau"), "--set plant.tau: must be KEY=V1,V2,... (no '=')");
  EXPECT_EQ(err("plant.tau="),
            "--set plant.tau=: value \"\" is empty (values are separated by ',')");
  EXPECT_EQ(err("plant.tau=1,,2"),
            "--set plant.tau=1,,2: value \"\" is empty (values are separated by ',')");
  EXPECT_EQ(err("plant.tau=abc"), "--set plant.tau=abc: value \"abc\" is not a number");
  EXPECT_EQ(err("plant.tau=0x10"), "--set plant.tau=0x10: value \"0x10\" is not a number");
  EXPECT_EQ(err("plant.tau=nan"), "--set plant.tau=nan: value \"nan\" is not finite");
  EXPECT_EQ(err("plant.tau=1e999"), "--set plant.tau=1e999: value \"1e999\" is not a number");
  EXPECT_EQ(err("plant.tau=+-1"), "--set plant.tau=+-1: value \"+-1\" is not a number");
  EXPECT_EQ(err("plant.tau=1,2,1.0"), "--set plant.tau=1,2,1.0: value 1.0 appears twice");
  EXPECT_NE(err("plant..tau=1").find("key \"plant..tau\" has an empty or invalid part"),
            std::string::npos);
  EXPECT_NE(err("arms[x].a=1").find("has a bad array index"), std::string::npos);
  std::string many = "plant.tau=";
  for (int i = 1; i <= 65; ++i) {
    if (i > 1) many += ',';
    many += std::to_string(i);
  }
  EXPECT_NE(err(many).find("more than 64 values"), std::string::npos);
  // Values keep their TOML type.
  const auto v = experiment::parse_set("identification.tests=+3,-2,4.5,1e-3");
  ASSERT_EQ(v.values.size(), 4u);
  EXPECT_TRUE(v.values[0].integer);
  EXPECT_EQ(v.values[0].i, 3);
  EXPECT_EQ(v.values[1].i, -2);
  EXPECT_FALSE(v.values[2].integer);
  EXPECT_EQ(v.values[3].d, 1e-3);
}

TEST(StudiesSet, EveryValueGetsTheScenarioValidation) {
  const auto s = config::load_scenario("paper-5x5");
  auto err = [&](const std::vector<std::string>& a) {
    return error_of([&] { experiment::Sweep(s, sets(a)); });
  };
  EXPECT_EQ(err({"plant.noise_variance=0.01,-1"}),
            "--set plant.noise_variance=-1: plant.noise_variance: must be >= 0, got -1");
  EXPECT_EQ(err({"identification.tests=2.5"}),
            "--set identification.tests=2.5: identification.tests is an integer setting, "
            "\"2.5\" is not an integer");
  EXPECT_EQ(err({"plant.structure=1"}),
            "--set plant.structure=1: plant.structure is a string in the scenario, not a "
            "number: --set takes numeric settings only");
  EXPECT_NE(err({"plant.tua=1"})
                .find("--set plant.tua=1: plant.tua is not a setting of the "
                      "scenario or its defaults"),
            std::string::npos);
  EXPECT_NE(err({"controllers.qpf.alhpa=0.1"})
                .find("controllers.qpf.alhpa is not a setting of the scenario or its defaults"),
            std::string::npos);
  EXPECT_NE(err({"controllers.pid.alpha=0.1"}).find("no controller instance \"pid\""),
            std::string::npos);
  EXPECT_NE(
      err({"controllers.qpf.beta=-1"}).find("--set controllers.qpf.beta=-1: controllers.qpf.beta"),
      std::string::npos);
  EXPECT_NE(err({"run.seed=2"}).find("--first-seed"), std::string::npos);
  EXPECT_NE(err({"paper.sigma.svd=2"}).find("never used to compute"), std::string::npos);
  EXPECT_NE(err({"plant.tau=1", "plant.tau=2"}).find("the key is given twice"), std::string::npos);
  EXPECT_NE(err({"plant.tau=1", "plant.theta=1", "plant.sample_time=0.1",
                 "plant.noise_variance=0.04", "disturbance.rho=0.5"})
                .find("at most 4 keys"),
            std::string::npos);
  std::string a = "plant.tau=", b = "plant.theta=";
  for (int i = 1; i <= 17; ++i) {
    if (i > 1) a += ',', b += ',';
    a += std::to_string(i);
    b += std::to_string(i);
  }
  EXPECT_NE(err({a, b}).find("more than 256 combinations"), std::string::npos);

  // Values land where they should: an integer, a controller default the file does not write.
  const experiment::Sweep ok(s, sets({"identification.tests=3,7", "controllers.qpf.alpha=0.05"}));
  EXPECT_EQ(ok.variant(1).identification.tests, 7);
  EXPECT_EQ(ok.variant(0).controllers.at("qpf").settings.number("alpha", 0), 0.05);
  EXPECT_EQ(ok.label(1), "identification.tests=7, controllers.qpf.alpha=0.05");
}

// A scenario without [constraint_sets] has CS-1 and CS-2 by default: their limits are keys
// of its defaults.
TEST(StudiesSet, DefaultConstraintSetsCanBeSwept) {
  auto s = config::load_scenario("paper-5x5");
  std::string text = s.source;
  const auto from = text.find("[constraint_sets.CS-1]");
  const auto to = text.find("[disturbance]");
  ASSERT_TRUE(from != std::string::npos && to != std::string::npos);
  text.erase(from, to - from);
  const auto bare = config::parse_scenario(text, "bare");
  ASSERT_EQ(bare.constraint_sets.size(), 2u);
  const experiment::Sweep sw(bare, sets({"constraint_sets.CS-1.u_max=1.5"}));
  const auto v = sw.variant(0);
  EXPECT_EQ(v.constraint_set("CS-1").u_max, 1.5);
  EXPECT_EQ(v.constraint_set("CS-1").u_min, core::ConstraintSet::cs1(true).u_min);
  EXPECT_EQ(v.constraint_set("CS-2").u_max, core::ConstraintSet::cs2(true).u_max);
  EXPECT_EQ(v.constraint_set("CS-2").bend_limit, core::ConstraintSet::cs2(true).bend_limit);
  // A limit below the identification's bump (alpha = 1 in CS-1) is a scenario the identifier
  // refuses at run time, so the sweep refuses it up front, naming the bump.
  EXPECT_NE(error_of([&] {
              experiment::Sweep(bare, sets({"constraint_sets.CS-1.u_max=0.5"}));
            }).find("identification.alpha: a bump of 1 in test 0 breaks the min-max limits"),
            std::string::npos);
}
