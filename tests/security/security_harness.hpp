#pragma once
// Shared by the security tests: a security directory made by `cdlab security init`, a
// scenario long enough to be attacked while it runs, `cdlab run` as a child process, and
// queries of its run record (run.sqlite).

#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "cdlab/orchestrator/child_process.hpp"

namespace cdlab::security_test {

namespace fs = std::filesystem;
using orchestrator::ChildProcess;

inline const std::string kBin = CDLAB_BIN_DIR;
inline const std::string kTestBin = CDLAB_TEST_BIN_DIR;

inline fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("cdlab-security-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs `cdlab ARGS...` to the end; its exit code (-1 on timeout).
inline int run_cdlab(const std::vector<std::string>& args, const fs::path& log,
                     int timeout_s = 120) {
  std::vector<std::string> argv{kBin + "/cdlab"};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess p("cdlab", argv, log.string());
  return p.wait(std::chrono::seconds(timeout_s)).value_or(-1);
}

/// `cdlab security init DIR`.
inline fs::path make_security_dir(const fs::path& base) {
  const fs::path dir = base / "security";
  if (run_cdlab({"security", "init", dir.string()}, base / "security-init.log", 60) != 0)
    throw std::runtime_error("cdlab security init failed; see " +
                             (base / "security-init.log").string());
  return dir;
}

/// The shipped paper-5x5-table1 (the given model: no identification phase) with one SVD arm
/// of `duration` time units (Ts = 0.1: ten samples per time unit) and `seed`.
inline fs::path write_scenario(const fs::path& dir, double duration, unsigned seed) {
  std::string toml = slurp(fs::path(CDLAB_SOURCE_DIR) / "scenarios" / "paper-5x5-table1.toml");
  const auto cut = toml.find("[run]");
  const auto paper = toml.find("[paper]");
  if (cut == std::string::npos || paper == std::string::npos || paper < cut)
    throw std::runtime_error("paper-5x5-table1.toml: no [run] ... [paper] to replace");
  std::ostringstream run;
  run << "[run]\nduration = " << duration << "\nsettle_window = 10.0\nclosed_loop_noise = false\n"
      << "seed = " << seed << "\n\n[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\n"
      << "constraint_set = \"CS-1\"\n\n";
  toml = toml.substr(0, cut) + run.str() + toml.substr(paper);
  const fs::path p = dir / "attacked.toml";
  std::ofstream(p) << toml;
  return p;
}

/// Waits until `needle` appears in the file `log` (the child writes it); false on timeout.
inline bool wait_for_text(const fs::path& log, const std::string& needle,
                          std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (slurp(log).find(needle) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// Read-only queries of a run record.
class Record {
 public:
  explicit Record(const fs::path& db) {
    if (sqlite3_open_v2(db.c_str(), &h_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
      throw std::runtime_error("cannot open " + db.string());
  }
  ~Record() { sqlite3_close(h_); }
  Record(const Record&) = delete;
  Record& operator=(const Record&) = delete;

  /// Every row of `sql` (one text bound to each '?' from `args`), each column as text.
  std::vector<std::vector<std::string>> rows(const std::string& sql,
                                             const std::vector<std::string>& args = {}) const {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(h_, sql.c_str(), -1, &st, nullptr) != SQLITE_OK)
      throw std::runtime_error("sqlite: " + std::string(sqlite3_errmsg(h_)) + " in " + sql);
    for (std::size_t i = 0; i < args.size(); ++i)
      sqlite3_bind_text(st, static_cast<int>(i + 1), args[i].c_str(), -1, SQLITE_TRANSIENT);
    std::vector<std::vector<std::string>> out;
    while (sqlite3_step(st) == SQLITE_ROW) {
      std::vector<std::string> row;
      for (int c = 0; c < sqlite3_column_count(st); ++c) {
        const auto* t = sqlite3_column_text(st, c);
        row.emplace_back(t != nullptr ? reinterpret_cast<const char*>(t) : "");
      }
      out.push_back(std::move(row));
    }
    sqlite3_finalize(st);
    return out;
  }
  long long count(const std::string& sql, const std::vector<std::string>& args = {}) const {
    const auto r = rows(sql, args);
    return r.empty() || r[0].empty() ? -1 : std::stoll(r[0][0]);
  }
  double real(const std::string& sql) const {
    const auto r = rows(sql);
    return r.empty() || r[0].empty() || r[0][0].empty() ? 0.0 : std::stod(r[0][0]);
  }
  /// The recorded profile values y (every sample of every arm).
  std::vector<double> profile_values() const {
    std::vector<double> v;
    for (const auto& r : rows("SELECT y FROM profile ORDER BY arm, k"))
      for (const double y : nlohmann::json::parse(r[0]).get<std::vector<double>>()) v.push_back(y);
    return v;
  }

 private:
  sqlite3* h_ = nullptr;
};

/// Rows of the record that mention `id` anywhere a command's source shows: applied inputs
/// from it or refused because of it, and events (the plant's refusal tallies).
inline long long rows_mentioning(const Record& r, const std::string& id) {
  const std::string like = "%" + id + "%";
  return r.count("SELECT count(*) FROM applied WHERE controller LIKE ?1 OR reason LIKE ?1",
                 {like}) +
         r.count("SELECT count(*) FROM event WHERE detail LIKE ?1", {like}) +
         (r.count("SELECT count(*) FROM sqlite_master WHERE name = 'refused'") > 0
              ? r.count("SELECT count(*) FROM refused WHERE controller LIKE ?1", {like})
              : 0);
}

}  // namespace cdlab::security_test
