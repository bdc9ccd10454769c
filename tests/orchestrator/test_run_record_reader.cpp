// The run record read back (run_record_reader.hpp, no DDS): a small record written through
// RunRecord the way a run writes it gives back the result the "live" side had, bit for bit,
// and the run folder written from either is the same; the replay takes each sample once and
// in sample order; broken records are refused with the file named and nothing of its text.

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "cdlab/record/run_record.hpp"
#include "cdlab/record/run_record_reader.hpp"
#include "cdlab/report/run_folder.hpp"

namespace fs = std::filesystem;

namespace cdlab::orchestrator {
namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("cdlab-reader-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void exec(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(h, sql.c_str(), nullptr, nullptr, &err);
  const std::string msg = err != nullptr ? err : "";
  sqlite3_free(err);
  sqlite3_close(h);
  ASSERT_EQ(rc, SQLITE_OK) << msg;
}

/// The message read_run_record throws for `path` (empty when it does not throw).
std::string refusal(const fs::path& path) {
  try {
    (void)read_run_record(path.string());
  } catch (const RunRecordError& e) {
    return e.what();
  }
  return {};
}

// Two short arms (at least 10, at most 20 samples of 0.1, window 5).
const char* const kScenario =
    "[scenario]\nname = \"tiny\"\ndescription = \"reader test\"\n"
    "[plant]\nn = 5\nstructure = \"circulant\"\nparameters = [1.0, 0.9, 0.7]\ntau = 1.0\n"
    "theta = 0.2\nsample_time = 0.1\nnoise_variance = 0.04\n"
    "[constraint_sets.CS-1]\nu_min = -1.0\nu_max = 1.0\nbend_limit = 2.0\n"
    "[disturbance]\nkind = \"flat-ar1\"\nrho = 0.5\nsigma = 0.1\n"
    "[identification]\ntests = 5\nactuators = [2]\nalpha = 1.0\nconstraint_set = \"CS-1\"\n"
    "[run]\nmin_duration = 1.0\nmax_duration = 2.0\nsettle_window = 0.5\n"
    "settle_tolerance = 0.01\n"
    "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n"
    "[[arms]]\nname = \"qpf\"\ncontroller = \"qpf\"\nconstraint_set = \"CS-1\"\n"
    "swaps = [{at = 0.5, to = \"svd\"}]\n";

/// A record as a run writes it, and the result the live run had in memory.
struct Written {
  config::Scenario s;
  experiment::ExperimentResult live;
};

/// Writes `path`. The samples are random (the reader does not care what made them) with:
/// in arm "qpf" a repeated Profile of sample 3 (other values: the first must count) and the
/// Profile of 2 after both, the AppliedInputs of samples 6 and 7 in swapped order, a held input at
/// sample 2 (no command: the applied u is its command, and it breaks CS-1), and rows past the arm's
/// end.
Written write_record(const fs::path& path, bool finish = true,
                     std::uint64_t seed = (1ULL << 63) + 5) {
  Written w{config::parse_scenario(kScenario, "tiny"), {}};
  const config::Scenario& s = w.s;
  experiment::ExperimentResult& r = w.live;
  r.scenario = s.name;
  r.seed = seed;  // the default is beyond int64: the record must give it back
  r.model = experiment::identify_in_process(s, 7);
  r.model.parameter_covariance = Eigen::MatrixXd::Identity(3, 3) / 3.0;
  r.true_gains = config::true_gains(s);
  r.designs = experiment::design_reports(s, r.model);
  // Facts the JSON of summary.json could not carry exactly: a NaN, a denormal, 1/3.
  r.designs["qpf"].add("odd", {std::numeric_limits<double>::quiet_NaN(), 4.9e-324, 1.0 / 3.0}, "1",
                       "a text");
  r.arm_designs["qpf"]["svd"].add("lambda", {0.1 + 0.2}, "time");

  RunRecord rec(path.string());
  rec.run("tiny-run", s.name, r.seed, 0, "p", s.source);
  rec.result_model(r.model, r.true_gains);
  for (const auto& [name, report] : r.designs) rec.design(name, "", name, "identified", 1, report);
  rec.design("svd", "qpf", "svd", "true", 1, r.arm_designs["qpf"]["svd"]);

  std::mt19937_64 gen(42);
  std::normal_distribution<double> normal(0.0, 0.3);
  const auto random = [&] {
    Eigen::VectorXd v(5);
    for (auto& x : v) x = normal(gen);
    return v;
  };
  const Eigen::VectorX<bool> none = Eigen::VectorX<bool>::Zero(5);
  for (std::size_t a = 0; a < s.run.arms.size(); ++a) {
    const config::ArmSpec& arm = s.run.arms[a];
    const bool odd = arm.name == "qpf";
    const Eigen::VectorXd d = random();
    experiment::ArmRecorder live(arm.name, arm.controller, s.constraint_set(arm.constraint_set), d,
                                 experiment::settle_rule(s), true);
    rec.arm(static_cast<int>(a), arm.name, arm.controller, arm.constraint_set, arm.model, d);
    struct Sample {
      double t;
      Eigen::VectorXd y, command, u;
    };
    std::vector<Sample> samples;
    const long long n = config::arm_samples(s) + 3;  // 3 rows past the end
    for (long long k = 0; k < n; ++k) {
      Sample x{0.1 * static_cast<double>(k), random(), random(), random()};
      if (odd && k == 2) {
        x.command.resize(0);
        x.u(0) = 3.0;  // beyond u_max = 1
      }
      samples.push_back(x);
    }
    const auto profile = [&](long long k) {
      rec.profile(arm.name, k, samples[k].t, samples[k].y + random(), samples[k].y);
    };
    const auto applied = [&](long long k) {
      rec.applied(arm.name, k, samples[k].t, arm.controller, samples[k].command, samples[k].u, none,
                  0, "");
    };
    for (long long k = 0; k < n; ++k) {
      if (!odd || k != 2) profile(k);
      if (odd && k == 3) {
        rec.profile(arm.name, k, samples[k].t, random(), random());  // a repeat, never used
        profile(2);  // late: both rows of 3 are read before 2 is found
      }
      if (odd && k == 6) continue;
      applied(k);
      if (odd && k == 7) applied(6);
    }
    for (long long k = 0; !live.done(); ++k) {
      const Sample& x = samples[static_cast<std::size_t>(k)];
      live.add(static_cast<long>(k), x.t, x.y, x.command.size() == x.u.size() ? x.command : x.u,
               x.u);
      if (odd && k == 5) {
        live.event({5, x.t, "swap", "to svd at k = 5", "svd"});
        rec.arm_event(arm.name, live.events().back());
      }
    }
    r.arms.push_back(live.metrics());
    r.arms.back().model = arm.model;
    rec.arm_end(arm.name, live.samples(), r.arms.back());
    r.records.push_back(std::move(live));
    if (!finish) break;
  }
  if (finish) rec.event("end", 0, 0.0, "phase", "finished");
  rec.close();
  return w;
}

TEST(RunRecordReader, JsonArraysRoundTripExactly) {
  Eigen::VectorXd v(6);
  v << 1.0 / 3.0, -0.0, 4.9e-324, 1e308, std::numeric_limits<double>::infinity(),
      std::numeric_limits<double>::quiet_NaN();
  const Eigen::VectorXd back = parse_json_array(json_array(v), "v");
  ASSERT_EQ(back.size(), v.size());
  for (Eigen::Index i = 0; i < 5; ++i) EXPECT_TRUE(same_bits(back(i), v(i))) << i;
  EXPECT_TRUE(std::isnan(back(5)));
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, 0.1;
  EXPECT_EQ(parse_json_matrix(json_matrix(m), "m"), m);
  EXPECT_EQ(parse_json_matrix(json_matrix(Eigen::MatrixXd()), "m").size(), 0);
  for (const char* bad : {"", "[", "[1,]", "[1 2]", "[1]x", "[x]", "1"})
    EXPECT_THROW(parse_json_array(bad, "v"), std::invalid_argument) << bad;
  EXPECT_THROW(parse_json_matrix("[[1,2],[3]]", "m"), std::invalid_argument);
}

// The result back from the record equals the live one to the bit, and so do the run folders
// written from each (gnuplot or not: the same calls).
TEST(RunRecordReader, GivesBackTheLiveResultAndItsRunFolder) {
  const fs::path dir = fresh_dir("roundtrip");
  const Written w = write_record(dir / "run.sqlite");
  const RecordedRun got = read_run_record((dir / "run.sqlite").string());
  const auto& live = w.live;
  const auto& r = got.result;
  EXPECT_EQ(got.run_id, "tiny-run");
  EXPECT_EQ(got.scenario.name, "tiny");
  EXPECT_EQ(r.seed, live.seed);
  EXPECT_EQ(r.model.gains, live.model.gains);
  EXPECT_EQ(r.model.gain_radius, live.model.gain_radius);
  EXPECT_EQ(r.model.parameter_covariance, live.model.parameter_covariance);
  EXPECT_EQ(r.model.confident, live.model.confident);
  EXPECT_EQ(r.model.version, live.model.version);
  EXPECT_EQ(r.model.noise_variance, live.model.noise_variance);
  EXPECT_EQ(r.true_gains, live.true_gains);
  ASSERT_EQ(r.designs.size(), live.designs.size());
  const core::DesignFact* odd = r.designs.at("qpf").find("odd");
  ASSERT_NE(odd, nullptr);
  EXPECT_TRUE(std::isnan(odd->values[0]));
  EXPECT_TRUE(same_bits(odd->values[1], 4.9e-324));
  EXPECT_TRUE(same_bits(odd->values[2], 1.0 / 3.0));
  EXPECT_EQ(odd->unit, "1");
  EXPECT_EQ(odd->text, "a text");
  EXPECT_EQ(r.arm_designs.at("qpf").at("svd").number("lambda"), 0.1 + 0.2);
  ASSERT_EQ(r.arms.size(), 2u);
  for (std::size_t a = 0; a < 2; ++a) {
    const auto &x = r.arms[a], &y = live.arms[a];
    EXPECT_EQ(x.name, y.name);
    EXPECT_TRUE(same_bits(x.sigma_final, y.sigma_final)) << x.name;
    EXPECT_TRUE(same_bits(x.max_abs_u, y.max_abs_u)) << x.name;
    EXPECT_EQ(x.constraint_violations, y.constraint_violations) << x.name;
    EXPECT_EQ(r.records[a].samples(), live.records[a].samples());
    EXPECT_EQ(r.records[a].times(), live.records[a].times());
    EXPECT_EQ(r.records[a].outputs(), live.records[a].outputs());
    EXPECT_EQ(r.records[a].inputs(), live.records[a].inputs());
  }
  // The held input at sample 2 of "qpf" broke CS-1 as its command: counted.
  EXPECT_GE(r.arms[1].constraint_violations, 1);
  ASSERT_EQ(r.records[1].events().size(), 1u);
  EXPECT_EQ(r.records[1].events()[0].to, "svd");

  write_run_folder((dir / "live").string(), w.s, live);
  write_run_folder((dir / "again").string(), got.scenario, r);
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir / "live")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), dir / "live");
    EXPECT_EQ(slurp(e.path()), slurp(dir / "again" / rel)) << rel;
    ++files;
  }
  EXPECT_GT(files, 5u);
  fs::remove_all(dir);
}

/// `select seed from run` as the sqlite3 shell prints it.
std::string seed_as_stored(const fs::path& db) {
  sqlite3* h = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db.string().c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(h, "SELECT seed FROM run", -1, &st, nullptr), SQLITE_OK);
  std::string out;
  if (sqlite3_step(st) == SQLITE_ROW)
    out = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
  sqlite3_finalize(st);
  sqlite3_close(h);
  return out;
}

// Every uint64 seed, 2^63 and above too, is stored as the decimal the user gave (not the
// negative two's-complement an INTEGER would show) and reads back exactly.
TEST(RunRecordReader, StoresAndReadsBackEverySeedExactly) {
  const fs::path dir = fresh_dir("seeds");
  for (const std::uint64_t seed :
       {std::uint64_t{0}, std::uint64_t{(1ULL << 63) - 1}, std::uint64_t{1ULL << 63},
        std::numeric_limits<std::uint64_t>::max()}) {
    SCOPED_TRACE(seed);
    const fs::path db = dir / ("run-" + std::to_string(seed) + ".sqlite");
    write_record(db, true, seed);
    EXPECT_EQ(seed_as_stored(db), std::to_string(seed));
    EXPECT_EQ(read_run_record(db.string()).result.seed, seed);
  }
  // A seed that is no uint64 decimal (one past the top, a sign, an old record's -1) is refused.
  const fs::path db = dir / "run.sqlite";
  for (const char* bad : {"18446744073709551616", "-1", "+1", "1e3", ""}) {
    write_record(db);
    exec(db, std::string("UPDATE run SET seed = '") + bad + "'");
    const std::string msg = refusal(db);
    EXPECT_NE(msg.find("seed is not a decimal number"), std::string::npos) << bad << ": " << msg;
  }
  fs::remove_all(dir);
}

TEST(RunRecordReader, RefusesAReplayThatDoesNotGiveTheRecordedMetrics) {
  const fs::path dir = fresh_dir("tampered");
  write_record(dir / "run.sqlite");
  exec(dir / "run.sqlite", "UPDATE arm_end SET sigma_final = sigma_final * (1 + 1e-15)");
  const std::string msg = refusal(dir / "run.sqlite");
  EXPECT_NE(msg.find("sigma_final"), std::string::npos) << msg;
  EXPECT_NE(msg.find((dir / "run.sqlite").string()), std::string::npos) << msg;
  // A missing sample is named.
  write_record(dir / "run.sqlite");
  exec(dir / "run.sqlite", "DELETE FROM applied WHERE arm = 'svd' AND k = 4");
  EXPECT_NE(refusal(dir / "run.sqlite").find("sample 4 is missing from table applied"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(RunRecordReader, RefusesBrokenRecordsNamingTheFile) {
  const fs::path dir = fresh_dir("broken");
  const fs::path db = dir / "run.sqlite";
  std::string msg = refusal(db);
  EXPECT_NE(msg.find(db.string() + ": no such file"), std::string::npos) << msg;

  {
    std::ofstream out(db);
    out << "SECRET-CONTENT of a text file that is no database, long enough for SQLite\n";
  }
  msg = refusal(db);
  EXPECT_NE(msg.find("not an SQLite database"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("SECRET"), std::string::npos) << msg;

  write_record(db);
  exec(db, "DROP TABLE arm_event");
  msg = refusal(db);
  EXPECT_NE(msg.find("has no table arm_event"), std::string::npos) << msg;
  EXPECT_NE(msg.find("older cdlab"), std::string::npos) << msg;

  write_record(db, /*finish=*/false);
  msg = refusal(db);
  EXPECT_NE(msg.find("did not finish"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1 of 2 arms"), std::string::npos) << msg;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cdlab::orchestrator
