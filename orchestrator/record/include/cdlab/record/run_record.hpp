#pragma once
// The run record: every Profile, AppliedInput, command, model and event of a run in one
// SQLite file (docs/DESIGN.md §10). Readers may poll it during a run: it is in WAL mode, and
// every write waits up to kBusyTimeout for a reader's lock instead of failing. Profile and
// AppliedInput rows are committed in batches (kBatchRows rows or kBatchAge, whichever comes
// first; commit_if_due() ends a batch that aged while no rows came); every other row commits
// at once, with the batch before it. So a kill -9 of the orchestrator loses at most the last
// batch, and the file it leaves opens, passes integrity_check and holds a gap-free prefix of
// the samples. close() leaves only run.sqlite (no -wal, no -shm). Vectors are stored as JSON
// arrays so `sqlite3 run.sqlite` users can read them directly.
//
// Besides the raw data, the record holds what the run's report is made of and the samples
// do not say (tables result_model, design, design_fact, arm, arm_event, arm_end): so
// `cdlab report` can write the run folder again from the record alone
// (run_record_reader.hpp).

#include <sqlite3.h>

#include <Eigen/Dense>
#include <chrono>
#include <optional>
#include <string>

#include "cdlab/core/design_report.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/experiment/metrics.hpp"

namespace cdlab::orchestrator {

/// The plant's tally of commands it refused from one source in one arm (its command guard).
struct RefusedCommands {
  std::string arm;
  std::string controller;  ///< the controller_id the commands carried
  unsigned long long count = 0;
  unsigned long long first_k = 0, last_k = 0;
};

class RunRecord {
 public:
  /// Profile/AppliedInput rows per transaction at most.
  static constexpr int kBatchRows = 256;
  /// Age of the oldest uncommitted row at which its batch is committed (at the next row or
  /// commit_if_due()).
  static constexpr std::chrono::milliseconds kBatchAge{200};
  /// How long a write waits for a lock held by a reader before the run fails.
  static constexpr std::chrono::milliseconds kBusyTimeout{10000};
  /// How long close() waits for readers to let go before it leaves the file in WAL mode.
  static constexpr std::chrono::milliseconds kCloseTimeout{3000};

  /// Opens the database at `path` and empties it (an existing file is reset through SQLite,
  /// so a reader that has it open is not corrupted; a file that is no database is
  /// overwritten). Throws std::runtime_error naming the path and the SQLite error.
  explicit RunRecord(const std::string& path);
  /// close() when it was not called; an error then goes to stderr.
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
  /// One row of table `refused` (committed at once).
  void refused(const RefusedCommands& r);
  void event(const std::string& arm, long long k, double t, const std::string& kind,
             const std::string& detail);
  /// One row of table `published`: samples `component` wrote on `topic` in phase `arm`
  /// (committed at once).
  void published(const std::string& arm, const std::string& component, const std::string& topic,
                 unsigned long long count);

  /// Table `result_model`: the model the run's arms and report use, whole (structure,
  /// covariance, directions, noise variance), and the true gains the report compares with.
  void result_model(const core::ProcessModel& m, const Eigen::VectorXd& true_gains);
  /// Tables `design` and `design_fact`: the design `instance` reported for the identified
  /// model (`arm` empty) or for the true model of oracle arm `arm`, as the report shows it.
  void design(const std::string& instance, const std::string& arm, const std::string& kind,
              const std::string& model, unsigned long model_version,
              const core::DesignReport& report);
  /// Table `arm`: arm number `index` of the scenario as it starts, with the disturbance its
  /// metrics start from.
  void arm(int index, const std::string& name, const std::string& controller,
           const std::string& constraint_set, const std::string& model,
           const Eigen::VectorXd& disturbance);
  /// Table `arm_event`: an event of the arm's recorder (experiment::Event), in its order.
  void arm_event(const std::string& arm, const experiment::Event& e);
  /// Table `arm_end`: the arm ended after `samples` samples with these metrics (the live
  /// recorder's, which a replay of the recorded samples must give bit for bit).
  void arm_end(const std::string& arm, long long samples, const experiment::ArmMetrics& m);

  /// Commits the open batch if it is kBatchAge old (the run loop calls this on every pump).
  void commit_if_due();
  /// Commits the open batch, if any.
  void commit();
  /// Commits, checkpoints the WAL into the file and switches it to a rollback journal, so
  /// only `path` remains; then closes. If a reader keeps the file open for kCloseTimeout,
  /// the file stays in WAL mode (complete, checkpointed) and a warning goes to stderr. Throws
  /// on any other SQLite error. Idempotent.
  void close();

 private:
  void remove_stale_wal_files() const;
  void exec(const char* sql);
  /// The first column of the first row of `sql` ("" when it returns no row).
  std::string query_text(const char* sql);
  /// query_text() that returns the SQLite result code instead of throwing.
  int try_query(const char* sql, std::string& text);
  void reset_foreign_file();
  void drop_all_tables();
  sqlite3_stmt* prepare(const char* sql);
  void step(sqlite3_stmt* st);
  /// Binds `values` to parameters 1, 2, ... of `st` in order and steps it (one row).
  template <class... Values>
  void insert(sqlite3_stmt* st, const Values&... values);
  /// A Profile/AppliedInput row: opens a batch if none is open, commits it when full or old.
  template <class... Values>
  void batched(sqlite3_stmt* st, const Values&... values);
  /// Any other row: committed at once, with the open batch.
  template <class... Values>
  void immediate(sqlite3_stmt* st, const Values&... values);
  /// immediate() with a statement prepared for this row only.
  template <class... Values>
  void once(const char* sql, const Values&... values);
  void begin();
  [[noreturn]] void fail(const std::string& what, int rc) const;

  sqlite3* db_ = nullptr;
  std::string path_;
  sqlite3_stmt* profile_ = nullptr;
  sqlite3_stmt* applied_ = nullptr;
  sqlite3_stmt* model_ = nullptr;
  sqlite3_stmt* event_ = nullptr;
  bool in_batch_ = false;
  int batch_rows_ = 0;
  std::chrono::steady_clock::time_point batch_start_{};
};

/// "[1.5,2,...]" with full double precision (round-trips exactly).
std::string json_array(const Eigen::VectorXd& v);
/// A matrix as a JSON array of its rows, each a json_array.
std::string json_matrix(const Eigen::MatrixXd& m);

}  // namespace cdlab::orchestrator
