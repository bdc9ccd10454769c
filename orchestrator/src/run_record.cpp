#include "cdlab/orchestrator/run_record.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace cdlab::orchestrator {

std::string json_array(const Eigen::VectorXd& v) {
  std::string s = "[";
  char buf[32];
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.17g", v(i));
    if (i) s += ',';
    s += buf;
  }
  return s + "]";
}

RunRecord::RunRecord(const std::string& path) : path_(path) {
  std::error_code ec;
  std::filesystem::remove(path, ec);
  if (sqlite3_open(path.c_str(), &db_) != SQLITE_OK)
    throw std::runtime_error("cannot open run record " + path + ": " + sqlite3_errmsg(db_));
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=NORMAL");
  exec(
      "CREATE TABLE run(run_id TEXT, scenario TEXT, seed INTEGER, domain INTEGER, "
      "partition TEXT, scenario_toml TEXT, started_unix REAL)");
  exec("CREATE TABLE profile(arm TEXT, k INTEGER, t REAL, y TEXT, y_clean TEXT)");
  exec(
      "CREATE TABLE applied(arm TEXT, k INTEGER, t REAL, controller TEXT, command TEXT, "
      "u TEXT, limited TEXT, flags INTEGER, reason TEXT)");
  exec("CREATE TABLE model(version INTEGER, json TEXT)");
  exec("CREATE TABLE event(arm TEXT, k INTEGER, t REAL, kind TEXT, detail TEXT, wall_unix REAL)");
  profile_ = prepare("INSERT INTO profile VALUES(?,?,?,?,?)");
  applied_ = prepare("INSERT INTO applied VALUES(?,?,?,?,?,?,?,?,?)");
  model_ = prepare("INSERT INTO model VALUES(?,?)");
  event_ = prepare("INSERT INTO event VALUES(?,?,?,?,?,?)");
}

RunRecord::~RunRecord() {
  for (auto* st : {profile_, applied_, model_, event_}) sqlite3_finalize(st);
  sqlite3_close(db_);
}

void RunRecord::exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "?";
    sqlite3_free(err);
    throw std::runtime_error("run record " + path_ + ": " + msg);
  }
}

sqlite3_stmt* RunRecord::prepare(const char* sql) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db_, sql, -1, &st, nullptr) != SQLITE_OK)
    throw std::runtime_error("run record " + path_ + ": " + sqlite3_errmsg(db_));
  return st;
}

void RunRecord::step(sqlite3_stmt* st) {
  const int rc = sqlite3_step(st);
  sqlite3_reset(st);
  sqlite3_clear_bindings(st);
  if (rc != SQLITE_DONE)
    throw std::runtime_error("run record " + path_ + ": " + sqlite3_errmsg(db_));
}

namespace {
double now_unix() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}
// One parameter, by the value's type: TEXT, INTEGER (64 or 32 bit) or REAL.
void bind(sqlite3_stmt* st, int i, const std::string& s) {
  sqlite3_bind_text(st, i, s.c_str(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
}
void bind(sqlite3_stmt* st, int i, sqlite3_int64 v) { sqlite3_bind_int64(st, i, v); }
void bind(sqlite3_stmt* st, int i, int v) { sqlite3_bind_int(st, i, v); }
void bind(sqlite3_stmt* st, int i, double v) { sqlite3_bind_double(st, i, v); }
}  // namespace

template <class... Values>
void RunRecord::insert(sqlite3_stmt* st, const Values&... values) {
  int i = 0;
  (bind(st, ++i, values), ...);
  step(st);
}

void RunRecord::run(const std::string& run_id, const std::string& scenario, unsigned long long seed,
                    int domain, const std::string& partition, const std::string& toml) {
  sqlite3_stmt* st = prepare("INSERT INTO run VALUES(?,?,?,?,?,?,?)");
  insert(st, run_id, scenario, static_cast<sqlite3_int64>(seed), domain, partition, toml,
         now_unix());
  sqlite3_finalize(st);
}

void RunRecord::profile(const std::string& arm, long long k, double t, const Eigen::VectorXd& y,
                        const Eigen::VectorXd& y_clean) {
  insert(profile_, arm, sqlite3_int64{k}, t, json_array(y), json_array(y_clean));
}

void RunRecord::applied(const std::string& arm, long long k, double t,
                        const std::string& controller, const Eigen::VectorXd& command,
                        const Eigen::VectorXd& u, const Eigen::VectorX<bool>& limited,
                        unsigned flags, const std::string& reason) {
  insert(applied_, arm, sqlite3_int64{k}, t, controller, json_array(command), json_array(u),
         json_array(limited.cast<double>()), static_cast<int>(flags), reason);
}

void RunRecord::model(unsigned version, const std::string& json) {
  insert(model_, static_cast<int>(version), json);
}

void RunRecord::event(const std::string& arm, long long k, double t, const std::string& kind,
                      const std::string& detail) {
  insert(event_, arm, sqlite3_int64{k}, t, kind, detail, now_unix());
}

}  // namespace cdlab::orchestrator
