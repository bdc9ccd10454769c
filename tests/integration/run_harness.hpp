#pragma once
// Shared by the tests that drive `cdlab` as a child process (tests/integration, tests/security):
// scratch folders, reading and writing small files, `cdlab ARGS...` started or run to its end,
// waiting for a line in a child's log, the pids `cdlab run` reports, the shipped
// paper-5x5-table1 with its [run] and [[arms]] replaced, and queries of a run record
// (run.sqlite, orchestrator/record/include/cdlab/record/run_record.hpp).
//
// Needs CDLAB_BIN_DIR (the built executables) and CDLAB_SOURCE_DIR (the repository) defined,
// as cdlab_integration_test and cdlab_security_test define them.

#include <sqlite3.h>
#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "cdlab/process/child_process.hpp"

namespace cdlab::test {

/// The folder of the built executables (cdlab, cdlab-plant, ...).
inline const std::string kBin = CDLAB_BIN_DIR;

/// An empty folder <tmp>/cdlab-<suite>-<name>-<pid>, removed first if an earlier run with the
/// same pid left it. The pid keeps test programs that run at the same time apart; `suite`
/// tells whose folder a kept one is.
inline std::filesystem::path fresh_dir(const std::string& name, const std::string& suite = "test") {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() /
      ("cdlab-" + suite + "-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// The whole file as bytes; empty when it cannot be read (a log not written yet).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Writes `text` to `p` (replacing it) and returns `p`; throws naming the path when it cannot.
inline std::filesystem::path write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write " + p.string());
  return p;
}

inline bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// Starts `cdlab ARGS...` with stdout and stderr to `log`.
inline std::unique_ptr<orchestrator::ChildProcess> start_cdlab(const std::vector<std::string>& args,
                                                               const std::filesystem::path& log) {
  std::vector<std::string> argv{kBin + "/cdlab"};
  argv.insert(argv.end(), args.begin(), args.end());
  return std::make_unique<orchestrator::ChildProcess>("cdlab", argv, log.string());
}

/// Runs `cdlab ARGS...` to its end: its exit code, -1 when it ran longer than `timeout_s` (it
/// is stopped then).
inline int run_cdlab(const std::vector<std::string>& args, const std::filesystem::path& log,
                     int timeout_s = 300) {
  return start_cdlab(args, log)->wait(std::chrono::seconds(timeout_s)).value_or(-1);
}

/// Waits until `needle` appears in the file `log`, polling every 20 ms. False after `timeout`,
/// or as soon as `writer` (the child writing the log, when given) has ended without writing it.
inline bool wait_for_text(const std::filesystem::path& log, const std::string& needle,
                          std::chrono::milliseconds timeout,
                          orchestrator::ChildProcess* writer = nullptr) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (contains(slurp(log), needle)) return true;
    // Read once more after the end: the child may have written it just before it ended.
    if (writer != nullptr && !writer->running()) return contains(slurp(log), needle);
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

/// The pid `cdlab run` reported for a component it started ("cdlab: started svd (pid N)");
/// -1 when the log does not have it.
inline pid_t started_pid(const std::string& log, const std::string& component) {
  const std::string key = "cdlab: started " + component + " (pid ";
  const auto at = log.find(key);
  if (at == std::string::npos) return -1;
  return static_cast<pid_t>(std::stol(log.substr(at + key.size())));
}

/// Whether any process has "--domain D" on its command line (read from /proc; no shell): no
/// process of a test's domain may survive the test.
inline bool any_process_on_domain(int domain) {
  const std::string want = std::to_string(domain);
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "cmdline", std::ios::binary);
    std::vector<std::string> args;
    for (std::string a; std::getline(in, a, '\0');) args.push_back(a);
    for (std::size_t i = 0; i + 1 < args.size(); ++i)
      if (args[i] == "--domain" && args[i + 1] == want) return true;
  }
  return false;
}

/// The largest |a_i - b_i|; throws when the sizes differ (a bumpless check must not pass on
/// inputs of different lanes).
inline double max_step(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size())
    throw std::invalid_argument("max_step: sizes " + std::to_string(a.size()) + " and " +
                                std::to_string(b.size()));
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

// ------------------------------------------------------------------------------- scenarios

/// The text of a shipped scenario, scenarios/NAME.toml of the source tree; throws naming the
/// path when it cannot be read (unlike a log, it is always there).
inline std::string shipped_scenario(const std::string& name) {
  const auto p = std::filesystem::path(CDLAB_SOURCE_DIR) / "scenarios" / (name + ".toml");
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The [run] table (defaults: those of docs/DESIGN.md, which the shipped paper-5x5-table1 also
/// has) and the tables that take the place of the shipped [[arms]].
struct Table1Run {
  double duration = 60.0;  ///< time units; Ts = 0.1, so ten samples per unit
  double settle_window = 10.0;
  bool closed_loop_noise = false;
  unsigned seed = 1;
  /// [[arms]] tables, and any other table a test adds beside them ([controllers.ext]);
  /// nullopt keeps the four shipped arms.
  std::optional<std::string> arms = std::nullopt;
};

/// paper-5x5-table1 as shipped (the given model of Table 1: no identification run) with its
/// [run] table replaced by `run` and, when run.arms is set, its [[arms]] too. Empty when the
/// shipped file no longer has [run], [[arms]] and [paper] in that order (callers assert it
/// is not empty).
inline std::string table1_with(const Table1Run& run) {
  const std::string toml = shipped_scenario("paper-5x5-table1");
  // A table header starts its line and may have a comment after it; a comment or a value
  // naming the table is not taken for it.
  const auto header = [&](const std::string& name) {
    for (auto at = toml.find("\n" + name); at != std::string::npos;
         at = toml.find("\n" + name, at + 1)) {
      const auto end = at + 1 + name.size();
      if (end == toml.size() || toml.find_first_of(" \t#\r\n", end) == end) return at + 1;
    }
    return std::string::npos;
  };
  const auto run_at = header("[run]"), arms_at = header("[[arms]]"), paper_at = header("[paper]");
  if (run_at == std::string::npos || arms_at == std::string::npos ||
      paper_at == std::string::npos || !(run_at < arms_at && arms_at < paper_at))
    return {};
  // std::to_string: fixed notation with six decimals, a TOML float whatever the value.
  const std::string run_table =
      "[run]\nduration = " + std::to_string(run.duration) +
      "\nsettle_window = " + std::to_string(run.settle_window) +
      "\nclosed_loop_noise = " + (run.closed_loop_noise ? "true" : "false") +
      "\nseed = " + std::to_string(run.seed) + "\n\n";
  const std::string arms = run.arms ? *run.arms + "\n" : toml.substr(arms_at, paper_at - arms_at);
  return toml.substr(0, run_at) + run_table + arms + toml.substr(paper_at);
}

// ------------------------------------------------------------------------------ run record

/// One connection to a run record, read-only unless `flags` say otherwise, as a monitoring
/// tool opens it (busy timeout 100 ms). Queries never throw for the database: a file that is
/// not there (yet), a table that is not, a lock, all read as "no answer".
class RunDb {
 public:
  explicit RunDb(const std::filesystem::path& db, int flags = SQLITE_OPEN_READONLY) {
    if (sqlite3_open_v2(db.c_str(), &h_, flags, nullptr) != SQLITE_OK) {
      sqlite3_close(h_);
      h_ = nullptr;
    } else {
      sqlite3_busy_timeout(h_, 100);
    }
  }
  ~RunDb() { sqlite3_close(h_); }
  RunDb(const RunDb&) = delete;
  RunDb& operator=(const RunDb&) = delete;

  bool is_open() const { return h_ != nullptr; }
  sqlite3* handle() const { return h_; }
  /// SQLite's message for the last failure.
  std::string error() const { return h_ != nullptr ? sqlite3_errmsg(h_) : "not open"; }

  /// Calls `row(stmt)` for every row of `sql`, with args[i] bound as text to ?(i+1). False
  /// when the statement could not be prepared or did not run to its end.
  template <class F>
  bool each_row(const std::string& sql, const std::vector<std::string>& args, F&& row) const {
    if (h_ == nullptr) return false;
    sqlite3_stmt* raw = nullptr;
    const int prepared = sqlite3_prepare_v2(h_, sql.c_str(), -1, &raw, nullptr);
    // Finalized however this ends, also when `row` throws: an open statement keeps
    // sqlite3_close from closing the connection.
    const std::unique_ptr<sqlite3_stmt, int (*)(sqlite3_stmt*)> st(raw, sqlite3_finalize);
    if (prepared != SQLITE_OK) return false;
    for (std::size_t i = 0; i < args.size(); ++i)
      sqlite3_bind_text(st.get(), static_cast<int>(i + 1), args[i].c_str(), -1, SQLITE_TRANSIENT);
    int rc = SQLITE_ROW;
    while ((rc = sqlite3_step(st.get())) == SQLITE_ROW) row(st.get());
    return rc == SQLITE_DONE;
  }

  /// Every row of `sql`, each column as text (NULL as ""); nullopt when it failed.
  std::optional<std::vector<std::vector<std::string>>> query(
      const std::string& sql, const std::vector<std::string>& args = {}) const {
    std::vector<std::vector<std::string>> out;
    const bool ok = each_row(sql, args, [&](sqlite3_stmt* st) {
      std::vector<std::string> r;
      for (int c = 0; c < sqlite3_column_count(st); ++c) r.push_back(column_text(st, c));
      out.push_back(std::move(r));
    });
    if (!ok) return std::nullopt;
    return out;
  }

  /// The first column of the first row as text (NULL as ""); nullopt on no row or a failure.
  std::optional<std::string> text(const std::string& sql,
                                  const std::vector<std::string>& args = {}) const {
    const auto rows = query(sql, args);
    if (!rows || rows->empty() || rows->front().empty()) return std::nullopt;
    return rows->front().front();
  }

  /// The first column of the first row as an integer; -1 on NULL, no row or a failure.
  long long number(const std::string& sql, const std::vector<std::string>& args = {}) const {
    long long n = -1;
    bool first = true;
    const bool ok = each_row(sql, args, [&](sqlite3_stmt* st) {
      if (first && sqlite3_column_type(st, 0) != SQLITE_NULL) n = sqlite3_column_int64(st, 0);
      first = false;
    });
    return ok ? n : -1;
  }

  /// The first column of the first row as a double (read as one: no text round trip); 0 on
  /// NULL, no row or a failure.
  double real(const std::string& sql, const std::vector<std::string>& args = {}) const {
    double x = 0.0;
    bool first = true;
    const bool ok = each_row(sql, args, [&](sqlite3_stmt* st) {
      if (first && sqlite3_column_type(st, 0) != SQLITE_NULL) x = sqlite3_column_double(st, 0);
      first = false;
    });
    return ok ? x : 0.0;
  }

  static std::string column_text(sqlite3_stmt* st, int c) {
    const auto* t = sqlite3_column_text(st, c);
    return t != nullptr ? reinterpret_cast<const char*>(t) : "";
  }

 private:
  sqlite3* h_ = nullptr;
};

/// Rows of one arm in table profile or applied: their count, distinct k, min k and max k; -1
/// for each when the record cannot be read, -1 for min and max when there is no row.
struct ArmRows {
  long long count = -1, distinct_k = -1, min_k = -1, max_k = -1;
};

inline ArmRows rows_of(const RunDb& db, const std::string& table, const std::string& arm) {
  // One statement: the four numbers come from the same snapshot of a record still written.
  const std::string sql =
      "SELECT count(*), count(DISTINCT k), coalesce(min(k), -1), "
      "coalesce(max(k), -1) FROM " +
      table + " WHERE arm = ?1";
  ArmRows got;
  const bool ok = db.each_row(sql, {arm}, [&](sqlite3_stmt* st) {
    got = {sqlite3_column_int64(st, 0), sqlite3_column_int64(st, 1), sqlite3_column_int64(st, 2),
           sqlite3_column_int64(st, 3)};
  });
  return ok ? got : ArmRows{};
}

inline ArmRows rows_of(const std::filesystem::path& db, const std::string& table,
                       const std::string& arm) {
  return rows_of(RunDb(db), table, arm);
}

/// One row of table applied.
struct AppliedRow {
  long long k = -1;
  std::string controller;       ///< the controller_id the plant recorded for the sample
  std::vector<double> command;  ///< that command; empty when the input was held
  std::vector<double> u;        ///< the input applied
  long long flags = 0;          ///< cdlab_msg_APPLIED_* bits
  std::string reason;           ///< why a command was refused or the input held
};

/// The applied rows of `arm` in order of k; empty when the record cannot be read. Throws when a
/// row has a NULL where the record always writes a value.
inline std::vector<AppliedRow> applied_rows(const std::filesystem::path& db,
                                            const std::string& arm) {
  std::vector<AppliedRow> rows;
  const auto need = [](sqlite3_stmt* st, int c, const char* column) {
    if (sqlite3_column_type(st, c) == SQLITE_NULL)
      throw std::runtime_error(std::string("run record: applied.") + column +
                               " is NULL at k = " + std::to_string(sqlite3_column_int64(st, 0)));
    return RunDb::column_text(st, c);
  };
  const auto vec = [&](sqlite3_stmt* st, int c, const char* column) {
    return nlohmann::json::parse(need(st, c, column)).get<std::vector<double>>();
  };
  RunDb(db).each_row(
      "SELECT k, controller, command, u, flags, reason FROM applied WHERE arm = ?1 ORDER BY k",
      {arm}, [&](sqlite3_stmt* st) {
        rows.push_back({sqlite3_column_int64(st, 0), need(st, 1, "controller"),
                        vec(st, 2, "command"), vec(st, 3, "u"), sqlite3_column_int64(st, 4),
                        need(st, 5, "reason")});
      });
  return rows;
}

}  // namespace cdlab::test
