// Oracle arms over DDS (docs/DESIGN.md "Oracle arms", docs/PROTOCOL.md RESET): `cdlab run` of a
// scenario whose arms alternate between the identified model and the true one, on one QPF
// instance and on an external (SDK) controller. The controller nodes compute the true model
// from the RESET's scenario themselves; the run must equal experiment::run_in_process bit for
// bit, arm by arm (every applied input, sigma), the designs for the true model must reach the
// run record as this arm's (not the identified ones, not another oracle arm's), and the
// identified designs must stay the identified model's.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "run_harness.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace cdlab::test;

namespace {

const int kDomain = CDLAB_TEST_DOMAIN;

/// The facts of a design as JSON, in the form the run record's "design" events hold them.
void expect_facts(const json& facts, const cdlab::core::DesignReport& want,
                  const std::string& what) {
  ASSERT_EQ(facts.size(), want.facts.size()) << what << ": " << facts.dump();
  for (const auto& f : want.facts) {
    ASSERT_TRUE(facts.contains(f.name)) << what << "." << f.name;
    const json& j = facts[f.name];
    const json& values = j.is_object() ? j["values"] : j;
    if (f.values.size() == 1) {
      EXPECT_EQ(values.get<double>(), f.values.front()) << what << "." << f.name;
    } else if (!f.values.empty()) {
      EXPECT_EQ(values.get<std::vector<double>>(), f.values) << what << "." << f.name;
    }
  }
}

}  // namespace

TEST(IntegrationOracle, OracleArmsOverDdsEqualInProcess) {
  const fs::path dir = fresh_dir("oracle", "oracle");
  // paper-5x5-table1: the paper's Table 1 model, whose third gain has the wrong sign; the
  // truth has it right, so the oracle arms must come out different from the identified ones.
  const std::string arms =
      "[controllers.ext]\nkind = \"svd\"\ncommand = \"" + kBin +
      "/cdlab-controller\"\nargs = [\"--controller\", \"svd\"]\nlambda_min_factor = 1.7\n\n"
      "[[arms]]\nname = \"qpf-cs1-true\"\ncontroller = \"qpf\"\nconstraint_set = \"CS-1\"\n"
      "model = \"true\"\n\n"
      "[[arms]]\nname = \"qpf-cs1\"\ncontroller = \"qpf\"\nconstraint_set = \"CS-1\"\n\n"
      "[[arms]]\nname = \"qpf-cs2-true\"\ncontroller = \"qpf\"\nconstraint_set = \"CS-2\"\n"
      "model = \"true\"\n\n"
      "[[arms]]\nname = \"ext-true\"\ncontroller = \"ext\"\nconstraint_set = \"CS-1\"\n"
      "model = \"true\"\n\n"
      "[[arms]]\nname = \"ext\"\ncontroller = \"ext\"\nconstraint_set = \"CS-1\"\n";
  const std::string toml = table1_with({.duration = 10.0, .settle_window = 5.0, .arms = arms});
  ASSERT_FALSE(toml.empty());
  write_file(dir / "oracle.toml", toml);
  ASSERT_EQ(run_cdlab({"run", (dir / "oracle.toml").string(), "--seed", "3", "--out",
                       (dir / "run").string(), "--domain", std::to_string(kDomain)},
                      dir / "cdlab.log", 600),
            0)
      << slurp(dir / "cdlab.log");

  // The same scenario in one process; the external instance becomes the built-in kind it
  // serves (run_in_process starts no executables), with the same settings.
  cdlab::config::Scenario s = cdlab::config::parse_scenario(toml, (dir / "oracle.toml").string(),
                                                            cdlab::config::FileAccess::resolve);
  s.controllers.at("ext").command.clear();
  s.controllers.at("ext").args.clear();
  const auto in = cdlab::experiment::run_in_process(s, 3, true);
  ASSERT_EQ(in.arms.size(), 5u);
  std::map<std::string, const cdlab::experiment::ArmMetrics*> by_name;
  for (const auto& a : in.arms) by_name[a.name] = &a;
  // The oracle is not a no-op: the true model's arm differs from the identified one's.
  EXPECT_NE(by_name["qpf-cs1-true"]->sigma_final, by_name["qpf-cs1"]->sigma_final);
  EXPECT_NE(by_name["ext-true"]->sigma_final, by_name["ext"]->sigma_final);
  EXPECT_EQ(by_name["qpf-cs1-true"]->model, "true");
  EXPECT_EQ(by_name["qpf-cs1"]->model, "identified");

  // Every applied input of every arm, bit for bit.
  const fs::path db = dir / "run" / "run.sqlite";
  for (std::size_t i = 0; i < in.arms.size(); ++i) {
    const std::string& arm = in.arms[i].name;
    const auto rows = applied_rows(db, arm);
    const auto& want = in.records[i].inputs();
    ASSERT_EQ(rows.size(), want.size()) << arm;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const std::vector<double> u(want[k].data(), want[k].data() + want[k].size());
      ASSERT_EQ(rows[k].u, u) << arm << " sample " << k;
    }
  }
  const json summary = json::parse(slurp(dir / "run" / "summary.json"));
  for (const auto& a : summary["arms"]) {
    const std::string name = a["name"];
    ASSERT_TRUE(by_name.count(name)) << name;
    EXPECT_EQ(a["sigma_final"].get<double>(), by_name[name]->sigma_final) << name;
    EXPECT_EQ(a["max_abs_u"].get<double>(), by_name[name]->max_abs_u) << name;
  }

  // The run record's designs: the identified ones once (no arm), and one per controller of
  // each oracle arm, for the true model, equal to the in-process designs.
  RunDb rdb(db);
  const auto events = rdb.query("SELECT arm, detail FROM event WHERE kind = 'design'");
  ASSERT_TRUE(events) << rdb.error();
  std::map<std::string, json> identified;
  std::map<std::string, std::map<std::string, json>> oracle;  // arm -> controller -> event
  for (const auto& row : *events) {
    const json d = json::parse(row.at(1));
    if (d.contains("arm")) {
      EXPECT_EQ(d["model"], "true") << row.at(1);
      EXPECT_EQ(row.at(0), d["arm"].get<std::string>());
      oracle[d["arm"]][d["controller"]] = d;
    } else {
      EXPECT_EQ(d["model"], "identified") << row.at(1);
      identified[d["controller"]] = d;
    }
  }
  ASSERT_EQ(identified.size(), s.controllers.size());
  for (const auto& [name, report] : in.designs) {
    ASSERT_TRUE(identified.count(name)) << name;
    expect_facts(identified[name]["facts"], report, "identified " + name);
  }
  ASSERT_EQ(in.arm_designs.size(), 3u);
  ASSERT_EQ(oracle.size(), 3u);
  for (const auto& [arm, designs] : in.arm_designs)
    for (const auto& [name, report] : designs) {
      ASSERT_TRUE(oracle[arm].count(name)) << arm << " " << name;
      expect_facts(oracle[arm][name]["facts"], report, arm + " " + name);
    }
  // SVD for the truth controls every direction (the signs are known); for Table 1's model
  // only three: the two designs are told apart in the record.
  EXPECT_EQ(oracle["ext-true"]["ext"]["facts"]["controlled_directions"].get<int>(), 5);
  EXPECT_EQ(identified["ext"]["facts"]["controlled_directions"].get<int>(), 3);
  EXPECT_FALSE(any_process_on_domain(kDomain));
  fs::remove_all(dir);
}
