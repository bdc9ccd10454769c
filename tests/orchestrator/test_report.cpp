// The run folder of in-process results (write_run_folder, no DDS): 2-sigma beside sigma, the
// steady-state fields, the spatial spectra and their bands, the time x position maps, and the
// summary report.md opens with.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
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

fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("cdlab-report-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool gnuplot_installed() { return fs::exists("/usr/bin/gnuplot"); }

/// The arm objects of summary.json by name.
std::map<std::string, json> arms_of(const json& summary) {
  std::map<std::string, json> out;
  for (const auto& a : summary["arms"]) out[a["name"].get<std::string>()] = a;
  return out;
}

/// The checks every arm's spectrum passes: Parseval (the components sum to the total), the
/// bands sum to the total, and the total is sigma_final^2 (every sample of the window kept).
void expect_consistent_spectrum(const json& arm, bool every_sample_kept) {
  const std::string name = arm["name"];
  ASSERT_TRUE(arm.contains("spectrum")) << name;
  const json& sp = arm["spectrum"];
  const double total = sp["total"];
  double sum = 0.0;
  for (const auto& p : sp["power"]) sum += p.get<double>();
  EXPECT_NEAR(sum, total, 1e-12 * total) << name;
  if (every_sample_kept) {
    const double sigma = arm["sigma_final"];
    EXPECT_NEAR(total, sigma * sigma, 1e-9 * sigma * sigma) << name;
  }
  if (sp["band_known"].get<bool>()) {
    const double m = sp["manipulated"]["power"], l = sp["left_alone"]["power"];
    EXPECT_NEAR(m + l, total, 1e-12 * total) << name;
    EXPECT_NEAR(sp["manipulated"]["share"].get<double>() + sp["left_alone"]["share"].get<double>(),
                1.0, 1e-12)
        << name;
    EXPECT_EQ(sp["manipulated"]["two_sigma"].get<double>(), 2.0 * std::sqrt(m)) << name;
  }
}

// paper-5x5-table1 (seed 1): summary.json carries 2-sigma (exactly twice sigma), the
// steady-state fields and a spectrum per arm whose band is the one each design moves: the SVD
// design leaves the third gain (k = 2, wrong sign, interval across zero: paper Table 1) alone
// and controls k = 0, 1; QPF moves every direction; report.md opens with the summary naming
// the arm of lowest 2-sigma; the spectrum and map figures are written (and drawn).
TEST(RunFolder, Table1SummaryJsonSpectraMapsAndReport) {
  const auto s = config::load_scenario("paper-5x5-table1");
  const auto r = experiment::run_in_process(s, 1, true);
  const fs::path dir = fresh_dir("table1");
  const bool drawn = write_run_folder((dir / "run").string(), s, r);
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  auto arm = arms_of(j);
  ASSERT_EQ(arm.size(), r.arms.size());
  for (const auto& rec : r.records) EXPECT_EQ(rec.series_stride(), 1);
  for (auto& [name, a] : arm) {
    EXPECT_EQ(a["two_sigma_initial"].get<double>(), 2.0 * a["sigma_initial"].get<double>()) << name;
    EXPECT_EQ(a["two_sigma_final"].get<double>(), 2.0 * a["sigma_final"].get<double>()) << name;
    EXPECT_TRUE(a["settled"].is_boolean()) << name;
    EXPECT_GT(a["duration"].get<double>(), 0.0) << name;
    EXPECT_LE(a["sigma_window_min"].get<double>(), a["sigma_window_max"].get<double>()) << name;
    EXPECT_EQ(a["model"], "identified") << name;
    expect_consistent_spectrum(a, true);
    EXPECT_EQ(a["spectrum"]["basis"], "fourier");
    EXPECT_EQ(a["spectrum"]["power"].size(), 3u);  // k = 0, 1, 2 of n = 5
  }
  EXPECT_EQ(arm["svd"]["spectrum"]["manipulated_share"].get<std::vector<double>>(),
            (std::vector<double>{1.0, 1.0, 0.0}));
  EXPECT_GT(arm["svd"]["spectrum"]["left_alone"]["power"].get<double>(), 0.0);
  for (const std::string q : {"qpf-cs1", "qpf-cs2"}) {
    EXPECT_EQ(arm[q]["spectrum"]["manipulated_share"].get<std::vector<double>>(),
              (std::vector<double>{1.0, 1.0, 1.0}))
        << q;
    EXPECT_NEAR(arm[q]["spectrum"]["left_alone"]["share"].get<double>(), 0.0, 1e-12) << q;
  }
  EXPECT_TRUE(arm["loopshaping"]["spectrum"]["band_known"].get<bool>());
  // CS-1 is |u| <= 1, l_b = 2: limit_use is the fraction of those the arm reached.
  EXPECT_NEAR(arm["qpf-cs1"]["limit_use"]["u"].get<double>(),
              arm["qpf-cs1"]["max_abs_u"].get<double>() / 1.0, 1e-15);
  EXPECT_NEAR(arm["qpf-cs2"]["limit_use"]["bending"].get<double>(),
              arm["qpf-cs2"]["max_bending"].get<double>() / 10.0, 1e-15);

  // The winner: the arm of lowest 2-sigma final, from the in-process metrics.
  const experiment::ArmMetrics* best = &r.arms.front();
  for (const auto& a : r.arms)
    if (2.0 * a.sigma_final < 2.0 * best->sigma_final) best = &a;
  const std::string report = slurp(dir / "run" / "report.md");
  const std::string head = "# cdlab report: paper-5x5-table1\n\n**Summary**";
  EXPECT_EQ(report.rfind(head, 0), 0u) << report.substr(0, 400);
  const std::size_t winner = report.find("**Winner: " + best->name + "**");
  EXPECT_LT(winner, report.find(s.description)) << report.substr(0, 800);
  EXPECT_NE(report.find("## Spatial spectrum"), std::string::npos);
  EXPECT_NE(report.find("## Time x position maps"), std::string::npos);
  EXPECT_NE(report.find("| 2-sigma final |"), std::string::npos);

  const fs::path figs = dir / "run" / "figures";
  for (const auto& a : r.arms)
    for (const std::string stem : {"spectrum_", "map_"})
      for (const std::string ext : {".gp", ".dat"})
        EXPECT_TRUE(fs::exists(figs / (stem + a.name + ext))) << stem << a.name << ext;
  const std::string map_gp = slurp(figs / "map_svd.gp");
  EXPECT_NE(map_gp.find("title 'paper-5x5-table1, svd: time x position'"), std::string::npos)
      << map_gp;
  EXPECT_NE(map_gp.find("with image"), std::string::npos);
  // The map holds the kept samples, every stride-th for at most 600 times, at all 5 positions.
  const long kept = static_cast<long>(r.records.front().times().size());
  const long stride = (kept + 599) / 600;
  std::ifstream map_dat(figs / "map_svd.dat");
  std::string line;
  long rows = 0;
  while (std::getline(map_dat, line))
    if (!line.empty() && line[0] != '#') ++rows;
  EXPECT_EQ(rows, (kept + stride - 1) / stride * 5) << kept << " kept samples";
  EXPECT_LE(rows, 600 * 5);
  if (gnuplot_installed()) {
    EXPECT_TRUE(drawn) << slurp(figs / "gnuplot.log");
    EXPECT_TRUE(fs::exists(figs / "spectrum_svd.svg"));
    EXPECT_TRUE(fs::exists(figs / "map_qpf-cs2.svg"));
  }
  fs::remove_all(dir);
}

experiment::ArmMetrics metrics(const std::string& name, const std::string& cs, double two_sigma) {
  experiment::ArmMetrics a;
  a.name = name;
  a.controller = "ctl";
  a.constraint_set = cs;
  a.sigma_initial = 0.5;
  a.two_sigma_initial = 1.0;
  a.sigma_final = two_sigma / 2.0;
  a.two_sigma_final = two_sigma;
  a.sigma_window_min = a.sigma_window_max = a.sigma_final;
  a.duration = 60.0;
  a.max_abs_u = 0.5;
  a.max_bending = 0.2;
  a.samples = a.commanded = 600;  // closed loop: every applied input a command
  return a;
}

// An arm that never closed the loop (every command refused by the plant's guard, the input
// held) is named as failed, with the refused sources and counts, and is never the winner
// however low its 2-sigma; summary.json and the stdout table say the same. A run that worked
// has none of these keys (its summary.json bytes are those of before).
TEST(RunFolder, OpenLoopArmFailsAndIsNeverCrowned) {
  const auto s = config::load_scenario("paper-5x5-table1");
  auto r = experiment::run_in_process(s, 1, true);
  ASSERT_GE(r.arms.size(), 2u);
  {
    const fs::path dir = fresh_dir("closed");
    write_run_folder((dir / "run").string(), s, r);
    const json j = json::parse(slurp(dir / "run" / "summary.json"));
    EXPECT_FALSE(j.contains("failed_arms"));
    EXPECT_FALSE(j.contains("refused_commands"));
    EXPECT_EQ(sigma_table(s, r).find("FAILED"), std::string::npos);
    fs::remove_all(dir);
  }
  experiment::ArmMetrics& open = r.arms.front();
  const std::string name = open.name;
  open.commanded = 0;
  open.two_sigma_final = 1e-6;  // the lowest: a wrong rule would crown it
  open.sigma_final = 5e-7;
  r.records.front().event(
      {0, 0.0, "refused", "plant refused 301 command(s) from 'intruder' (none applied)", {}});
  const fs::path dir = fresh_dir("open-loop");
  write_run_folder((dir / "run").string(), s, r);
  const std::string report = slurp(dir / "run" / "report.md");
  const std::string summary = report.substr(0, report.find(s.description));
  EXPECT_NE(summary.find("- **Failed: arm " + name + "** never closed the loop: none of its " +
                         std::to_string(open.samples) + " applied inputs came from a command"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("**Refused commands** (the plant's command guard; none applied): arm " +
                         name + ": plant refused 301 command(s) from 'intruder'"),
            std::string::npos)
      << summary;
  EXPECT_EQ(summary.find("**Winner: " + name + "**"), std::string::npos) << summary;
  EXPECT_NE(summary.find("**Winner: "), std::string::npos) << summary;
  EXPECT_EQ(summary.find("Every arm settled."), std::string::npos) << summary;
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  ASSERT_TRUE(j.contains("failed_arms")) << j.dump();
  ASSERT_EQ(j["failed_arms"].size(), 1u);
  EXPECT_EQ(j["failed_arms"][0]["arm"], name);
  ASSERT_EQ(j["refused_commands"].size(), 1u);
  EXPECT_NE(j["refused_commands"][0].get<std::string>().find("'intruder'"), std::string::npos);
  const std::string table = sigma_table(s, r);
  EXPECT_NE(table.find("OPEN LOOP"), std::string::npos) << table;
  EXPECT_NE(table.find("FAILED: arm " + name + " never closed the loop"), std::string::npos)
      << table;
  EXPECT_NE(table.find("refused: arm " + name + ": plant refused 301"), std::string::npos) << table;

  // Every arm open loop: no winner at all.
  for (auto& a : r.arms) a.commanded = 0;
  write_run_folder((dir / "all").string(), s, r);
  const std::string all = slurp(dir / "all" / "report.md");
  EXPECT_NE(all.find("- **No winner:** no arm closed the loop with finite results."),
            std::string::npos)
      << all.substr(0, 2000);
  EXPECT_EQ(all.find("**Winner:"), std::string::npos);
  fs::remove_all(dir);
}

// Hand-made metrics with known answers: the winner and its margins (an oracle arm apart), an
// arm that broke a limit, one within 5% of the bending limit (and one at 94%: not near), one
// unsettled with its window range in place of a final number.
TEST(RunFolder, SummaryNamesWinnerLimitsAndUnsettledArms) {
  const auto s = config::load_scenario("paper-5x5-table1");  // CS-1: |u| <= 1, l_b 2; CS-2: 10, 10
  experiment::ExperimentResult r;
  r.scenario = s.name;
  r.seed = 1;
  r.model = experiment::identify_in_process(s, 1);
  r.true_gains = config::true_gains(s);
  auto beta = metrics("beta", "CS-1", 0.2);
  beta.constraint_violations = 3;
  auto gamma = metrics("gamma", "CS-1", 0.3);
  gamma.max_bending = 1.92;  // 96% of l_b = 2
  auto delta = metrics("delta", "CS-2", 0.4);
  delta.max_abs_u = 9.4;  // 94% of 10: not near
  delta.settled = false;
  delta.sigma_window_min = 0.19;
  delta.sigma_window_max = 0.21;
  delta.duration = 600.0;
  // An oracle arm (true model) is ranked apart, however low its 2-sigma.
  auto omega = metrics("omega", "CS-1", 0.05);
  omega.model = "true";
  // Not in order: the winner is found, not taken first.
  r.arms = {beta, omega, metrics("alpha", "CS-1", 0.1), gamma, delta};
  const fs::path dir = fresh_dir("summary");
  write_run_folder((dir / "run").string(), s, r);
  const std::string report = slurp(dir / "run" / "report.md");
  const std::string summary = report.substr(0, report.find(s.description));
  EXPECT_NE(summary.find("**Winner: alpha** (ctl at CS-1), 2-sigma 0.1000: 0.1000 (50.0%) below "
                         "the runner-up beta (0.2000); 0.9000 (90.0%) below the initial "
                         "disturbance (1.0000)."),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("- With the true model (oracle arm, not a controller a mill can run): "
                         "best omega, 2-sigma 0.0500.\n"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("**Broke a limit** (the plant clipped the commands): beta (3 commands "
                         "outside CS-1)."),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("gamma (max bending 1.9200 = 96% of l_b)"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("delta (max |u|"), std::string::npos) << summary;
  EXPECT_NE(summary.find("**Did not settle:** delta (2-sigma 0.3800–0.4200 over its last window, "
                         "after 600.0 time units)."),
            std::string::npos)
      << summary;
  // A few lines: heading, blank, winner, oracle, limits (two lines here), settling.
  EXPECT_LE(std::count(summary.begin(), summary.end(), '\n'), 10) << summary;
  // The closed-loop table: the unsettled arm's range instead of a final number.
  EXPECT_NE(report.find("| unsettled: 0.1900–0.2100 | unsettled: 0.3800–0.4200 |"),
            std::string::npos)
      << report;
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  auto arm = arms_of(j);
  EXPECT_FALSE(arm["delta"]["settled"].get<bool>());
  EXPECT_EQ(arm["delta"]["sigma_window_max"].get<double>(), 0.21);
  EXPECT_TRUE(arm["gamma"]["limit_use"]["near_bending"].get<bool>());
  EXPECT_FALSE(arm["delta"]["limit_use"]["near_u"].get<bool>());
  EXPECT_NEAR(arm["delta"]["limit_use"]["u"].get<double>(), 0.94, 1e-15);
  // The stdout table marks it too.
  const std::string table = sigma_table(s, r);
  EXPECT_NE(table.find("UNSETTLED after 600.0"), std::string::npos) << table;
  fs::remove_all(dir);
}

// A general (non-circulant) plant: spectra on the plant's pseudo-SVD directions, the SVD's band
// a subspace of the identified model's directions (shares between 0 and 1), bands summing to
// the total.
TEST(RunFolder, GeneralPlantSpectraOnPseudoSvdDirections) {
  const std::string text =
      "[scenario]\nname = \"general-3\"\n[plant]\nn = 3\nstructure = \"general\"\n"
      "matrix = [[1.0, 0.4, 0.1], [0.3, 1.2, 0.2], [0.05, 0.35, 0.9]]\n"
      "noise_variance = 0.0004\n"
      "[disturbance]\nkind = \"flat-ar1\"\nrho = 0.5\nsigma = 0.1\n"
      "[identification]\ntests = 3\nactuators_per_test = [[0], [1], [2]]\nalpha = 0.5\n"
      "[run]\nduration = 10.0\nsettle_window = 2.0\n"
      "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\n"
      "[[arms]]\nname = \"qpf-cs1\"\ncontroller = \"qpf\"\n";
  const auto s = config::parse_scenario(text, "general");
  const auto r = experiment::run_in_process(s, 2, true);
  const fs::path dir = fresh_dir("general");
  write_run_folder((dir / "run").string(), s, r);
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  for (const auto& a : j["arms"]) {
    expect_consistent_spectrum(a, true);
    EXPECT_EQ(a["spectrum"]["basis"], "pseudo-svd");
    EXPECT_EQ(a["spectrum"]["power"].size(), 3u);
    ASSERT_TRUE(a["spectrum"]["band_known"].get<bool>()) << a["name"];
    for (const auto& sh : a["spectrum"]["manipulated_share"]) {
      EXPECT_GE(sh.get<double>(), -1e-12);
      EXPECT_LE(sh.get<double>(), 1.0 + 1e-12);
    }
  }
  EXPECT_TRUE(fs::exists(dir / "run" / "figures" / "spectrum_svd.gp"));
  fs::remove_all(dir);
}

// An oracle arm's band is the one its design for the TRUE model moves: with the plant's own
// gains (radii 0) every sign is known, so the SVD controls all five directions of paper-5x5
// (k = 0, 1, 2), and the QPF oracle arms move everything.
TEST(RunFolder, OracleArmBandIsTheTrueModelDesigns) {
  auto s = config::load_scenario("paper-5x5");
  config::ArmSpec arm;
  arm.name = "svd-true";
  arm.controller = "svd";
  arm.constraint_set = "CS-1";
  arm.model = "true";
  s.run.arms.push_back(arm);
  const auto r = experiment::run_in_process(s, 1, true);
  const fs::path dir = fresh_dir("oracle");
  write_run_folder((dir / "run").string(), s, r);
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  auto arms = arms_of(j);
  ASSERT_TRUE(arms.count("svd-true"));
  EXPECT_EQ(arms["svd-true"]["model"], "true");
  const json& sp = arms["svd-true"]["spectrum"];
  EXPECT_EQ(sp["manipulated_share"].get<std::vector<double>>(),
            (std::vector<double>{1.0, 1.0, 1.0}))
      << sp;
  EXPECT_NE(sp["band_source"].get<std::string>().find("true model"), std::string::npos) << sp;
  for (auto& [name, a] : arms) {
    expect_consistent_spectrum(a, true);
    if (a["model"] == "true") {
      EXPECT_TRUE(a["spectrum"]["band_known"].get<bool>()) << name;
    }
  }
  fs::remove_all(dir);
}

// An external controller's manipulated directions are unknown: its arm's spectrum has no band,
// says why, and its figure still draws the spectrum.
TEST(RunFolder, ExternalControllerBandIsUnknown) {
  const auto base = config::load_scenario("paper-5x5-table1");
  auto r = experiment::run_in_process(base, 1, true);
  auto s = base;
  config::ControllerSpec ext;
  ext.name = "ext";
  ext.kind = "ext";
  ext.command = "/nonexistent/ext-controller";
  s.controllers["ext"] = ext;
  config::ArmSpec arm;
  arm.name = "ext-arm";
  arm.controller = "ext";
  arm.constraint_set = "CS-1";
  s.run.arms.push_back(arm);
  // Its samples: the svd arm's, recorded again under the external arm's name.
  const auto& svd = r.records.front();
  experiment::ArmRecorder rec("ext-arm", "ext", s.constraint_set("CS-1"), svd.disturbance(),
                              experiment::settle_rule(s), true);
  for (std::size_t k = 0; k < svd.times().size() && !rec.done(); ++k)
    rec.add(static_cast<long>(k), svd.times()[k], svd.outputs()[k], svd.inputs()[k],
            svd.inputs()[k]);
  r.arms.push_back(rec.metrics());
  r.records.push_back(std::move(rec));
  const fs::path dir = fresh_dir("external");
  write_run_folder((dir / "run").string(), s, r);
  const json j = json::parse(slurp(dir / "run" / "summary.json"));
  auto arms = arms_of(j);
  const json& sp = arms["ext-arm"]["spectrum"];
  EXPECT_FALSE(sp["band_known"].get<bool>());
  EXPECT_TRUE(sp["manipulated"].is_null());
  EXPECT_NE(sp["band_source"].get<std::string>().find("external controller"), std::string::npos)
      << sp;
  // The same profiles as the svd arm: the same spectrum.
  EXPECT_EQ(sp["power"], arms["svd"]["spectrum"]["power"]);
  const std::string gp = slurp(dir / "run" / "figures" / "spectrum_ext-arm.gp");
  EXPECT_NE(gp.find("title 'band unknown'"), std::string::npos) << gp;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cdlab::orchestrator
