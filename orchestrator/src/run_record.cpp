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
void bind_text(sqlite3_stmt* st, int i, const std::string& s) {
  sqlite3_bind_text(st, i, s.c_str(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
}
}  // namespace

void RunRecord::run(const std::string& run_id, const std::string& scenario, unsigned long long seed,
                    int domain, const std::string& partition, const std::string& toml) {
  sqlite3_stmt* st = prepare("INSERT INTO run VALUES(?,?,?,?,?,?,?)");
  bind_text(st, 1, run_id);
  bind_text(st, 2, scenario);
  sqlite3_bind_int64(st, 3, static_cast<sqlite3_int64>(seed));
  sqlite3_bind_int(st, 4, domain);
  bind_text(st, 5, partition);
  bind_text(st, 6, toml);
  sqlite3_bind_double(st, 7, now_unix());
  step(st);
  sqlite3_finalize(st);
}

void RunRecord::profile(const std::string& arm, long long k, double t, const Eigen::VectorXd& y,
                        const Eigen::VectorXd& y_clean) {
  bind_text(profile_, 1, arm);
  sqlite3_bind_int64(profile_, 2, k);
  sqlite3_bind_double(profile_, 3, t);
  bind_text(profile_, 4, json_array(y));
  bind_text(profile_, 5, json_array(y_clean));
  step(profile_);
}

void RunRecord::applied(const std::string& arm, long long k, double t,
                        const std::string& controller, const Eigen::VectorXd& command,
                        const Eigen::VectorXd& u, const Eigen::VectorX<bool>& limited,
                        unsigned flags, const std::string& reason) {
  bind_text(applied_, 1, arm);
  sqlite3_bind_int64(applied_, 2, k);
  sqlite3_bind_double(applied_, 3, t);
  bind_text(applied_, 4, controller);
  bind_text(applied_, 5, json_array(command));
  bind_text(applied_, 6, json_array(u));
  bind_text(applied_, 7, json_array(limited.cast<double>()));
  sqlite3_bind_int(applied_, 8, static_cast<int>(flags));
  bind_text(applied_, 9, reason);
  step(applied_);
}

void RunRecord::model(unsigned version, const std::string& json) {
  sqlite3_bind_int(model_, 1, static_cast<int>(version));
  bind_text(model_, 2, json);
  step(model_);
}

void RunRecord::event(const std::string& arm, long long k, double t, const std::string& kind,
                      const std::string& detail) {
  bind_text(event_, 1, arm);
  sqlite3_bind_int64(event_, 2, k);
  sqlite3_bind_double(event_, 3, t);
  bind_text(event_, 4, kind);
  bind_text(event_, 5, detail);
  sqlite3_bind_double(event_, 6, now_unix());
  step(event_);
}

}  // namespace cdlab::orchestrator
