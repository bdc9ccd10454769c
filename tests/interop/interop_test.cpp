// A second DDS implementation reads and drives a run (ctest -R interop). The Fast DDS side is
// cdlab-fastdds-peer (fastdds_peer.cpp), generated from idl/cdlab.idl by fastddsgen and linked
// with Fast DDS only; the cdlab side is the real `cdlab run`, or the real cdlab-plant driven
// by this test as orchestrator. Domains 170 (controller), 171 (observer), 172 (start gate) and
// 173 (the foreign-controller recipe of docs/INTEROP.md, as written there).

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "line_format.hpp"
#include "plant_harness.hpp"
#include "run_harness.hpp"

namespace {

namespace fs = std::filesystem;
using cdlab::test::fresh_dir;
using cdlab::test::kBin;
using cdlab::test::slurp;
using cdlab::test::wait_for_text;
using namespace std::chrono_literals;

using interop::bits_of;

std::uint64_t parse_bits(const std::string& hex) { return std::stoull(hex, nullptr, 16); }

/// One sample as the Fast DDS side wrote it (fastdds_peer.cpp's line format), doubles as bits.
struct Seen {
  std::string kind;  // profile, applied, sent
  unsigned long long k = 0;
  std::uint64_t t = 0;
  std::string controller;  // hex of the id (applied)
  unsigned flags = 0;
  std::vector<std::uint64_t> a, b;  // profile: y, y_clean; applied: u, command; sent: u
};

std::vector<std::uint64_t> read_vector(std::istringstream& in) {
  std::size_t n = 0;
  in >> n;
  std::vector<std::uint64_t> v(n);
  for (auto& x : v) {
    std::string h;
    in >> h;
    x = parse_bits(h);
  }
  return v;
}

std::vector<Seen> read_seen(const fs::path& file) {
  std::vector<Seen> out;
  std::istringstream lines(slurp(file));
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream in(line);
    Seen s;
    in >> s.kind >> s.k;
    std::string h;
    if (s.kind == "profile") {
      in >> h;
      s.t = parse_bits(h);
      s.a = read_vector(in);
      s.b = read_vector(in);
    } else if (s.kind == "applied") {
      in >> h >> s.controller >> s.flags;
      s.t = parse_bits(h);
      s.a = read_vector(in);
      s.b = read_vector(in);
    } else if (s.kind == "sent") {
      s.a = read_vector(in);
    } else {
      ADD_FAILURE() << "unknown line from the Fast DDS side: " << line;
      continue;
    }
    if (in.fail()) ADD_FAILURE() << "malformed line from the Fast DDS side: " << line;
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::uint64_t> json_bits(const char* text) {
  std::vector<std::uint64_t> v;
  for (const auto& x : nlohmann::json::parse(text != nullptr ? text : "[]"))
    v.push_back(bits_of(x.get<double>()));
  return v;
}

struct RecordRow {
  std::string arm;
  unsigned long long k = 0;
  std::uint64_t t = 0;
  std::string controller;
  unsigned flags = 0;
  std::vector<std::uint64_t> a, b;
};

/// Rows of table `profile` (a = y, b = y_clean) or `applied` (a = u, b = command), in order.
std::vector<RecordRow> record_rows(const fs::path& db_path, bool applied) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  const char* sql =
      applied ? "SELECT arm, k, t, controller, flags, u, command FROM applied ORDER BY rowid"
              : "SELECT arm, k, t, '', 0, y, y_clean FROM profile ORDER BY rowid";
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &st, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  std::vector<RecordRow> rows;
  while (st != nullptr && sqlite3_step(st) == SQLITE_ROW) {
    RecordRow r;
    r.arm = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    r.k = static_cast<unsigned long long>(sqlite3_column_int64(st, 1));
    r.t = bits_of(sqlite3_column_double(st, 2));
    r.controller = reinterpret_cast<const char*>(sqlite3_column_text(st, 3));
    r.flags = static_cast<unsigned>(sqlite3_column_int64(st, 4));
    r.a = json_bits(reinterpret_cast<const char*>(sqlite3_column_text(st, 5)));
    r.b = json_bits(reinterpret_cast<const char*>(sqlite3_column_text(st, 6)));
    rows.push_back(std::move(r));
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return rows;
}

/// table `published`: (arm, topic) -> the plant's count.
std::map<std::pair<std::string, std::string>, unsigned long long> published(
    const fs::path& db_path) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(
      sqlite3_prepare_v2(db, "SELECT arm, topic, count FROM published WHERE component = 'plant'",
                         -1, &st, nullptr),
      SQLITE_OK);
  std::map<std::pair<std::string, std::string>, unsigned long long> out;
  while (st != nullptr && sqlite3_step(st) == SQLITE_ROW)
    out[{reinterpret_cast<const char*>(sqlite3_column_text(st, 0)),
         reinterpret_cast<const char*>(sqlite3_column_text(st, 1))}] =
        static_cast<unsigned long long>(sqlite3_column_int64(st, 2));
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

/// The phases of a run as the Fast DDS reader saw them: a phase starts where k falls back.
std::vector<std::vector<Seen>> phases_of(const std::vector<Seen>& seen, const std::string& kind) {
  std::vector<std::vector<Seen>> phases;
  long long last = -1;
  for (const auto& s : seen) {
    if (s.kind != kind) continue;
    if (phases.empty() || static_cast<long long>(s.k) < last) phases.emplace_back();
    phases.back().push_back(s);
    last = static_cast<long long>(s.k);
  }
  return phases;
}

/// The record's phases in order, each with its rows.
std::vector<std::pair<std::string, std::vector<RecordRow>>> record_phases(
    const std::vector<RecordRow>& rows) {
  std::vector<std::pair<std::string, std::vector<RecordRow>>> out;
  for (const auto& r : rows) {
    if (out.empty() || out.back().first != r.arm) out.emplace_back(r.arm, std::vector<RecordRow>{});
    out.back().second.push_back(r);
  }
  return out;
}

// A Fast DDS observer joins first; `cdlab run --wait-readers 1` holds the run until its
// readers matched, so it gets every sample, and the plant's published counts tell it nothing
// was lost.
TEST(Interop, FastDdsObserverReadsEveryProfileAndAppliedInputBitForBit) {
  const int domain = CDLAB_TEST_DOMAIN + 1;
  const fs::path dir = fresh_dir("observer", "interop");
  const std::string partition = "interop-" + std::to_string(::getpid());
  cdlab::orchestrator::ChildProcess reader(
      "cdlab-fastdds-peer",
      {kBin + "/cdlab-fastdds-peer", "read", "--domain", std::to_string(domain), "--partition",
       partition, "--out", (dir / "seen.txt").string()},
      (dir / "reader.log").string());
  const int rc = cdlab::test::run_cdlab(
      {"run", "paper-5x5", "--domain", std::to_string(domain), "--partition", partition,
       "--wait-readers", "1", "--wait-readers-timeout", "60", "--out", (dir / "run").string()},
      dir / "cdlab.log", 600);
  ASSERT_EQ(rc, 0) << slurp(dir / "cdlab.log");
  const std::string log = slurp(dir / "cdlab.log");
  EXPECT_TRUE(cdlab::test::contains(log,
                                    "start gate open: 1 reader(s) of cdlab_Profile, 1 of "
                                    "cdlab_AppliedInput outside the run"))
      << log;
  // The run is over and the plant wrote its last samples: give the reader a moment to take
  // them, then end it (SIGTERM: it closes its file).
  std::this_thread::sleep_for(1s);
  reader.stop();
  const auto seen = read_seen(dir / "seen.txt");
  const fs::path db = dir / "run" / "run.sqlite";
  const auto counts = published(db);

  for (const bool applied : {false, true}) {
    SCOPED_TRACE(applied ? "AppliedInput" : "Profile");
    const auto rec = record_phases(record_rows(db, applied));
    const auto got = phases_of(seen, applied ? "applied" : "profile");
    ASSERT_FALSE(rec.empty());
    ASSERT_EQ(got.size(), rec.size()) << "phases seen by Fast DDS vs recorded";
    std::size_t compared = 0;
    for (std::size_t p = 0; p < rec.size(); ++p) {
      const auto& [arm, rows] = rec[p];
      SCOPED_TRACE("phase " + arm);
      // No loss: the observer got as many samples as the plant says it wrote.
      const auto c = counts.find({arm, applied ? "cdlab_AppliedInput" : "cdlab_Profile"});
      ASSERT_NE(c, counts.end()) << "no published count for " << arm;
      EXPECT_EQ(got[p].size(), c->second);
      // Every recorded sample is in the observer's stream, equal bit for bit (the plant runs
      // past the sample an arm settled at; those are published, not recorded).
      std::map<unsigned long long, const Seen*> by_k;
      for (const auto& s : got[p]) by_k.emplace(s.k, &s);  // the first of a repeated k
      for (const auto& r : rows) {
        const auto it = by_k.find(r.k);
        ASSERT_NE(it, by_k.end()) << "sample " << r.k << " never reached Fast DDS";
        const Seen& s = *it->second;
        EXPECT_EQ(s.t, r.t) << "k " << r.k;
        EXPECT_EQ(s.a, r.a) << "k " << r.k;
        EXPECT_EQ(s.b, r.b) << "k " << r.k;
        if (applied) {
          EXPECT_EQ(s.controller, interop::hex_text(r.controller)) << "k " << r.k;
          EXPECT_EQ(s.flags, r.flags) << "k " << r.k;
        }
        ++compared;
      }
    }
    // paper-5x5: identification and three arms of hundreds of samples each.
    EXPECT_GT(compared, 1000u);
  }
}

// Without an observer the gate stays shut: the run's own readers (orchestrator, controllers)
// do not count, and the run fails after the timeout naming the counts and the flag.
TEST(Interop, StartGateWithoutObserverFailsNamingTheCounts) {
  const int domain = CDLAB_TEST_DOMAIN + 2;
  const fs::path dir = fresh_dir("gate", "interop");
  const int rc =
      cdlab::test::run_cdlab({"run", "paper-5x5", "--domain", std::to_string(domain), "--partition",
                              "gate-" + std::to_string(::getpid()), "--wait-readers", "1",
                              "--wait-readers-timeout", "1.5", "--out", (dir / "run").string()},
                             dir / "cdlab.log", 120);
  EXPECT_EQ(rc, 1);
  const std::string log = slurp(dir / "cdlab.log");
  EXPECT_TRUE(cdlab::test::contains(
      log,
      "start gate: 0 reader(s) of cdlab_Profile and 0 of cdlab_AppliedInput outside the "
      "run's components"))
      << log;
  EXPECT_TRUE(cdlab::test::contains(log, "--wait-readers")) << log;
  // Refused values of the flag, before anything starts.
  EXPECT_NE(
      cdlab::test::run_cdlab({"run", "paper-5x5", "--wait-readers", "65"}, dir / "bad.log", 30), 0);
  EXPECT_TRUE(cdlab::test::contains(slurp(dir / "bad.log"), "--wait-readers"))
      << slurp(dir / "bad.log");
}

// A Fast DDS controller driven by hand (--active: it owns every sample, as a plant driven by
// hand takes every source) owns the plant's commands (EXCLUSIVE ownership) and answers every
// Profile in lockstep: each command is applied as sent.
TEST(Interop, FastDdsControllerDrivesThePlantInLockstep) {
  const fs::path dir = fresh_dir("controller", "interop");
  plant_test::PlantHarness h;
  h.drop_command_writer();
  cdlab::orchestrator::ChildProcess controller(
      "cdlab-fastdds-peer",
      {kBin + "/cdlab-fastdds-peer", "control", "--domain", std::to_string(CDLAB_TEST_DOMAIN),
       "--partition", h.partition(), "--active", "--samples", "100", "--idle-exit", "20", "--out",
       (dir / "sent.txt").string()},
      (dir / "controller.log").string());
  ASSERT_TRUE(wait_for_text(dir / "controller.log", "matched the plant", 30s, &controller))
      << slurp(dir / "controller.log");
  cdlab::plant::ArmSetup setup;
  setup.arm = "interop";
  setup.constraint_set = "CS-1";
  setup.disturbance_on = true;
  setup.noise_on = false;
  const auto reset = h.reset("interop-run", 7, setup);
  ASSERT_TRUE(reset && reset->kind == cdlab_msg_STATUS_READY) << (reset ? reset->detail : "none");
  const auto start = h.start(100);
  ASSERT_TRUE(start && start->kind == cdlab_msg_STATUS_READY) << (start ? start->detail : "none");

  std::vector<plant_test::AppliedRecord> applied;
  while (applied.size() < 100) {
    auto a = h.next_applied(20s);
    ASSERT_TRUE(a) << "AppliedInput " << applied.size() << " never came; "
                   << slurp(dir / "controller.log");
    applied.push_back(*a);
  }
  ASSERT_EQ(controller.wait(20s).value_or(-1), 0) << slurp(dir / "controller.log");
  const auto sent = read_seen(dir / "sent.txt");
  ASSERT_EQ(sent.size(), 100u);
  for (std::size_t k = 0; k < 100; ++k) {
    SCOPED_TRACE("sample " + std::to_string(k));
    const auto& a = applied[k];
    EXPECT_EQ(a.k, k);
    EXPECT_EQ(a.controller_id, "fastdds");
    EXPECT_EQ(a.flags, 0u) << a.reason;  // not rejected, held, clipped or bent
    ASSERT_EQ(sent[k].k, k);
    std::vector<std::uint64_t> command, u;
    for (Eigen::Index i = 0; i < a.command.size(); ++i) command.push_back(bits_of(a.command(i)));
    for (Eigen::Index i = 0; i < a.u.size(); ++i) u.push_back(bits_of(a.u(i)));
    EXPECT_EQ(command, sent[k].a);  // received as sent
    EXPECT_EQ(u, sent[k].a);        // applied as sent
  }
  // And the plant says it wrote what this test read: 100 AppliedInputs in this arm.
  const auto last =
      h.wait_status([](const plant_test::StatusRecord& s) { return s.state == "finished"; }, 10s);
  EXPECT_TRUE(last) << "the plant never finished";
}

// ------------------------------------------------------------ the recipe of docs/INTEROP.md

/// The body of the first ```toml block of docs/INTEROP.md (the scenario snippet of "A foreign
/// controller"); empty when there is none.
std::string interop_doc_snippet() {
  const std::string doc = slurp(CDLAB_INTEROP_DOC);
  const std::string open = "\n```toml\n";
  const auto at = doc.find(open);
  if (at == std::string::npos) return {};
  const auto body = at + open.size();
  const auto end = doc.find("\n```", body);
  if (end == std::string::npos) return {};
  return doc.substr(body, end - body + 1);
}

/// A JSON array of numbers from the run record.
std::vector<double> json_numbers(const std::string& text) {
  return nlohmann::json::parse(text.empty() ? "[]" : text).get<std::vector<double>>();
}

// docs/INTEROP.md "A foreign controller", followed as written: the shipped paper-5x5-table1
// with the document's snippet appended, cdlab-fastdds-peer found on PATH, `cdlab check`, then
// `cdlab run`. The arm of the Fast DDS controller must have run closed loop under it: every
// sample applied from "fastdds", none refused or held, each command the integral law of the
// recorded profile (u_k = u_{k-1} - G y_k, G from the snippet's args), and sigma reduced.
TEST(Interop, ForeignControllerRecipeOfTheDocRunsAsWritten) {
  const int domain = CDLAB_TEST_DOMAIN + 3;
  const fs::path dir = fresh_dir("recipe", "interop");
  const std::string snippet = interop_doc_snippet();
  ASSERT_FALSE(snippet.empty()) << "no ```toml block in " << CDLAB_INTEROP_DOC;
  ASSERT_TRUE(cdlab::test::contains(snippet, "[controllers.fastdds]")) << snippet;
  ASSERT_TRUE(cdlab::test::contains(snippet, "command = \"cdlab-fastdds-peer\"")) << snippet;
  // The gain the law uses: the snippet's args = ["control", "--gain", "G"].
  const std::string gain_flag = "\"--gain\", \"";
  const auto g_at = snippet.find(gain_flag);
  ASSERT_NE(g_at, std::string::npos) << snippet;
  const double gain = std::stod(snippet.substr(g_at + gain_flag.size()));
  ASSERT_GT(gain, 0.0);

  const fs::path scenario = cdlab::test::write_file(
      dir / "my.toml", cdlab::test::shipped_scenario("paper-5x5-table1") + "\n" + snippet);
  // "with cdlab-fastdds-peer on PATH": the children of this test inherit it.
  const char* old_path = std::getenv("PATH");
  ASSERT_EQ(::setenv("PATH", (kBin + ":" + (old_path != nullptr ? old_path : "")).c_str(), 1), 0);

  ASSERT_EQ(cdlab::test::run_cdlab({"check", scenario.string()}, dir / "check.log", 60), 0)
      << slurp(dir / "check.log");
  // A setting the peer does not take is refused by its --check-scenario, through cdlab check.
  std::string bad_snippet = snippet;
  bad_snippet.insert(bad_snippet.find('\n', bad_snippet.find("[controllers.fastdds]")) + 1,
                     "gian = 0.5\n");
  const fs::path bad = cdlab::test::write_file(
      dir / "bad.toml", cdlab::test::shipped_scenario("paper-5x5-table1") + "\n" + bad_snippet);
  EXPECT_NE(cdlab::test::run_cdlab({"check", bad.string()}, dir / "bad.log", 60), 0);
  EXPECT_TRUE(cdlab::test::contains(slurp(dir / "bad.log"), "controllers.fastdds.gian"))
      << slurp(dir / "bad.log");

  const fs::path out = dir / "run";
  const int rc = cdlab::test::run_cdlab(
      {"run", scenario.string(), "--domain", std::to_string(domain), "--partition",
       "recipe-" + std::to_string(::getpid()), "--out", out.string()},
      dir / "run.log", 600);
  ASSERT_EQ(rc, 0) << slurp(dir / "run.log") << slurp(out / "logs" / "fastdds.log");

  // The design the orchestrator waits for after identification, from the Fast DDS side.
  cdlab::test::RunDb db(out / "run.sqlite");
  ASSERT_TRUE(db.is_open()) << db.error();
  EXPECT_EQ(db.number("SELECT count(*) FROM event WHERE kind = 'design' AND detail LIKE "
                      "'%\"controller\":\"fastdds\"%'"),
            1);
  // The arm's samples: every one applied from the foreign controller, none refused or held.
  const auto applied = cdlab::test::applied_rows(out / "run.sqlite", "fastdds");
  ASSERT_GT(applied.size(), 500u);
  const auto profiles = db.query("SELECT k, y FROM profile WHERE arm = 'fastdds' ORDER BY k");
  ASSERT_TRUE(profiles);
  std::map<long long, std::vector<double>> y_at;
  for (const auto& r : *profiles) y_at.emplace(std::stoll(r[0]), json_numbers(r[1]));
  std::vector<double> previous(applied.front().u.size(), 0.0);  // u_{-1} = 0 (PROTOCOL.md)
  std::size_t checked = 0;
  for (std::size_t i = 0; i < applied.size(); ++i) {
    const auto& a = applied[i];
    SCOPED_TRACE("sample " + std::to_string(a.k));
    ASSERT_EQ(a.k, static_cast<long long>(i));
    EXPECT_EQ(a.controller, "fastdds");
    EXPECT_EQ(a.flags & (cdlab_msg_APPLIED_REJECTED | cdlab_msg_APPLIED_HELD_NO_OWNER), 0)
        << a.reason;
    const auto y = y_at.find(a.k);
    ASSERT_NE(y, y_at.end());
    ASSERT_EQ(a.command.size(), previous.size());
    ASSERT_EQ(y->second.size(), previous.size());
    // Feedback: the command is the law applied to the measured profile of the same sample.
    for (std::size_t j = 0; j < previous.size(); ++j)
      EXPECT_NEAR(a.command[j], previous[j] - gain * y->second[j], 1e-12) << "actuator " << j;
    previous = a.u;
    ++checked;
  }
  EXPECT_EQ(checked, applied.size());
  // And the loop it closed did something: the arm's sigma went down.
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  const nlohmann::json* arm = nullptr;
  for (const auto& a : summary.at("arms"))
    if (a.at("name") == "fastdds") arm = &a;
  ASSERT_NE(arm, nullptr) << "no arm fastdds in summary.json";
  EXPECT_EQ(arm->at("controller"), "fastdds");
  EXPECT_LT(arm->at("sigma_final").get<double>(), arm->at("sigma_initial").get<double>());
}

}  // namespace
