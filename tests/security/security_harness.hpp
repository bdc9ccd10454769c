#pragma once
// Shared by the security tests: a security directory made by `cdlab security init`, a
// scenario long enough to be attacked while it runs, and queries of its run record
// (run.sqlite) that throw on failure; the rest is the integration tests' run_harness.hpp.

#include <sqlite3.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "../integration/run_harness.hpp"
#include "cdlab/process/child_process.hpp"

namespace cdlab::security_test {

namespace fs = std::filesystem;
using orchestrator::ChildProcess;
using test::kBin;
using test::run_cdlab;
using test::slurp;
using test::wait_for_text;

inline const std::string kTestBin = CDLAB_TEST_BIN_DIR;

inline fs::path fresh_dir(const std::string& name) { return test::fresh_dir(name, "security"); }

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
  const std::string toml = test::table1_with(
      {.duration = duration,
       .seed = seed,
       .arms = "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n"});
  if (toml.empty())
    throw std::runtime_error("paper-5x5-table1.toml: no [run] ... [paper] to replace");
  return test::write_file(dir / "attacked.toml", toml);
}

/// Read-only queries of a run record that throw on any failure: a security check must not
/// pass because a query could not run.
class Record {
 public:
  explicit Record(const fs::path& db) : db_(db) {
    if (!db_.is_open()) throw std::runtime_error("cannot open " + db.string());
  }

  /// Every row of `sql` (one text bound to each '?' from `args`), each column as text.
  std::vector<std::vector<std::string>> rows(const std::string& sql,
                                             const std::vector<std::string>& args = {}) const {
    auto out = db_.query(sql, args);
    if (!out) throw std::runtime_error("sqlite: " + db_.error() + " in " + sql);
    return std::move(*out);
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
  test::RunDb db_;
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
