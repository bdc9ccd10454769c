#pragma once
// The run record: every Profile, AppliedInput, command, model and event of a run in one
// SQLite file. Each row is committed as it arrives (WAL journal, synchronous=NORMAL), so a
// crash of the orchestrator loses at most the sample being written. Vectors are stored as
// JSON arrays so `sqlite3 run.sqlite` users can read them directly.

#include <sqlite3.h>

#include <Eigen/Dense>
#include <string>

namespace cdlab::orchestrator {

class RunRecord {
 public:
  /// Creates (or truncates) the database at `path`; throws std::runtime_error naming it.
  explicit RunRecord(const std::string& path);
  ~RunRecord();
  RunRecord(const RunRecord&) = delete;
  RunRecord& operator=(const RunRecord&) = delete;

  void run(const std::string& run_id, const std::string& scenario, unsigned long long seed,
           int domain, const std::string& partition, const std::string& scenario_toml);
  void profile(const std::string& arm, long long k, double t, const Eigen::VectorXd& y,
               const Eigen::VectorXd& y_clean);
  void applied(const std::string& arm, long long k, double t, const std::string& controller,
               const Eigen::VectorXd& command, const Eigen::VectorXd& u,
               const Eigen::VectorX<bool>& limited, unsigned flags, const std::string& reason);
  void model(unsigned version, const std::string& json);
  void event(const std::string& arm, long long k, double t, const std::string& kind,
             const std::string& detail);

 private:
  void exec(const char* sql);
  sqlite3_stmt* prepare(const char* sql);
  void step(sqlite3_stmt* st);
  /// Binds `values` to parameters 1, 2, ... of `st` in order and steps it (one row).
  template <class... Values>
  void insert(sqlite3_stmt* st, const Values&... values);
  sqlite3* db_ = nullptr;
  std::string path_;
  sqlite3_stmt* profile_ = nullptr;
  sqlite3_stmt* applied_ = nullptr;
  sqlite3_stmt* model_ = nullptr;
  sqlite3_stmt* event_ = nullptr;
};

/// "[1.5,2,...]" with full double precision (round-trips exactly).
std::string json_array(const Eigen::VectorXd& v);

}  // namespace cdlab::orchestrator
