#include "cdlab/record/run_record.hpp"

#include <charconv>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <vector>

namespace cdlab::orchestrator {

std::string json_array(const Eigen::VectorXd& v) {
  // The shortest text that reads back to the same double (std::to_chars), not %.17g: it is
  // several times faster on the recording path of every sample and the record is smaller.
  std::string s;
  s.reserve(static_cast<std::size_t>(v.size()) * 24 + 2);
  s += '[';
  char buf[32];
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const auto r = std::to_chars(buf, buf + sizeof buf, v(i));
    if (i) s += ',';
    s.append(buf, r.ptr);
  }
  s += ']';
  return s;
}

std::string json_matrix(const Eigen::MatrixXd& m) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    if (r) s += ',';
    s += json_array(m.row(r).transpose());
  }
  s += ']';
  return s;
}

RunRecord::RunRecord(const std::string& path) : path_(path) {
  const int rc =
      sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw std::runtime_error("cannot open run record " + path + ": " + msg);
  }
  try {
    sqlite3_extended_result_codes(db_, 1);
    if (const int b = sqlite3_busy_timeout(db_, static_cast<int>(kBusyTimeout.count()));
        b != SQLITE_OK)
      fail("setting the busy timeout", b);
    // An existing record is emptied through SQLite, never deleted: a reader may have it and
    // its -wal/-shm open, and a new file beside the old -shm is how polling readers made runs
    // fail ("disk I/O error", "database is locked").
    std::string pages;
    const int probe = try_query("PRAGMA page_count", pages);
    if ((probe & 0xff) == SQLITE_NOTADB || (probe & 0xff) == SQLITE_CORRUPT) {
      reset_foreign_file();
    } else if (probe != SQLITE_OK) {
      fail("reading the existing file", probe);
    } else if (pages == "0") {
      // Only a file without pages takes this; dropping the tables of the next run then gives
      // their pages back to the file system at the commit.
      exec("PRAGMA auto_vacuum=FULL");
    }
    const std::string mode = query_text("PRAGMA journal_mode=WAL");
    if (mode != "wal")
      throw std::runtime_error("run record " + path_ +
                               ": cannot switch to WAL journal mode (got '" + mode +
                               "'; is the folder on a file system without shared memory?)");
    // No fsync per commit: a crash of the process loses nothing committed, a power cut at most
    // the last transactions, never the file's integrity.
    exec("PRAGMA synchronous=NORMAL");
    begin();
    drop_all_tables();
    exec(
        // seed is decimal TEXT: a seed >= 2^63 does not fit SQLite's signed INTEGER, and the
        // column must show the seed the user gave (`select seed from run`).
        "CREATE TABLE run(run_id TEXT, scenario TEXT, seed TEXT, domain INTEGER, "
        "partition TEXT, scenario_toml TEXT, started_unix REAL)");
    exec("CREATE TABLE profile(arm TEXT, k INTEGER, t REAL, y TEXT, y_clean TEXT)");
    exec(
        "CREATE TABLE applied(arm TEXT, k INTEGER, t REAL, controller TEXT, command TEXT, "
        "u TEXT, limited TEXT, flags INTEGER, reason TEXT)");
    exec("CREATE TABLE model(version INTEGER, json TEXT)");
    // The plant's command guard: commands of a source nobody activated, per arm and id.
    exec(
        "CREATE TABLE refused(arm TEXT, controller TEXT, count INTEGER, first_k INTEGER, "
        "last_k INTEGER)");
    exec(
        "CREATE TABLE event(arm TEXT, k INTEGER, t REAL, kind TEXT, detail TEXT, wall_unix "
        "REAL)");
    // What the plant wrote per phase (its Status.published when the phase ended).
    exec("CREATE TABLE published(arm TEXT, component TEXT, topic TEXT, count INTEGER)");
    // What the report is made of beyond the samples (docs/DESIGN.md §10, `cdlab report`).
    exec(
        "CREATE TABLE result_model(version INTEGER, structure TEXT, n INTEGER, parameters TEXT, "
        "parameter_covariance TEXT, gains TEXT, gain_radius TEXT, confident TEXT, u TEXT, "
        "v TEXT, tau REAL, theta REAL, noise_variance REAL, true_gains TEXT)");
    exec(
        "CREATE TABLE design(instance TEXT, arm TEXT, kind TEXT, model TEXT, "
        "model_version INTEGER)");
    exec(
        "CREATE TABLE design_fact(instance TEXT, arm TEXT, name TEXT, fact_values TEXT, "
        "unit TEXT, text TEXT)");
    exec(
        "CREATE TABLE arm(idx INTEGER, name TEXT, controller TEXT, constraint_set TEXT, "
        "model TEXT, disturbance TEXT)");
    exec(
        "CREATE TABLE arm_event(arm TEXT, k INTEGER, t REAL, kind TEXT, detail TEXT, "
        "to_controller TEXT)");
    exec(
        "CREATE TABLE arm_end(arm TEXT, samples INTEGER, settled INTEGER, "
        "constraint_violations INTEGER, sigma_initial REAL, sigma_final REAL, "
        "two_sigma_initial REAL, two_sigma_final REAL, duration REAL, sigma_window_min REAL, "
        "sigma_window_max REAL, max_abs_u REAL, max_bending REAL)");
    commit();
    if (query_text("PRAGMA auto_vacuum") != "1") {
      // A record written before auto_vacuum (or by hand): its tables are empty now, so this
      // VACUUM is quick and leaves the file small.
      exec("PRAGMA auto_vacuum=FULL");
      exec("VACUUM");
    }
    profile_ = prepare("INSERT INTO profile VALUES(?,?,?,?,?)");
    applied_ = prepare("INSERT INTO applied VALUES(?,?,?,?,?,?,?,?,?)");
    model_ = prepare("INSERT INTO model VALUES(?,?)");
    event_ = prepare("INSERT INTO event VALUES(?,?,?,?,?,?)");
  } catch (...) {
    for (auto* st : {profile_, applied_, model_, event_}) sqlite3_finalize(st);
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

RunRecord::~RunRecord() {
  try {
    close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cdlab: %s\n", e.what());
  }
}

void RunRecord::fail(const std::string& what, int rc) const {
  std::string msg = "run record " + path_ + ": " + what + " failed: " + sqlite3_errstr(rc);
  const std::string detail = db_ ? sqlite3_errmsg(db_) : "";
  if (!detail.empty() && detail != sqlite3_errstr(rc)) msg += " (" + detail + ")";
  if ((rc & 0xff) == SQLITE_BUSY || (rc & 0xff) == SQLITE_LOCKED)
    msg += "; another process held a lock on it for more than " +
           std::to_string(kBusyTimeout.count()) + " ms";
  throw std::runtime_error(msg);
}

void RunRecord::reset_foreign_file() {
  // Not a database (or a corrupt one): SQLite's own reset overwrites it. It needs the file to
  // itself, which a file nobody can read as a database is.
  int on = 0;
  if (const int c = sqlite3_db_config(db_, SQLITE_DBCONFIG_RESET_DATABASE, 1, &on);
      c != SQLITE_OK || on != 1)
    fail("starting the reset of a file that is no database", c == SQLITE_OK ? SQLITE_ERROR : c);
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, "VACUUM", nullptr, nullptr, &err);
  sqlite3_free(err);
  const int c = sqlite3_db_config(db_, SQLITE_DBCONFIG_RESET_DATABASE, 0, &on);
  if (rc != SQLITE_OK) fail("resetting a file that is no database (VACUUM)", rc);
  if (c != SQLITE_OK || on != 0)
    fail("ending the reset of a file that is no database", c == SQLITE_OK ? SQLITE_ERROR : c);
}

void RunRecord::drop_all_tables() {
  std::vector<std::string> drops;
  sqlite3_stmt* st = prepare(
      "SELECT type, name FROM sqlite_schema WHERE type IN ('table', 'view') AND name NOT LIKE "
      "'sqlite!_%' ESCAPE '!'");
  int rc;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    const std::string type = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    const auto* name = reinterpret_cast<const char*>(sqlite3_column_text(st, 1));
    char* sql = sqlite3_mprintf("DROP %s IF EXISTS \"%w\"", type == "view" ? "VIEW" : "TABLE",
                                name != nullptr ? name : "");
    if (sql == nullptr) {
      sqlite3_finalize(st);
      fail("listing the old tables", SQLITE_NOMEM);
    }
    drops.emplace_back(sql);
    sqlite3_free(sql);
  }
  const int frc = sqlite3_finalize(st);
  if (rc != SQLITE_DONE) fail("listing the old tables", rc);
  if (frc != SQLITE_OK) fail("listing the old tables", frc);
  for (const auto& d : drops) exec(d.c_str());
}

int RunRecord::try_query(const char* sql, std::string& text) {
  sqlite3_stmt* st = nullptr;
  int rc = sqlite3_prepare_v2(db_, sql, -1, &st, nullptr);
  if (rc != SQLITE_OK) return rc;
  rc = sqlite3_step(st);
  text.clear();
  if (rc == SQLITE_ROW && sqlite3_column_text(st, 0) != nullptr)
    text = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
  const int frc = sqlite3_finalize(st);
  return rc == SQLITE_ROW || rc == SQLITE_DONE ? frc : rc;
}

void RunRecord::exec(const char* sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &err);
  sqlite3_free(err);  // sqlite3_errmsg(db_) holds the same text
  if (rc != SQLITE_OK) fail(sql, rc);
}

std::string RunRecord::query_text(const char* sql) {
  std::string text;
  if (const int rc = try_query(sql, text); rc != SQLITE_OK) fail(sql, rc);
  return text;
}

sqlite3_stmt* RunRecord::prepare(const char* sql) {
  sqlite3_stmt* st = nullptr;
  if (const int rc = sqlite3_prepare_v2(db_, sql, -1, &st, nullptr); rc != SQLITE_OK)
    fail(std::string("preparing ") + sql, rc);
  return st;
}

void RunRecord::step(sqlite3_stmt* st) {
  const int rc = sqlite3_step(st);
  // reset() repeats step()'s error; clear_bindings() cannot fail on a valid statement.
  sqlite3_reset(st);
  sqlite3_clear_bindings(st);
  if (rc != SQLITE_DONE) fail(std::string("writing (") + sqlite3_sql(st) + ")", rc);
}

void RunRecord::begin() {
  // IMMEDIATE takes the write lock now, through the busy timeout; a deferred transaction
  // would meet a lock at its first INSERT without waiting.
  exec("BEGIN IMMEDIATE");
  in_batch_ = true;
  batch_rows_ = 0;
  batch_start_ = std::chrono::steady_clock::now();
}

void RunRecord::commit() {
  if (!in_batch_) return;
  in_batch_ = false;  // a failed COMMIT ends the run: close() must not try it again
  batch_rows_ = 0;
  exec("COMMIT");
}

void RunRecord::commit_if_due() {
  if (in_batch_ && std::chrono::steady_clock::now() - batch_start_ >= kBatchAge) commit();
}

void RunRecord::close() {
  if (db_ == nullptr) return;
  sqlite3* db = db_;
  // Whatever happens below, the handle is released once (a throwing close() must not leave
  // the destructor a second attempt on a half-closed handle).
  struct Release {
    RunRecord& r;
    sqlite3* db;
    ~Release() {
      for (auto** st : {&r.profile_, &r.applied_, &r.model_, &r.event_}) {
        sqlite3_finalize(*st);
        *st = nullptr;
      }
      sqlite3_close_v2(db);
      r.db_ = nullptr;
    }
  } release{*this, db};
  commit();
  for (auto** st : {&profile_, &applied_, &model_, &event_}) {
    const int rc = sqlite3_finalize(*st);
    *st = nullptr;
    if (rc != SQLITE_OK) fail("finalizing a statement", rc);
  }
  // Leaving WAL mode needs the file to itself, and SQLite tries that once, without the busy
  // timeout: so it is tried again for kCloseTimeout. A polling reader lets go between polls;
  // one that keeps the file open must not hold the end of the run, so then the data are
  // checkpointed into run.sqlite and WAL mode stays.
  const auto deadline = std::chrono::steady_clock::now() + kCloseTimeout;
  bool out_of_wal = false;
  for (;;) {
    std::string mode;
    const int rc = try_query("PRAGMA journal_mode=DELETE", mode);
    if (rc == SQLITE_OK && mode == "delete") {
      out_of_wal = true;
      break;
    }
    // Busy shows as SQLITE_BUSY or as the pragma answering the mode it stayed in.
    if (rc != SQLITE_OK && (rc & 0xff) != SQLITE_BUSY) fail("PRAGMA journal_mode=DELETE", rc);
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (!out_of_wal) {
    // A reader inside a read transaction may keep the checkpoint partial: no error then.
    (void)sqlite3_busy_timeout(db_, static_cast<int>(kCloseTimeout.count()));
    std::string ignored;
    (void)try_query("PRAGMA wal_checkpoint(TRUNCATE)", ignored);
    std::fprintf(stderr,
                 "cdlab: warning: run record %s: a reader kept it open for %lld ms, so "
                 "it stays in WAL mode (its -wal and -shm files go when the last reader closes "
                 "it read-write)\n",
                 path_.c_str(), static_cast<long long>(kCloseTimeout.count()));
  }
  const int crc = sqlite3_close(db_);
  if (crc != SQLITE_OK) fail("closing", crc);
  release.db = nullptr;  // closed: sqlite3_close_v2(nullptr) is a no-op
  if (out_of_wal) remove_stale_wal_files();
}

void RunRecord::remove_stale_wal_files() const {
  // Out of WAL mode every frame is in the database and its header says "rollback journal"
  // (bytes 18 and 19 are 1; 2 is WAL), so no connection opened from now on reads -wal or
  // -shm. A reader that opened the file in the middle of the switch can still create them
  // again beside it (seen once in CI: a reader polling every 5 ms, run 6 of 10); they hold
  // nothing, and a finished run leaves no -wal behind. Only files that are plainly stale go:
  // the header must say rollback mode.
  char header[20] = {};
  {
    std::ifstream in(path_, std::ios::binary);
    if (!in.read(header, sizeof header)) return;
  }
  if (header[18] != 1 || header[19] != 1) return;
  for (const char* suffix : {"-wal", "-shm"}) {
    std::error_code ec;
    std::filesystem::remove(path_ + suffix, ec);  // gone already, or not ours to remove: fine
  }
}

namespace {
double now_unix() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}
// One parameter, by the value's type: TEXT, INTEGER (64 or 32 bit) or REAL.
int bind(sqlite3_stmt* st, int i, const std::string& s) {
  return sqlite3_bind_text(st, i, s.c_str(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
}
int bind(sqlite3_stmt* st, int i, sqlite3_int64 v) { return sqlite3_bind_int64(st, i, v); }
int bind(sqlite3_stmt* st, int i, int v) { return sqlite3_bind_int(st, i, v); }
int bind(sqlite3_stmt* st, int i, double v) { return sqlite3_bind_double(st, i, v); }
}  // namespace

template <class... Values>
void RunRecord::insert(sqlite3_stmt* st, const Values&... values) {
  int i = 0;
  int rc = SQLITE_OK;
  ((rc = rc == SQLITE_OK ? bind(st, ++i, values) : rc), ...);
  if (rc != SQLITE_OK) {
    sqlite3_clear_bindings(st);
    fail("binding parameter " + std::to_string(i) + " of (" + sqlite3_sql(st) + ")", rc);
  }
  step(st);
}

template <class... Values>
void RunRecord::batched(sqlite3_stmt* st, const Values&... values) {
  if (db_ == nullptr) throw std::logic_error("run record " + path_ + ": written after close()");
  if (!in_batch_) begin();
  insert(st, values...);
  if (++batch_rows_ >= kBatchRows)
    commit();
  else
    commit_if_due();
}

template <class... Values>
void RunRecord::immediate(sqlite3_stmt* st, const Values&... values) {
  if (db_ == nullptr) throw std::logic_error("run record " + path_ + ": written after close()");
  if (!in_batch_) begin();
  insert(st, values...);
  commit();
}

void RunRecord::run(const std::string& run_id, const std::string& scenario, unsigned long long seed,
                    int domain, const std::string& partition, const std::string& toml) {
  sqlite3_stmt* st = prepare("INSERT INTO run VALUES(?,?,?,?,?,?,?)");
  try {
    immediate(st, run_id, scenario, std::to_string(seed), domain, partition, toml, now_unix());
  } catch (...) {
    sqlite3_finalize(st);
    throw;
  }
  if (const int rc = sqlite3_finalize(st); rc != SQLITE_OK) fail("finalizing a statement", rc);
}

template <class... Values>
void RunRecord::once(const char* sql, const Values&... values) {
  sqlite3_stmt* st = prepare(sql);
  try {
    immediate(st, values...);
  } catch (...) {
    sqlite3_finalize(st);
    throw;
  }
  if (const int rc = sqlite3_finalize(st); rc != SQLITE_OK) fail("finalizing a statement", rc);
}

void RunRecord::refused(const RefusedCommands& r) {
  once("INSERT INTO refused VALUES(?,?,?,?,?)", r.arm, r.controller,
       static_cast<sqlite3_int64>(r.count), static_cast<sqlite3_int64>(r.first_k),
       static_cast<sqlite3_int64>(r.last_k));
}

void RunRecord::published(const std::string& arm, const std::string& component,
                          const std::string& topic, unsigned long long count) {
  once("INSERT INTO published VALUES(?,?,?,?)", arm, component, topic,
       static_cast<sqlite3_int64>(count));
}

void RunRecord::result_model(const core::ProcessModel& m, const Eigen::VectorXd& true_gains) {
  Eigen::VectorXd confident(static_cast<Eigen::Index>(m.confident.size()));
  for (std::size_t i = 0; i < m.confident.size(); ++i)
    confident(static_cast<Eigen::Index>(i)) = m.confident[i] ? 1.0 : 0.0;
  once("INSERT INTO result_model VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
       static_cast<sqlite3_int64>(m.version), core::to_string(m.structure), m.n,
       json_array(m.parameters), json_matrix(m.parameter_covariance), json_array(m.gains),
       json_array(m.gain_radius), json_array(confident), json_matrix(m.u), json_matrix(m.v), m.tau,
       m.theta, m.noise_variance, json_array(true_gains));
}

void RunRecord::design(const std::string& instance, const std::string& arm, const std::string& kind,
                       const std::string& model, unsigned long model_version,
                       const core::DesignReport& report) {
  // One transaction: a design is never recorded without its facts.
  if (db_ == nullptr) throw std::logic_error("run record " + path_ + ": written after close()");
  if (!in_batch_) begin();
  sqlite3_stmt* st = prepare("INSERT INTO design VALUES(?,?,?,?,?)");
  sqlite3_stmt* fact = nullptr;
  try {
    insert(st, instance, arm, kind, model, static_cast<sqlite3_int64>(model_version));
    fact = prepare("INSERT INTO design_fact VALUES(?,?,?,?,?,?)");
    for (const auto& f : report.facts) {
      const Eigen::VectorXd values = Eigen::Map<const Eigen::VectorXd>(
          f.values.data(), static_cast<Eigen::Index>(f.values.size()));
      insert(fact, instance, arm, f.name, json_array(values), f.unit, f.text);
    }
  } catch (...) {
    sqlite3_finalize(st);
    sqlite3_finalize(fact);
    throw;
  }
  const int rc1 = sqlite3_finalize(st);
  const int rc2 = sqlite3_finalize(fact);
  if (rc1 != SQLITE_OK) fail("finalizing a statement", rc1);
  if (rc2 != SQLITE_OK) fail("finalizing a statement", rc2);
  commit();
}

void RunRecord::arm(int index, const std::string& name, const std::string& controller,
                    const std::string& constraint_set, const std::string& model,
                    const Eigen::VectorXd& disturbance) {
  once("INSERT INTO arm VALUES(?,?,?,?,?,?)", index, name, controller, constraint_set, model,
       json_array(disturbance));
}

void RunRecord::arm_event(const std::string& arm, const experiment::Event& e) {
  once("INSERT INTO arm_event VALUES(?,?,?,?,?,?)", arm, static_cast<sqlite3_int64>(e.k), e.t,
       e.kind, e.detail, e.to);
}

void RunRecord::arm_end(const std::string& arm, long long samples,
                        const experiment::ArmMetrics& m) {
  once("INSERT INTO arm_end VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?)", arm, sqlite3_int64{samples},
       m.settled ? 1 : 0, m.constraint_violations, m.sigma_initial, m.sigma_final,
       m.two_sigma_initial, m.two_sigma_final, m.duration, m.sigma_window_min, m.sigma_window_max,
       m.max_abs_u, m.max_bending);
}

void RunRecord::profile(const std::string& arm, long long k, double t, const Eigen::VectorXd& y,
                        const Eigen::VectorXd& y_clean) {
  batched(profile_, arm, sqlite3_int64{k}, t, json_array(y), json_array(y_clean));
}

void RunRecord::applied(const std::string& arm, long long k, double t,
                        const std::string& controller, const Eigen::VectorXd& command,
                        const Eigen::VectorXd& u, const Eigen::VectorX<bool>& limited,
                        unsigned flags, const std::string& reason) {
  batched(applied_, arm, sqlite3_int64{k}, t, controller, json_array(command), json_array(u),
          json_array(limited.cast<double>()), static_cast<int>(flags), reason);
}

void RunRecord::model(unsigned version, const std::string& json) {
  immediate(model_, static_cast<int>(version), json);
}

void RunRecord::event(const std::string& arm, long long k, double t, const std::string& kind,
                      const std::string& detail) {
  immediate(event_, arm, sqlite3_int64{k}, t, kind, detail, now_unix());
}

}  // namespace cdlab::orchestrator
