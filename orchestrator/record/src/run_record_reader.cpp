#include "cdlab/record/run_record_reader.hpp"

#include <sqlite3.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "cdlab/core/structure.hpp"

namespace cdlab::orchestrator {

namespace {

/// Every table `cdlab report` reads; a record without one is from an older cdlab.
constexpr const char* kTables[] = {"run",    "profile",     "applied", "event",     "result_model",
                                   "design", "design_fact", "arm",     "arm_event", "arm_end"};

void skip_spaces(std::string_view text, std::size_t& at) {
  while (at < text.size() && (text[at] == ' ' || text[at] == '\n' || text[at] == '\t')) ++at;
}

/// One array "[x,y,...]" of `text` from `at` on; `at` ends past its ']'.
Eigen::VectorXd parse_array_at(std::string_view text, std::size_t& at, const std::string& what) {
  const auto bad = [&](const char* why) {
    return std::invalid_argument(what + ": not a JSON array of numbers (" + why + ")");
  };
  skip_spaces(text, at);
  if (at >= text.size() || text[at] != '[') throw bad("no '['");
  ++at;
  std::vector<double> values;
  skip_spaces(text, at);
  if (at < text.size() && text[at] == ']') {
    ++at;
    return Eigen::VectorXd(0);
  }
  for (;;) {
    skip_spaces(text, at);
    double x = 0.0;
    // to_chars' shortest text, "nan", "inf" and "-inf" included, reads back to the same bits.
    const auto r = std::from_chars(text.data() + at, text.data() + text.size(), x);
    if (r.ec != std::errc()) throw bad("a value that is no number");
    values.push_back(x);
    at = static_cast<std::size_t>(r.ptr - text.data());
    skip_spaces(text, at);
    if (at >= text.size()) throw bad("no ']'");
    if (text[at] == ']') {
      ++at;
      break;
    }
    if (text[at] != ',') throw bad("no ',' between values");
    ++at;
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

void expect_end(std::string_view text, std::size_t at, const std::string& what) {
  skip_spaces(text, at);
  if (at != text.size()) throw std::invalid_argument(what + ": text after the array");
}

/// Doubles equal to the bit, any NaN equal to any NaN (SQLite keeps NaN as NULL).
bool same_bits(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return true;
  return std::memcmp(&a, &b, sizeof a) == 0;
}

class Statement;

/// The record, opened read-only; every failure names the file.
class Database {
 public:
  explicit Database(const std::string& path) : path_(path) {
    const int rc = sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr);
    if (rc != SQLITE_OK) {
      const std::string msg = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
      sqlite3_close(db_);
      db_ = nullptr;
      throw RunRecordError(path + ": cannot open it (" + msg + ")");
    }
    sqlite3_extended_result_codes(db_, 1);
  }
  ~Database() { sqlite3_close(db_); }
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  [[noreturn]] void fail(const std::string& what, int rc) const {
    if ((rc & 0xff) == SQLITE_NOTADB)
      throw RunRecordError(path_ + ": not an SQLite database (is it a run record of cdlab run?)");
    if ((rc & 0xff) == SQLITE_CORRUPT)
      throw RunRecordError(path_ + ": the SQLite database is corrupt (" + what + ")");
    throw RunRecordError(path_ + ": " + what + " failed: " + sqlite3_errmsg(db_));
  }
  [[noreturn]] void bad(const std::string& what) const {
    throw RunRecordError(path_ + ": " + what);
  }
  sqlite3* handle() const { return db_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

/// A prepared statement and its rows.
class Statement {
 public:
  Statement(const Database& db, const char* sql) : db_(db) {
    if (const int rc = sqlite3_prepare_v2(db.handle(), sql, -1, &st_, nullptr); rc != SQLITE_OK)
      db.fail(std::string("reading (") + sql + ")", rc);
  }
  ~Statement() { sqlite3_finalize(st_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, const std::string& text) {
    if (const int rc = sqlite3_bind_text(st_, i, text.c_str(), static_cast<int>(text.size()),
                                         SQLITE_TRANSIENT);
        rc != SQLITE_OK)
      db_.fail("binding a parameter", rc);
    return *this;
  }
  /// The next row; false at the end.
  bool next() {
    const int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    db_.fail(std::string("reading (") + sqlite3_sql(st_) + ")", rc);
  }
  std::string text(int col) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(st_, col));
    return p != nullptr ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(st_, col)))
                        : std::string();
  }
  long long integer(int col) const { return sqlite3_column_int64(st_, col); }
  /// A REAL column; NULL (how SQLite stores a NaN) is NaN.
  double real(int col) const {
    return sqlite3_column_type(st_, col) == SQLITE_NULL ? NAN : sqlite3_column_double(st_, col);
  }
  Eigen::VectorXd vector(int col, const std::string& what) const {
    try {
      return parse_json_array(text(col), what);
    } catch (const std::invalid_argument& e) {
      db_.bad(e.what());
    }
  }
  Eigen::MatrixXd matrix(int col, const std::string& what) const {
    try {
      return parse_json_matrix(text(col), what);
    } catch (const std::invalid_argument& e) {
      db_.bad(e.what());
    }
  }

 private:
  const Database& db_;
  sqlite3_stmt* st_ = nullptr;
};

void check_tables(const Database& db) {
  std::set<std::string> have;
  Statement st(db, "SELECT name FROM sqlite_schema WHERE type = 'table'");
  while (st.next()) have.insert(st.text(0));
  for (const char* t : kTables)
    if (have.count(t) == 0)
      db.bad(std::string("has no table ") + t +
             " (a record of an older cdlab, or no run record at all); run the scenario again "
             "with this cdlab to get a record `cdlab report` can read");
}

/// Refuses a run that did not end with its "finished" phase event, saying how far it got.
void check_finished(const Database& db, std::size_t arms_in_scenario) {
  bool finished = false, failed = false;
  Statement st(db, "SELECT detail FROM event WHERE kind = 'phase'");
  while (st.next()) {
    const std::string detail = st.text(0);
    finished = finished || detail == "finished";
    failed = failed || detail.rfind("failed", 0) == 0;
  }
  Statement ends(db, "SELECT count(*) FROM arm_end");
  const long long done = ends.next() ? ends.integer(0) : 0;
  if (finished && !failed && static_cast<std::size_t>(done) == arms_in_scenario) return;
  db.bad(std::string("records a run that did not finish (a partial record: ") +
         (failed ? "the run failed" : "it ends without the run's end, as when cdlab was killed") +
         "; " + std::to_string(done) + " of " + std::to_string(arms_in_scenario) +
         " arms complete); `cdlab report` only reports a finished run");
}

core::ProcessModel read_model(const Database& db, Eigen::VectorXd& true_gains) {
  Statement st(db,
               "SELECT version, structure, n, parameters, parameter_covariance, gains, "
               "gain_radius, confident, u, v, tau, theta, noise_variance, true_gains "
               "FROM result_model");
  if (!st.next()) db.bad("table result_model has no row (the run ended before its model)");
  core::ProcessModel m;
  m.version = static_cast<std::uint32_t>(st.integer(0));
  try {
    m.structure = core::structure_kind_from_string(st.text(1));
  } catch (const std::exception&) {
    db.bad("result_model.structure is no structure kind");
  }
  m.n = static_cast<int>(st.integer(2));
  m.parameters = st.vector(3, "result_model.parameters");
  m.parameter_covariance = st.matrix(4, "result_model.parameter_covariance");
  m.gains = st.vector(5, "result_model.gains");
  m.gain_radius = st.vector(6, "result_model.gain_radius");
  const Eigen::VectorXd confident = st.vector(7, "result_model.confident");
  for (Eigen::Index i = 0; i < confident.size(); ++i) m.confident.push_back(confident(i) != 0.0);
  m.u = st.matrix(8, "result_model.u");
  m.v = st.matrix(9, "result_model.v");
  m.tau = st.real(10);
  m.theta = st.real(11);
  m.noise_variance = st.real(12);
  true_gains = st.vector(13, "result_model.true_gains");
  if (st.next()) db.bad("table result_model has more than one row");
  return m;
}

void read_designs(const Database& db, experiment::ExperimentResult& r) {
  // (instance, arm) -> its report; arm "" is the design for the identified model.
  std::map<std::pair<std::string, std::string>, core::DesignReport> reports;
  Statement st(db, "SELECT instance, arm FROM design ORDER BY rowid");
  while (st.next())
    if (!reports.emplace(std::pair{st.text(0), st.text(1)}, core::DesignReport{}).second)
      db.bad("table design holds the design of instance " + st.text(0) + " twice");
  Statement facts(db,
                  "SELECT instance, arm, name, fact_values, unit, text FROM design_fact "
                  "ORDER BY rowid");
  while (facts.next()) {
    const auto it = reports.find({facts.text(0), facts.text(1)});
    if (it == reports.end()) db.bad("table design_fact has a fact of a design not in table design");
    const Eigen::VectorXd v = facts.vector(3, "design_fact.fact_values");
    it->second.facts.push_back({facts.text(2), std::vector<double>(v.data(), v.data() + v.size()),
                                facts.text(5), facts.text(4)});
  }
  for (auto& [key, report] : reports) {
    if (key.second.empty())
      r.designs[key.first] = std::move(report);
    else
      r.arm_designs[key.second][key.first] = std::move(report);
  }
}

/// The recorded samples of one arm in sample order: the first row of each k of the arm in
/// the record's order (a repeated row of a sample never enters its metrics twice).
class SampleStream {
 public:
  SampleStream(const Database& db, const char* sql, const std::string& arm, std::string table)
      : st_(db, sql), table_(std::move(table)) {
    st_.bind(1, arm);
  }
  /// The row of sample k (rows of earlier samples are dropped), or false when there is none.
  bool find(long long k) {
    while (pending_.count(k) == 0 && !exhausted_) {
      if (!st_.next()) {
        exhausted_ = true;
        break;
      }
      const long long rk = st_.integer(0);
      if (rk < k || pending_.count(rk) != 0) continue;
      pending_.emplace(rk, row(rk));
    }
    const auto it = pending_.find(k);
    if (it == pending_.end()) return false;
    current_ = std::move(it->second);
    pending_.erase(pending_.begin(), std::next(it));
    return true;
  }
  struct Row {
    double t = 0.0;
    Eigen::VectorXd a, b;
  };
  const Row& current() const { return current_; }

 private:
  Row row(long long k) const {
    const std::string at = table_ + " (k = " + std::to_string(k) + ")";
    return {st_.real(1), st_.vector(2, at), st_.vector(3, at)};
  }
  Statement st_;
  std::string table_;
  std::map<long long, Row> pending_;
  bool exhausted_ = false;
  Row current_;
};

void check_metrics(const Database& db, const std::string& arm, const experiment::ArmRecorder& rec) {
  Statement st(db,
               "SELECT samples, settled, constraint_violations, sigma_initial, sigma_final, "
               "two_sigma_initial, two_sigma_final, duration, sigma_window_min, "
               "sigma_window_max, max_abs_u, max_bending FROM arm_end WHERE arm = ?1");
  st.bind(1, arm);
  if (!st.next()) db.bad("arm " + arm + " has no row in table arm_end");
  const experiment::ArmMetrics m = rec.metrics();
  std::vector<std::string> differ;
  if (st.integer(0) != rec.samples()) differ.emplace_back("samples");
  if ((st.integer(1) != 0) != m.settled) differ.emplace_back("settled");
  if (st.integer(2) != m.constraint_violations) differ.emplace_back("constraint_violations");
  const std::pair<const char*, double> reals[] = {{"sigma_initial", m.sigma_initial},
                                                  {"sigma_final", m.sigma_final},
                                                  {"two_sigma_initial", m.two_sigma_initial},
                                                  {"two_sigma_final", m.two_sigma_final},
                                                  {"duration", m.duration},
                                                  {"sigma_window_min", m.sigma_window_min},
                                                  {"sigma_window_max", m.sigma_window_max},
                                                  {"max_abs_u", m.max_abs_u},
                                                  {"max_bending", m.max_bending}};
  for (std::size_t i = 0; i < std::size(reals); ++i)
    if (!same_bits(st.real(static_cast<int>(i) + 3), reals[i].second))
      differ.emplace_back(reals[i].first);
  if (st.next()) db.bad("arm " + arm + " has more than one row in table arm_end");
  if (differ.empty()) return;
  std::string list;
  for (const auto& d : differ) list += (list.empty() ? "" : ", ") + d;
  db.bad("replaying the recorded samples of arm " + arm +
         " does not give the metrics the run recorded (table arm_end: " + list + " differ)");
}

/// Arm `name`'s recorder fed every recorded sample of the arm, as the sample joiner fed it.
experiment::ArmRecorder replay_arm(const Database& db, const config::Scenario& s,
                                   const std::string& name, const std::string& controller,
                                   const std::string& constraint_set,
                                   const Eigen::VectorXd& disturbance) {
  experiment::ArmRecorder rec(name, controller, s.constraint_set(constraint_set), disturbance,
                              experiment::settle_rule(s), true);
  SampleStream profiles(db, "SELECT k, t, y_clean, y FROM profile WHERE arm = ?1 ORDER BY rowid",
                        name, "profile");
  SampleStream applied(db, "SELECT k, t, command, u FROM applied WHERE arm = ?1 ORDER BY rowid",
                       name, "applied");
  for (long long k = 0; !rec.done(); ++k) {
    for (const auto& [stream, table] : {std::pair<SampleStream*, const char*>{&profiles, "profile"},
                                        std::pair<SampleStream*, const char*>{&applied, "applied"}})
      if (!stream->find(k))
        db.bad("arm " + name + ": sample " + std::to_string(k) + " is missing from table " + table +
               " (the arm needs it to end)");
    const auto& p = profiles.current();
    const auto& a = applied.current();
    // The held input was applied (no command): the sample's "command" is what was applied.
    const bool commanded = a.a.size() == a.b.size();
    const Eigen::VectorXd& command = commanded ? a.a : a.b;
    rec.add(static_cast<long>(k), p.t, p.a, command, a.b, commanded);
  }
  return rec;
}

}  // namespace

Eigen::VectorXd parse_json_array(std::string_view text, const std::string& what) {
  std::size_t at = 0;
  Eigen::VectorXd v = parse_array_at(text, at, what);
  expect_end(text, at, what);
  return v;
}

Eigen::MatrixXd parse_json_matrix(std::string_view text, const std::string& what) {
  std::size_t at = 0;
  skip_spaces(text, at);
  if (at >= text.size() || text[at] != '[')
    throw std::invalid_argument(what + ": not a JSON array of rows (no '[')");
  ++at;
  std::vector<Eigen::VectorXd> rows;
  skip_spaces(text, at);
  if (at < text.size() && text[at] == ']') {
    ++at;
  } else {
    for (;;) {
      rows.push_back(parse_array_at(text, at, what));
      if (rows.back().size() != rows.front().size())
        throw std::invalid_argument(what + ": rows of different lengths");
      skip_spaces(text, at);
      if (at >= text.size()) throw std::invalid_argument(what + ": no ']' after the rows");
      if (text[at] == ']') {
        ++at;
        break;
      }
      if (text[at] != ',') throw std::invalid_argument(what + ": no ',' between rows");
      ++at;
    }
  }
  expect_end(text, at, what);
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), rows.empty() ? 0 : rows.front().size());
  for (std::size_t r = 0; r < rows.size(); ++r)
    m.row(static_cast<Eigen::Index>(r)) = rows[r].transpose();
  return m;
}

RecordedRun read_run_record(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw RunRecordError(path + ": no such file (a run folder of `cdlab run` has run.sqlite)");
  if (!std::filesystem::is_regular_file(path, ec))
    throw RunRecordError(path + ": not a regular file");
  const Database db(path);
  check_tables(db);

  RecordedRun out;
  std::string scenario_name, toml;
  {
    Statement st(db, "SELECT run_id, scenario, seed, scenario_toml FROM run");
    if (!st.next()) db.bad("table run has no row");
    out.run_id = st.text(0);
    scenario_name = st.text(1);
    const std::string seed = st.text(2);
    const auto [end, ec] = std::from_chars(seed.data(), seed.data() + seed.size(), out.result.seed);
    if (seed.empty() || ec != std::errc() || end != seed.data() + seed.size())
      db.bad("table run's seed is not a decimal number in 0..18446744073709551615, got '" +
             seed.substr(0, 40) + "'");
    toml = st.text(3);
    if (st.next()) db.bad("table run has more than one row");
  }
  out.scenario =
      config::parse_scenario(toml, path + " (table run, scenario_toml)", config::FileAccess::none);
  const config::Scenario& s = out.scenario;
  if (s.name != scenario_name)
    db.bad("the scenario text in table run is not that of the scenario the run names");
  check_finished(db, s.run.arms.size());

  experiment::ExperimentResult& r = out.result;
  r.scenario = s.name;
  r.model = read_model(db, r.true_gains);
  read_designs(db, r);

  Statement arms(db,
                 "SELECT idx, name, controller, constraint_set, model, disturbance FROM arm "
                 "ORDER BY idx");
  while (arms.next()) {
    const std::string name = arms.text(1);
    if (r.arms.size() >= s.run.arms.size() ||
        arms.integer(0) != static_cast<long long>(r.arms.size()) ||
        s.run.arms[r.arms.size()].name != name)
      db.bad("table arm does not list the scenario's arms in order");
    const Eigen::VectorXd d = arms.vector(5, "arm.disturbance (arm " + name + ")");
    experiment::ArmRecorder rec = [&] {
      try {
        return replay_arm(db, s, name, arms.text(2), arms.text(3), d);
      } catch (const std::invalid_argument& e) {
        // ArmRecorder refuses what the live run could not have built (a bad settle rule).
        db.bad("arm " + name + ": " + e.what());
      }
    }();
    check_metrics(db, name, rec);
    Statement events(db,
                     "SELECT k, t, kind, detail, to_controller FROM arm_event WHERE arm = ?1 "
                     "ORDER BY rowid");
    events.bind(1, name);
    while (events.next())
      rec.event({static_cast<long>(events.integer(0)), events.real(1), events.text(2),
                 events.text(3), events.text(4)});
    r.arms.push_back(rec.metrics());
    r.arms.back().model = arms.text(4);
    r.records.push_back(std::move(rec));
  }
  if (r.arms.size() != s.run.arms.size())
    db.bad("table arm lists " + std::to_string(r.arms.size()) + " of the scenario's " +
           std::to_string(s.run.arms.size()) + " arms");
  return out;
}

}  // namespace cdlab::orchestrator
