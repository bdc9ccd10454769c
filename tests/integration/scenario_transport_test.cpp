// How a scenario travels (docs/DESIGN.md §7 "Matrix files"): the process that read it from
// disk resolves plant.matrix_file and sends the matrix inline; a component never opens a file
// a DDS message names, and no Status quotes one. Also: the gnuplot scripts of a run folder
// hold every scenario string as one quoted literal, and `cdlab check` refuses names outside
// the safe set.
//
// Domains: the plant tests use CDLAB_TEST_DOMAIN (25); `cdlab run` of the general-structure
// scenario uses domain 58.

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "cdlab/experiment/metrics.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "cdlab/process/child_process.hpp"
#include "cdlab/report/gnuplot.hpp"
#include "cdlab/report/run_folder.hpp"
#include "plant_harness.hpp"
#include "run_harness.hpp"

// config bounds a run's memory with the number of samples the recorder keeps per arm.
static_assert(static_cast<std::size_t>(cdlab::config::limits::kKeptSeriesSamples) ==
              cdlab::experiment::ArmRecorder::kMaxSeriesSamples);

namespace fs = std::filesystem;
using cdlab::orchestrator::ChildProcess;
using nlohmann::json;
using plant_test::PlantHarness;
using namespace cdlab::test;

namespace {

constexpr int kRunDomain = 58;
const std::string kSecret = "SECRET-7d2e-root:$6$saltsalt$hash";

/// A 3-lane general-structure scenario identified by one bump test per actuator.
std::string general_scenario(const std::string& name, const std::string& matrix_line) {
  return "[scenario]\nname = \"" + name + "\"\n[plant]\nn = 3\nstructure = \"general\"\n" +
         matrix_line +
         "\nnoise_variance = 0.0004\n"
         "[disturbance]\nkind = \"flat-ar1\"\nrho = 0.5\nsigma = 0.1\n"
         "[identification]\ntests = 3\nactuators_per_test = [[0], [1], [2]]\nalpha = 0.5\n"
         "[run]\nduration = 10.0\nsettle_window = 2.0\n"
         "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\n"
         "[[arms]]\nname = \"qpf-cs1\"\ncontroller = \"qpf\"\n";
}

const char* kMatrix =
    "# interaction matrix, one row per line\n"
    "1.0, 0.4, 0.1\n0.3, 1.2, 0.2\n0.05, 0.35, 0.9\n";

/// Every Status detail the harness has seen, one per line.
std::string all_details(PlantHarness& h) {
  std::string out;
  for (const auto& s : h.poll_status()) out += s.detail + "\n";
  return out;
}

}  // namespace

// RESET with plant.matrix_file naming a secret file: FAULT naming the key, nothing of the file
// in any Status; a FIFO or /dev/zero gets the same answer at once (nothing is opened). The
// plant stays up and arms with the matrix inline, and its Profiles are those of a plant built
// from the file on disk, bit for bit.
TEST(ScenarioTransport, PlantRefusesAMatrixFileInResetAndTakesTheMatrixInline) {
  const fs::path dir = fresh_dir("plant", "transport");
  write_file(dir / "secret.txt", kSecret + "\n1 0 0\n");
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  PlantHarness h;
  const cdlab::plant::ArmSetup setup{"svd", "CS-1", true, true};
  for (const std::string& file :
       std::vector<std::string>{(dir / "secret.txt").string(), (dir / "fifo").string(),
                                std::string("/dev/zero"), std::string("secret.txt")}) {
    const auto answer = h.reset("transport", 3, setup,
                                general_scenario("transport", "matrix_file = \"" + file + "\""));
    ASSERT_TRUE(answer.has_value()) << "no answer to RESET naming " << file;
    EXPECT_EQ(answer->kind, cdlab_msg_STATUS_FAULT) << answer->detail;
    EXPECT_NE(answer->detail.find("plant.matrix_file"), std::string::npos) << answer->detail;
    EXPECT_NE(answer->detail.find("inline"), std::string::npos) << answer->detail;
  }
  const std::string details = all_details(h);
  EXPECT_EQ(details.find("SECRET"), std::string::npos) << details;
  EXPECT_EQ(details.find("salt"), std::string::npos) << details;

  // What `cdlab run` sends: the scenario read from disk, its matrix inline.
  write_file(dir / "g.txt", kMatrix);
  write_file(dir / "general.toml", general_scenario("transport", "matrix_file = \"g.txt\""));
  const auto s = cdlab::config::load_scenario((dir / "general.toml").string());
  ASSERT_EQ(s.source.find("matrix_file"), std::string::npos);
  const auto ready = h.reset("transport", 3, setup, s.source);
  ASSERT_TRUE(ready.has_value());
  ASSERT_EQ(ready->kind, cdlab_msg_STATUS_READY) << ready->detail;
  ASSERT_EQ(h.start()->kind, cdlab_msg_STATUS_READY);

  cdlab::plant::PlantSimulator ref(cdlab::plant::scenario_plant_settings(s, setup.constraint_set));
  cdlab::plant::reset_for_arm(ref, s, 3, setup);
  for (unsigned long long k = 0; k < 15; ++k) {
    const auto p = h.profile(k);
    ASSERT_TRUE(p.has_value()) << "no Profile " << k;
    EXPECT_TRUE(plant_test::bits_equal(p->y, ref.measure())) << "y differs at sample " << k;
    // A step on actuator k % 3 makes every column of G show in y.
    Eigen::VectorXd u = Eigen::VectorXd::Zero(3);
    u(static_cast<Eigen::Index>(k % 3)) = 0.5;
    h.command(k, u);
    const auto a = h.next_applied();
    ASSERT_TRUE(a.has_value() && a->k == k) << "no AppliedInput " << k;
    ref.apply(u);
    ref.advance();
  }
  fs::remove_all(dir);
}

// A general-structure scenario with its matrix in a file beside it runs end to end through
// `cdlab run`: the run record keeps the self-contained text, and the numbers are those of the
// in-process path that read the file itself.
TEST(ScenarioTransport, GeneralStructureScenarioRunsEndToEnd) {
  const fs::path dir = fresh_dir("run", "transport");
  write_file(dir / "g.txt", kMatrix);
  write_file(dir / "general.toml", general_scenario("general-3", "matrix_file = \"g.txt\""));
  const fs::path out = dir / "out";
  ASSERT_EQ(run_cdlab({"run", (dir / "general.toml").string(), "--seed", "5", "--out", out.string(),
                       "--domain", std::to_string(kRunDomain), "--partition",
                       "transport-" + std::to_string(::getpid())},
                      dir / "cdlab.log"),
            0)
      << slurp(dir / "cdlab.log");

  const json j = json::parse(slurp(out / "summary.json"));
  const auto s = cdlab::config::load_scenario((dir / "general.toml").string());
  const auto in = cdlab::experiment::run_in_process(s, 5, false);
  ASSERT_EQ(j["arms"].size(), in.arms.size());
  for (std::size_t i = 0; i < in.arms.size(); ++i) {
    const auto& a = j["arms"][i];
    EXPECT_EQ(a["name"], in.arms[i].name);
    EXPECT_TRUE(std::isfinite(a["sigma_final"].get<double>()));
    EXPECT_EQ(a["sigma_final"].get<double>(), in.arms[i].sigma_final) << in.arms[i].name;
    EXPECT_EQ(a["sigma_initial"].get<double>(), in.arms[i].sigma_initial) << in.arms[i].name;
  }

  // The run record holds the text the components got: the matrix, no file name.
  const RunDb db(out / "run.sqlite");
  ASSERT_TRUE(db.is_open()) << db.error();
  const auto rows = db.query("SELECT scenario_toml FROM run");
  ASSERT_TRUE(rows.has_value()) << db.error();
  ASSERT_FALSE(rows->empty()) << "no row in table run";
  const std::string recorded = rows->front().front();
  EXPECT_EQ(recorded.find("matrix_file"), std::string::npos) << recorded;
  const auto again = cdlab::config::parse_scenario(recorded, "<record>");
  EXPECT_EQ((again.plant.matrix - s.plant.matrix).cwiseAbs().maxCoeff(), 0.0);
  fs::remove_all(dir);
}

// Whatever the string, gnuplot reads the literal back as that string (control characters as
// spaces): nothing after it becomes a command. Checked with gnuplot itself when installed.
TEST(ScenarioTransport, GnuplotStringsCannotBreakOut) {
  using cdlab::orchestrator::gnuplot_string;
  EXPECT_EQ(gnuplot_string("paper-5x5"), "'paper-5x5'");
  EXPECT_EQ(gnuplot_string("it's"), "'it''s'");
  EXPECT_EQ(gnuplot_string("a\nsystem 'id'"), "'a system ''id'''");
  const std::vector<std::string> hostile = {"x'; system 'touch pwned'; print '",
                                            "a\nsystem \"touch pwned\"",
                                            "back\\slash\\'",
                                            "\"double\" `cmd` $(cmd) @macro",
                                            "tab\there\rcr",
                                            "end'"};
  const fs::path dir = fresh_dir("gnuplot", "transport");
  if (!fs::exists("/usr/bin/gnuplot")) {
    fs::remove_all(dir);
    GTEST_SKIP() << "gnuplot is not installed";
  }
  std::string script = "set print 'out.txt'\n";
  for (const auto& h : hostile) script += "print " + gnuplot_string(h) + "\n";
  write_file(dir / "t.gp", script);
  ChildProcess gp("gnuplot", {"/usr/bin/gnuplot", "t.gp"}, (dir / "gnuplot.log").string(),
                  dir.string());
  ASSERT_EQ(gp.wait(std::chrono::seconds(30)).value_or(-1), 0) << slurp(dir / "gnuplot.log");
  EXPECT_FALSE(fs::exists(dir / "pwned"));
  std::ifstream in(dir / "out.txt");
  for (const auto& h : hostile) {
    std::string expect = h;
    for (char& c : expect)
      if (static_cast<unsigned char>(c) < 0x20) c = ' ';
    std::string line;
    ASSERT_TRUE(std::getline(in, line)) << "no line for " << h;
    EXPECT_EQ(line, expect);
  }
  fs::remove_all(dir);
}

// Names that would reach a file name or a gnuplot title are refused by `cdlab check`, naming
// the key; one inside the safe set passes, and its run folder's scripts draw with gnuplot.
TEST(ScenarioTransport, CheckRefusesUnsafeNamesAndSafeOnesDraw) {
  const fs::path dir = fresh_dir("names", "transport");
  const std::string matrix = "matrix = [[1.0, 0.4, 0.1], [0.3, 1.2, 0.2], [0.05, 0.35, 0.9]]";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"scenario.name", general_scenario("x'y", matrix)},
      {"scenario.name", general_scenario("x\\ny", matrix)},
      {"arms[0].name", [&] {
         std::string t = general_scenario("ok", matrix);
         t.replace(t.find("name = \"svd\""), 12, "name = \"s\\\"; system 'id'\"");
         return t;
       }()}};
  for (const auto& [key, text] : bad) {
    write_file(dir / "bad.toml", text);
    EXPECT_EQ(run_cdlab({"check", (dir / "bad.toml").string()}, dir / "check.log"), 2);
    const std::string log = slurp(dir / "check.log");
    EXPECT_NE(log.find(key + ":"), std::string::npos) << log;
  }

  const auto s = cdlab::config::parse_scenario(general_scenario("a_b.c-d", matrix), "names");
  const auto r = cdlab::experiment::run_in_process(s, 1, true);  // with time series
  const bool drawn = cdlab::orchestrator::write_run_folder((dir / "run").string(), s, r);
  const std::string gp = slurp(dir / "run" / "figures" / "final_profiles.gp");
  EXPECT_NE(gp.find("set title 'a_b.c-d: final profiles'"), std::string::npos) << gp;
  EXPECT_NE(gp.find("title 'qpf-cs1'"), std::string::npos) << gp;
  const std::string time_gp = slurp(dir / "run" / "figures" / "time_qpf-cs1.gp");
  EXPECT_NE(time_gp.find("title 'a_b.c-d, qpf-cs1'"), std::string::npos) << time_gp;
  EXPECT_NE(time_gp.find("'time_qpf-cs1.dat' using"), std::string::npos) << time_gp;
  if (fs::exists("/usr/bin/gnuplot")) {
    EXPECT_TRUE(drawn) << slurp(dir / "run" / "figures" / "gnuplot.log");
    EXPECT_TRUE(fs::exists(dir / "run" / "figures" / "time_qpf-cs1.svg"));
  }
  fs::remove_all(dir);
}

// `cdlab swap` for a sample at or beyond the end of an arm is refused, also for a later arm
// (kept until it starts) and for the largest sample index (which a signed cast once turned
// into sample -1, "scheduled"); the run goes on.
TEST(ScenarioTransport, SwapBeyondTheArmsEndIsRefused) {
  const fs::path dir = fresh_dir("swap", "transport");
  std::string text = general_scenario(
      "swap-end", "matrix = [[1.0, 0.4, 0.1], [0.3, 1.2, 0.2], [0.05, 0.35, 0.9]]");
  text.replace(text.find("duration = 10.0"), 15, "duration = 300.0");  // 3000 samples per arm
  write_file(dir / "s.toml", text);
  const std::string partition = "swap-end-" + std::to_string(::getpid());
  const std::vector<std::string> where = {"--domain", std::to_string(kRunDomain), "--partition",
                                          partition};
  std::vector<std::string> argv{"run", (dir / "s.toml").string(), "--out", (dir / "out").string()};
  argv.insert(argv.end(), where.begin(), where.end());
  const auto run = start_cdlab(argv, dir / "run.log");
  // The later arm qpf-cs1 has samples 0..2999.
  for (const std::string& at : std::vector<std::string>{"3000", "18446744073709551615"}) {
    std::vector<std::string> swap{"swap", "--to", "svd", "--arm", "qpf-cs1", "--at-sample", at};
    swap.insert(swap.end(), where.begin(), where.end());
    const fs::path log = dir / ("swap-" + at + ".log");
    EXPECT_EQ(run_cdlab(swap, log, 60), 1) << slurp(log);
    EXPECT_NE(slurp(log).find("outside arm qpf-cs1"), std::string::npos) << slurp(log);
  }
  std::vector<std::string> ok{"swap", "--to", "svd", "--arm", "qpf-cs1", "--at-sample", "2999"};
  ok.insert(ok.end(), where.begin(), where.end());
  EXPECT_EQ(run_cdlab(ok, dir / "swap-ok.log", 60), 0) << slurp(dir / "swap-ok.log");
  ASSERT_EQ(run->wait(std::chrono::seconds(300)).value_or(-1), 0) << slurp(dir / "run.log");
  const json j = json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_EQ(j["arms"].size(), 2u);
  fs::remove_all(dir);
}
