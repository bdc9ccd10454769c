// The per-direction diagnosis in the run folder (report_diagnosis.cpp): summary.json's
// "diagnosis" array per arm (schema: docs/DESIGN.md §10.1), the report.md tables and the figure.
// In-process results, no DDS.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "cdlab/report/run_folder.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace cdlab::orchestrator {
namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// paper-5x5-table1, seed 1: every arm carries a diagnosis of the three distinct directions
// (k = 0, 1, 2 of n = 5) with the documented keys. QPF's third direction (model gain 0.0567,
// true -0.0236) is unstable by its wrong sign at either constraint set (the analysis is
// unconstrained); the SVD design leaves it alone. report.md has the section, one table per arm
// and the figure, whose script names only the causes present.
TEST(RunFolderDiagnosis, Table1SummaryReportAndFigure) {
  const auto s = config::load_scenario("paper-5x5-table1");
  const auto r = experiment::run_in_process(s, 1, false);
  const fs::path dir =
      fs::temp_directory_path() / ("cdlab-report-diagnosis-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const bool drawn = write_run_folder(dir.string(), s, r);
  const json j = json::parse(slurp(dir / "summary.json"));
  std::map<std::string, json> arm;
  for (const auto& a : j["arms"]) arm[a["name"].get<std::string>()] = a;
  ASSERT_EQ(arm.size(), 4u);
  for (const auto& [name, a] : arm) {
    ASSERT_TRUE(a["diagnosis"].is_array()) << name;
    ASSERT_EQ(a["diagnosis"].size(), 3u) << name;
    EXPECT_EQ(a["diagnosis_note"], "") << name;
    for (const char* key :
         {"direction", "column", "frequency", "multiplicity", "spatial_frequency", "true_gain",
          "model_gain", "model_radius", "gain_ratio", "coupling", "controlled",
          "critical_gain_ratio", "spectral_radius", "stable", "efold_time", "period", "cause"})
      EXPECT_TRUE(a["diagnosis"][0].contains(key)) << name << " " << key;
    // Distinct gains of the true plant c = (1, 0.9, 0.7): 1 + 2(0.9 + 0.7) = 4.2, then
    // 1 + 2 (0.9 cos(2 pi/5) + 0.7 cos(4 pi/5)), 1 + 2 (0.9 cos(4 pi/5) + 0.7 cos(8 pi/5)).
    EXPECT_NEAR(a["diagnosis"][0]["true_gain"].get<double>(), 4.2, 1e-12);
    EXPECT_NEAR(a["diagnosis"][2]["true_gain"].get<double>(), -0.0236, 1e-4);
    EXPECT_EQ(a["diagnosis"][2]["frequency"], 2);
    EXPECT_EQ(a["diagnosis"][2]["multiplicity"], 2);
  }
  for (const std::string name : {"qpf-cs1", "qpf-cs2"}) {
    const json& third = arm[name]["diagnosis"][2];
    EXPECT_EQ(third["cause"], "wrong sign") << name;
    EXPECT_FALSE(third["stable"].get<bool>()) << name;
    EXPECT_GT(third["spectral_radius"].get<double>(), 1.0) << name;
    EXPECT_TRUE(third["period"].is_null()) << name;  // a real dominant pole
  }
  EXPECT_EQ(arm["svd"]["diagnosis"][2]["cause"], "not controlled");
  EXPECT_TRUE(arm["svd"]["diagnosis"][2]["critical_gain_ratio"].is_null());

  const std::string md = slurp(dir / "report.md");
  EXPECT_NE(md.find("## Closed-loop diagnosis per direction"), std::string::npos);
  for (const auto& [name, a] : arm) {
    EXPECT_NE(md.find("### " + name + " ("), std::string::npos) << name;
    EXPECT_NE(md.find("figures/diagnosis_" + name + ".svg"), std::string::npos) << name;
    EXPECT_TRUE(fs::exists(dir / "figures" / ("diagnosis_" + name + ".gp"))) << name;
    if (drawn) {
      EXPECT_TRUE(fs::exists(dir / "figures" / ("diagnosis_" + name + ".svg"))) << name;
    }
  }
  EXPECT_NE(md.find("**wrong sign**"), std::string::npos);
  const std::string gp = slurp(dir / "figures" / "diagnosis_qpf-cs1.gp");
  EXPECT_NE(gp.find("title 'wrong sign'"), std::string::npos);
  EXPECT_NE(gp.find("title 'stable'"), std::string::npos);
  EXPECT_EQ(gp.find("title 'over-inversion'"), std::string::npos);  // no such direction
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cdlab::orchestrator
