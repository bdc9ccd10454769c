#include "cdlab/config/scenario.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include "cdlab/config/scenario_keys.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/text_format.hpp"

namespace cdlab::config {
namespace {

namespace fs = std::filesystem;

std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

// Unknown keys are errors: a misspelt key silently falling back to a default is the worst
// kind of scenario bug.
void only_keys(const toml::table& t, const std::string& where, std::set<std::string> allowed) {
  for (const auto& [k, v] : t) {
    (void)v;
    const std::string key(k.str());
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw ScenarioError(join(where, key), "unknown key (expected one of: " + list + ")");
    }
  }
}

const toml::table* table_at(const toml::table& t, const std::string& key, const std::string& where,
                            bool required) {
  const auto* node = t.get(key);
  if (!node) {
    if (required)
      throw ScenarioError(join(where, key),
                          "missing table [" + join(where, key) +
                              "] (a scenario needs [scenario], [plant] and at least one [[arms]])");
    return nullptr;
  }
  if (!node->is_table()) throw ScenarioError(join(where, key), "must be a table");
  return node->as_table();
}

double get_double(const toml::table& t, const std::string& key, const std::string& where,
                  double fallback, bool required = false) {
  const auto* node = t.get(key);
  if (!node) {
    if (required) throw ScenarioError(join(where, key), "missing");
    return fallback;
  }
  if (auto v = node->value<double>()) {
    if (!std::isfinite(*v)) throw ScenarioError(join(where, key), "must be finite");
    return *v;
  }
  throw ScenarioError(join(where, key), "must be a number");
}

// TOML integers are 64-bit; every caller gives the range it can hold, so a value never wraps
// when it is narrowed (identification.tests = 4294967301 is refused, not run as 5).
long long get_int(const toml::table& t, const std::string& key, const std::string& where,
                  long long fallback, long long lo, long long hi, bool required = false) {
  const auto* node = t.get(key);
  if (!node) {
    if (required) throw ScenarioError(join(where, key), "missing");
    return fallback;
  }
  if (!node->is_integer()) throw ScenarioError(join(where, key), "must be an integer");
  const long long v = node->as_integer()->get();
  if (v < lo || v > hi)
    throw ScenarioError(join(where, key), "must be an integer in " + std::to_string(lo) + ".." +
                                              std::to_string(hi) + ", got " + std::to_string(v));
  return v;
}

bool get_bool(const toml::table& t, const std::string& key, const std::string& where,
              bool fallback) {
  const auto* node = t.get(key);
  if (!node) return fallback;
  if (!node->is_boolean()) throw ScenarioError(join(where, key), "must be true or false");
  return node->as_boolean()->get();
}

std::string get_string(const toml::table& t, const std::string& key, const std::string& where,
                       const std::string& fallback, bool required = false) {
  const auto* node = t.get(key);
  if (!node) {
    if (required) throw ScenarioError(join(where, key), "missing");
    return fallback;
  }
  if (!node->is_string()) throw ScenarioError(join(where, key), "must be a string");
  return std::string(node->as_string()->get());
}

Eigen::VectorXd get_vector(const toml::table& t, const std::string& key, const std::string& where,
                           bool required = false) {
  const auto* node = t.get(key);
  if (!node) {
    if (required) throw ScenarioError(join(where, key), "missing");
    return {};
  }
  const auto* arr = node->as_array();
  if (!arr) throw ScenarioError(join(where, key), "must be an array of numbers");
  Eigen::VectorXd v(static_cast<Eigen::Index>(arr->size()));
  for (std::size_t i = 0; i < arr->size(); ++i) {
    auto x = (*arr)[i].value<double>();
    if (!x || !std::isfinite(*x))
      throw ScenarioError(join(where, key) + "[" + std::to_string(i) + "]",
                          "must be a finite number");
    v(static_cast<Eigen::Index>(i)) = *x;
  }
  return v;
}

void require(bool ok, const std::string& key, const std::string& problem) {
  if (!ok) throw ScenarioError(key, problem);
}

// ---- Reading a key through its declaration (scenario_keys.hpp): its type, bounds and
// choices are checked here and the message says which bound or choice was missed.

std::string key_at(const std::string& where, const KeyDecl& k) {
  return join(where, std::string(k.leaf()));
}

void check_bounds(const KeyDecl& k, double v, const std::string& key) {
  const std::string problem = core::bound_problem(k, v);
  if (!problem.empty()) throw ScenarioError(key, problem);
}

double read_number(const toml::table& t, const KeyDecl& k, const std::string& where,
                   double fallback) {
  const double v = get_double(t, std::string(k.leaf()), where, fallback, k.required);
  check_bounds(k, v, key_at(where, k));
  return v;
}
double read_number(const toml::table& t, const KeyDecl& k, const std::string& where) {
  return read_number(t, k, where, k.default_number);
}

long long read_integer(const toml::table& t, const KeyDecl& k, const std::string& where) {
  const long long lo = core::integer_bound(k.lo), hi = core::integer_bound(k.hi);
  const std::string key = key_at(where, k);
  const long long v =
      get_int(t, std::string(k.leaf()), where, static_cast<long long>(k.default_number), LLONG_MIN,
              LLONG_MAX, k.required);
  if (v < lo || v > hi)
    throw ScenarioError(
        key, "must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi) +
                 core::with_note(v < lo ? k.lo_note : k.hi_note) + ", got " + std::to_string(v));
  return v;
}

bool read_bool(const toml::table& t, const KeyDecl& k, const std::string& where, bool fallback) {
  return get_bool(t, std::string(k.leaf()), where, fallback);
}
bool read_bool(const toml::table& t, const KeyDecl& k, const std::string& where) {
  return read_bool(t, k, where, k.default_number != 0);
}

std::string read_string(const toml::table& t, const KeyDecl& k, const std::string& where,
                        const std::string& fallback) {
  std::string v = get_string(t, std::string(k.leaf()), where, fallback, k.required);
  const std::string problem = core::choice_problem(k, v);
  if (!problem.empty()) throw ScenarioError(key_at(where, k), problem);
  return v;
}
std::string read_string(const toml::table& t, const KeyDecl& k, const std::string& where) {
  return read_string(t, k, where, std::string());
}

Eigen::VectorXd read_numbers(const toml::table& t, const KeyDecl& k, const std::string& where,
                             bool required) {
  Eigen::VectorXd v = get_vector(t, std::string(k.leaf()), where, required);
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    std::string key = key_at(where, k);
    key += '[';
    key += std::to_string(i);
    key += ']';
    check_bounds(k, v(i), key);
  }
  return v;
}

// Component ids travel in DDS samples and name log files: a short lower-case word.
void require_component_name(const std::string& name, const std::string& key) {
  static const std::set<std::string> reserved = {"plant", "identifier", "orchestrator"};
  bool ok = !name.empty() && name.size() <= 32 && name[0] >= 'a' && name[0] <= 'z';
  for (const char c : name)
    ok = ok && ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_');
  require(ok, key,
          "must be a controller name of 1-32 characters a-z, 0-9, '-', '_' starting with a "
          "letter");
  require(!reserved.count(name), key,
          "\"" + name + "\" is a component of its own, not a controller");
}

// Names that become file names (run folders, figures/time_<arm>.dat), gnuplot titles and DDS
// strings: letters, digits, '.', '_' and '-', starting with a letter or digit (so never "." or
// ".." or an option), at most 64 characters. Anything else is refused at validation.
void require_safe_name(const std::string& name, const std::string& key) {
  bool ok = !name.empty() && name.size() <= limits::kMaxNameLength &&
            std::isalnum(static_cast<unsigned char>(name[0]));
  for (const char c : name)
    ok = ok && c > 0 &&
         (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-');
  if (!ok) {
    // Quote the refused name only when it is printable, so a message stays one line.
    bool printable = name.size() <= 200;
    for (const char c : name)
      printable = printable && c >= 0x20 && c < 0x7f && c != '"' && c != '\\';
    throw ScenarioError(key, "must be a name of 1-" + std::to_string(limits::kMaxNameLength) +
                                 " characters A-Z, a-z, 0-9, '.', '_', '-' starting with a "
                                 "letter or digit" +
                                 (printable ? ", got \"" + name + "\"" : std::string()));
  }
}

core::SettingsTable::Value setting_value(const toml::node& v, const std::string& key) {
  if (const auto* i = v.as_integer()) return static_cast<std::int64_t>(i->get());
  if (const auto* d = v.as_floating_point()) {
    if (!std::isfinite(d->get())) throw ScenarioError(key, "must be finite");
    return d->get();
  }
  if (const auto* b = v.as_boolean()) return b->get();
  if (const auto* str = v.as_string()) return std::string(str->get());
  if (const auto* arr = v.as_array()) {
    std::vector<double> out;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      auto x = (*arr)[i].value<double>();
      if (!x || !std::isfinite(*x))
        throw ScenarioError(key + "[" + std::to_string(i) + "]", "must be a finite number");
      out.push_back(*x);
    }
    return out;
  }
  throw ScenarioError(key, "must be a number, integer, boolean, string or array of numbers");
}

std::string fmt(double x) { return core::format_number(x == 0 ? 0.0 : x); }  // never "-0"

// An array of distinct 0-based actuator indices below n.
std::vector<int> actuator_list(const toml::node& node, const std::string& key, int n) {
  const auto* arr = node.as_array();
  if (!arr) throw ScenarioError(key, "must be an array of actuator indices");
  std::vector<int> out;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const std::string wi = key + "[" + std::to_string(i) + "]";
    const auto x = (*arr)[i].value<double>();
    require(x && std::isfinite(*x) && *x == std::floor(*x) && *x >= 0 && *x < n, wi,
            "must be an actuator index in 0.." + std::to_string(n - 1) +
                (x ? ", got " + fmt(*x) : std::string()));
    const int a = static_cast<int>(*x);
    require(std::find(out.begin(), out.end(), a) == out.end(), wi,
            "actuator " + std::to_string(a) + " appears twice");
    out.push_back(a);
  }
  return out;
}

// plant.matrix: n arrays of n finite numbers, row by row.
Eigen::MatrixXd get_matrix(const toml::table& t, const std::string& key, const std::string& where,
                           int n) {
  const std::string k = join(where, key);
  const auto* rows = t.get(key)->as_array();
  const std::string shape =
      "must be an array of n = " + std::to_string(n) + " rows of " + std::to_string(n) + " numbers";
  if (!rows) throw ScenarioError(k, shape);
  require(static_cast<long long>(rows->size()) == n, k,
          shape + ", got " + std::to_string(rows->size()) + " rows");
  Eigen::MatrixXd g(n, n);
  for (int i = 0; i < n; ++i) {
    const std::string ki = k + "[" + std::to_string(i) + "]";
    const auto* row = (*rows)[static_cast<std::size_t>(i)].as_array();
    if (!row) throw ScenarioError(ki, "must be an array of " + std::to_string(n) + " numbers");
    require(static_cast<long long>(row->size()) == n, ki,
            "must have " + std::to_string(n) + " numbers, got " + std::to_string(row->size()));
    for (int j = 0; j < n; ++j) {
      const auto x = (*row)[static_cast<std::size_t>(j)].value<double>();
      if (!x || !std::isfinite(*x))
        throw ScenarioError(ki + "[" + std::to_string(j) + "]", "must be a finite number");
      g(i, j) = *x;
    }
  }
  return g;
}

// The memory bump identification needs, bounded before anything is built: the least-squares
// regressor and its m x m covariance, and the step responses the dynamics fit keeps.
void check_identification_size(const Scenario& s) {
  const auto& p = s.plant;
  const auto& id = s.identification;
  const double n = p.n;
  const bool general = p.structure == core::StructureKind::general;
  const double m = general ? n * n : static_cast<double>(p.parameters.size());
  require(m <= static_cast<double>(limits::kMaxIdentifiedParameters),
          general ? "plant.n" : "plant.parameters",
          "bump identification of " + fmt(m) + " parameters" +
              (general ? " (n^2 for the general structure)" : std::string()) +
              ", more than the limit of " + std::to_string(limits::kMaxIdentifiedParameters));
  const double rows = n * id.tests * id.scans_per_test;
  require(rows * m <= limits::kMaxRegressorValues, "identification.tests",
          "the least-squares regressor would be (n x tests x scans_per_test) x parameters = " +
              fmt(rows) + " x " + fmt(m) + ", more than " + fmt(limits::kMaxRegressorValues) +
              " values; use fewer tests or scans");
  const double wait = id.wait > 0 ? id.wait : p.theta + 8 * p.tau;
  const double w = std::ceil(wait / p.sample_time - 1e-9);  // BumpPlan::wait_samples
  require(static_cast<double>(id.tests) * (w + 1) * n <= limits::kMaxBufferedValues,
          id.wait > 0 ? "identification.wait" : "plant.tau",
          std::string(id.wait > 0 ? "" : "with the default wait theta + 8 tau, ") +
              "the step responses would hold tests x (wait / sample_time + 1) x n = " +
              fmt(static_cast<double>(id.tests) * (w + 1) * n) + " values, more than " +
              fmt(limits::kMaxBufferedValues));
  require(id.scans_per_test <= w, "identification.scans_per_test",
          "must be at most the " + fmt(w) + " samples of the wait, got " +
              std::to_string(id.scans_per_test));
}

// The text sent in RESET for a scenario whose matrix came from a file: the same table with
// plant.matrix_file replaced by plant.matrix. toml++ writes every double with max_digits10
// digits, so the numbers read back are the file's to the bit.
std::string with_inline_matrix(const toml::table& root, const Eigen::MatrixXd& g) {
  toml::table copy = root;
  toml::table* plant = copy["plant"].as_table();
  plant->erase("matrix_file");
  toml::array rows;
  for (Eigen::Index i = 0; i < g.rows(); ++i) {
    toml::array row;
    for (Eigen::Index j = 0; j < g.cols(); ++j) row.push_back(g(i, j));
    rows.push_back(std::move(row));
  }
  plant->insert_or_assign("matrix", std::move(rows));
  std::ostringstream out;
  out << toml::toml_formatter{copy};
  return out.str();
}

}  // namespace

Eigen::MatrixXd PlantSection::true_matrix() const {
  if (structure == core::StructureKind::general) return matrix;
  return core::make_structure(structure, n, static_cast<int>(parameters.size()))
      ->matrix(parameters);
}

const ControllerSpec& Scenario::controller(const std::string& cname) const {
  const auto it = controllers.find(cname);
  if (it == controllers.end())
    throw ScenarioError("controllers." + cname,
                        "no controller \"" + cname + "\" in scenario " + name);
  return it->second;
}

std::vector<std::string> Scenario::arm_controllers(const ArmSpec& arm) const {
  std::vector<std::string> out{arm.controller};
  for (const auto& sw : arm.swaps)
    if (std::find(out.begin(), out.end(), sw.to) == out.end()) out.push_back(sw.to);
  return out;
}

Eigen::VectorXd true_gains(const Scenario& s) {
  if (s.plant.structure == core::StructureKind::circulant)
    return core::circulant_gain_map(s.plant.n, static_cast<int>(s.plant.parameters.size())) *
           s.plant.parameters;
  return core::pseudo_svd(s.plant.true_matrix()).gains;
}

const core::ConstraintSet& Scenario::constraint_set(const std::string& cs_name) const {
  const auto it = constraint_sets.find(cs_name);
  if (it == constraint_sets.end())
    throw ScenarioError("constraint_sets." + cs_name, "no such constraint set in scenario " + name);
  return it->second;
}

namespace {

/// Every arm's standby is an instance like the owner (kind, command, settings) with a lower
/// strength, so its moves are the owner's and DDS ownership prefers the owner while it lives.
/// A standby without a [controllers.NAME] table is the owner's copy with strength - 1.
void check_standbys(Scenario& s) {
  for (std::size_t i = 0; i < s.run.arms.size(); ++i) {
    const ArmSpec& arm = s.run.arms[i];
    if (arm.standby.empty()) continue;
    const std::string w = "arms[" + std::to_string(i) + "].standby";
    const ControllerSpec& owner = s.controllers.at(arm.controller);
    const auto it = s.controllers.find(arm.standby);
    if (it == s.controllers.end()) {
      require(owner.strength > 1, w,
              "the owner controllers." + owner.name +
                  " has strength 1; a standby needs a lower one (give the owner more)");
      require(s.controllers.size() < limits::kMaxControllers, "controllers",
              "at most " + std::to_string(limits::kMaxControllers) + " instances");
      ControllerSpec copy = owner;
      copy.name = arm.standby;
      copy.strength = owner.strength - 1;
      s.controllers[arm.standby] = std::move(copy);
      continue;
    }
    const ControllerSpec& sb = it->second;
    const std::string key = "controllers." + sb.name;
    require(sb.kind == owner.kind, key + ".kind",
            "the standby of " + owner.name + " must be of its kind \"" + owner.kind + "\", got \"" +
                sb.kind + "\"");
    require(sb.command == owner.command && sb.args == owner.args, key + ".command",
            "the standby of " + owner.name + " must run the same command and args");
    require(sb.settings.values() == owner.settings.values(), key,
            "the standby of " + owner.name +
                " must have the same settings (its moves are the "
                "owner's only then)");
    require(sb.strength < owner.strength, key + ".strength",
            "must be below the owner's (controllers." + owner.name + ".strength = " +
                std::to_string(owner.strength) + "), got " + std::to_string(sb.strength));
  }
}

}  // namespace

long long arm_samples(const Scenario& s) {
  return std::llround(s.run.max_duration / s.plant.sample_time);
}

long long min_arm_samples(const Scenario& s) {
  return std::llround(s.run.min_duration / s.plant.sample_time);
}

long long settle_window_samples(const Scenario& s) {
  return std::llround(s.run.settle_window / s.plant.sample_time);
}

long long swap_sample(const Scenario& s, const SwapSpec& swap) {
  // Bounded before the cast: at < duration, and duration / Ts is validated first.
  const double k = std::round(swap.at / s.plant.sample_time);
  return k > static_cast<double>(limits::kMaxArmSamples) ? limits::kMaxArmSamples
                                                         : static_cast<long long>(k);
}

namespace {

using namespace keys;

// ---- The per-key pass, one function per table. Each key is read through its declaration;
// what a key's bounds cannot say (its relation to other keys) follows it in the same table
// when it needs only that table, else in the cross-key checks further down.

void check_top_level(const toml::table& root) {
  std::string names;
  std::set<std::string> top;
  for (const TableDecl& t : scenario_tables()) {
    const std::string_view path = t.path;
    const std::string first(path.substr(0, path.find_first_of(".[")));
    if (top.insert(first).second) names += (names.empty() ? "" : ", ") + first;
  }
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (top.count(key)) continue;
    if (v.is_table())
      throw ScenarioError(key, "unknown table; a controller's settings go in [controllers." + key +
                                   "] (tables: " + names + ")");
    throw ScenarioError(key, "unknown key at the top level");
  }
}

// The keys a table declares and the tables inside it ("arms[]": ..., "swaps"), for the
// unknown-key refusal.
std::set<std::string> declared_keys(std::string_view table_path) {
  std::set<std::string> out;
  bool found = false;
  for (const TableDecl& t : scenario_tables()) {
    if (t.path == table_path) {
      found = true;
      for (const KeyDecl* k : t.keys) out.emplace(k->leaf());
    } else if (t.path.size() > table_path.size() + 1 && t.path.starts_with(table_path) &&
               t.path[table_path.size()] == '.') {
      const std::string_view rest = t.path.substr(table_path.size() + 1);
      out.emplace(rest.substr(0, rest.find_first_of(".[")));
    }
  }
  if (!found) throw std::logic_error("no table " + std::string(table_path) + " declared");
  return out;
}

const toml::table& required_table(const toml::table& root, const std::string& name,
                                  const std::string& origin) {
  if (root.empty())
    throw ScenarioError(origin,
                        "the scenario is empty; it needs at least the tables [scenario], "
                        "[plant] and one [[arms]]");
  return *table_at(root, name, "", true);
}

void parse_scenario_table(const toml::table& root, Scenario& s, const std::string& origin) {
  const auto& sc = required_table(root, "scenario", origin);
  only_keys(sc, "scenario", declared_keys("scenario"));
  s.name = read_string(sc, scenario_name, "scenario");
  require_safe_name(s.name, "scenario.name");
  s.description = read_string(sc, scenario_description, "scenario");
}

void parse_plant(const toml::table& root, Scenario& s, const std::string& origin,
                 FileAccess files) {
  const auto& pt = required_table(root, "plant", origin);
  only_keys(pt, "plant", declared_keys("plant"));
  auto& p = s.plant;
  p.n = static_cast<int>(read_integer(pt, plant_n, "plant"));
  const std::string kind =
      read_string(pt, plant_structure, "plant", std::string(default_string(plant_structure)));
  p.structure = core::structure_kind_from_string(kind);
  if (p.structure == core::StructureKind::general) {
    require(!pt.contains("parameters"), "plant.parameters",
            "not used by the general structure (it takes matrix or matrix_file)");
    require(pt.contains("matrix") != pt.contains("matrix_file"), "plant.matrix",
            "the general structure needs exactly one of plant.matrix (inline) and "
            "plant.matrix_file");
    if (pt.contains("matrix")) {
      p.matrix = get_matrix(pt, "matrix", "plant", p.n);
    } else {
      p.matrix_file = read_string(pt, plant_matrix_file, "plant");
      // A scenario that came over DDS names a file on someone else's host: the orchestrator
      // read the scenario from disk and sends the matrix inline.
      require(files == FileAccess::resolve, "plant.matrix_file",
              "not allowed in a scenario received over DDS; the orchestrator sends the matrix "
              "inline (plant.matrix)");
      require(!p.matrix_file.empty() && p.matrix_file.find('\0') == std::string::npos,
              "plant.matrix_file", "must be a file name");
      fs::path mf(p.matrix_file);
      if (mf.is_relative() && origin.find('/') != std::string::npos)
        mf = fs::path(origin).parent_path() / mf;
      try {
        p.matrix = core::GeneralStructure::load_matrix(mf.string());
      } catch (const std::exception& e) {
        throw ScenarioError("plant.matrix_file", e.what());
      }
      require(p.matrix.rows() == p.n, "plant.matrix_file",
              "matrix is " + std::to_string(p.matrix.rows()) + " x " +
                  std::to_string(p.matrix.cols()) + " but plant.n = " + std::to_string(p.n));
    }
    // The entries of G, inline or from the file, within the declared magnitudes.
    for (Eigen::Index i = 0; i < p.matrix.rows(); ++i)
      for (Eigen::Index j = 0; j < p.matrix.cols(); ++j) {
        const std::string problem = core::bound_problem(plant_matrix, p.matrix(i, j));
        if (problem.empty()) continue;
        std::string key = p.matrix_file.empty() ? "plant.matrix" : "plant.matrix_file";
        key += '[';
        key += std::to_string(i);
        key += "][";
        key += std::to_string(j);
        key += ']';
        throw ScenarioError(key, problem);
      }
  } else {
    for (const char* key : {"matrix", "matrix_file"})
      require(!pt.contains(key), std::string("plant.") + key,
              "only for structure = \"general\" (this plant is " + kind + ")");
    p.parameters = read_numbers(pt, plant_parameters, "plant", true);
    const int m = static_cast<int>(p.parameters.size());
    const int max_m = p.structure == core::StructureKind::circulant ? p.n / 2 + 1 : p.n;
    require(m >= 1 && m <= max_m, "plant.parameters",
            "needs 1.." + std::to_string(max_m) + " entries for n = " + std::to_string(p.n) +
                ", got " + std::to_string(m));
  }
  p.tau = read_number(pt, plant_tau, "plant");
  p.theta = read_number(pt, plant_theta, "plant");
  p.sample_time = read_number(pt, plant_sample_time, "plant");
  // The plant integrates every sample with a bounded number of CVODE steps, and every model a
  // controller designs on keeps tau / Ts bounded (bounds::kMaxSamplesPerLag, kMaxLagSamples).
  require(p.sample_time <= bounds::kMaxSamplesPerLag * p.tau, "plant.sample_time",
          "must be at most " + format_bound(bounds::kMaxSamplesPerLag) +
              " plant.tau = " + fmt(bounds::kMaxSamplesPerLag * p.tau) +
              " (the plant's CVODE integration fails from about 1e4 samples per time "
              "constant), got " +
              fmt(p.sample_time));
  require(p.tau <= bounds::kMaxLagSamples * p.sample_time, "plant.tau",
          "must be at most " + format_bound(bounds::kMaxLagSamples) +
              " plant.sample_time = " + fmt(bounds::kMaxLagSamples * p.sample_time) +
              " (a model's tau / Ts limit), got " + fmt(p.tau));
  // The plant keeps ceil(theta / Ts) + 2 inputs of n actuators (docs/DESIGN.md §3).
  const double delay_samples = std::ceil(p.theta / p.sample_time);
  require(delay_samples <= static_cast<double>(limits::kMaxDelaySamples), "plant.theta",
          "theta / sample_time = " + fmt(delay_samples) +
              " samples of delay, more than the "
              "limit of " +
              std::to_string(limits::kMaxDelaySamples));
  require((delay_samples + 2) * p.n <= limits::kMaxBufferedValues, "plant.theta",
          "the delay line would hold " + fmt((delay_samples + 2) * p.n) +
              " values (n x theta / sample_time), more than the limit of " +
              fmt(limits::kMaxBufferedValues));
  p.noise_variance = read_number(pt, plant_noise_variance, "plant");
  p.integration =
      read_string(pt, plant_integration, "plant", std::string(default_string(plant_integration)));
  p.cvode_max_steps = static_cast<long>(read_integer(pt, plant_cvode_max_steps, "plant"));
}

void parse_constraint_sets(const toml::table& root, Scenario& s) {
  const bool periodic = s.plant.structure == core::StructureKind::circulant;
  if (const auto* cst = table_at(root, "constraint_sets", "", false)) {
    require(cst->size() <= limits::kMaxConstraintSets, "constraint_sets",
            "at most " + std::to_string(limits::kMaxConstraintSets) + " sets, got " +
                std::to_string(cst->size()));
    const auto allowed = declared_keys("constraint_sets.<name>");
    for (const auto& [k, v] : *cst) {
      const std::string csname(k.str());
      require_safe_name(csname, "constraint_sets");
      const std::string where = "constraint_sets." + csname;
      if (!v.is_table()) throw ScenarioError(where, "must be a table");
      const auto& t = *v.as_table();
      only_keys(t, where, allowed);
      core::ConstraintSet c;
      c.name = csname;
      c.u_min = read_number(t, cs_u_min, where);
      c.u_max = read_number(t, cs_u_max, where);
      c.bend_limit = read_number(t, cs_bend_limit, where);
      c.periodic = read_bool(t, cs_periodic, where, periodic);
      require(c.u_min < c.u_max, where,
              "u_min (" + fmt(c.u_min) + ") must be below u_max (" + fmt(c.u_max) + ")");
      require(c.u_min <= 0 && c.u_max >= 0, where, "the operating point u = 0 must be allowed");
      s.constraint_sets[csname] = c;
    }
  }
  if (s.constraint_sets.empty()) {
    s.constraint_sets["CS-1"] = core::ConstraintSet::cs1(periodic);
    s.constraint_sets["CS-2"] = core::ConstraintSet::cs2(periodic);
  }
}

void parse_disturbance(const toml::table& root, Scenario& s) {
  const bool periodic = s.plant.structure == core::StructureKind::circulant;
  const auto* dt = table_at(root, "disturbance", "", false);
  if (!dt) return;
  only_keys(*dt, "disturbance", declared_keys("disturbance"));
  auto& d = s.disturbance;
  d.kind = read_string(*dt, disturbance_kind, "disturbance",
                       std::string(periodic ? choices::disturbance[0] : choices::disturbance[1]));
  d.rho = read_number(*dt, disturbance_rho, "disturbance");
  d.sigma = read_number(*dt, disturbance_sigma, "disturbance");
  // A zero disturbance makes sigma_initial 0, and every arm's sigma_final is compared with
  // it: the way to run without one is kind = "none".
  if (d.kind != "none")
    require(d.sigma > 0, "disturbance.sigma",
            "must be > 0 (kind = \"none\" for no disturbance), got " + fmt(d.sigma));
}

void parse_identification(const toml::table& root, Scenario& s) {
  const auto& p = s.plant;
  auto& id = s.identification;
  const auto* it = table_at(root, "identification", "", false);
  if (!it) {
    if (id.actuators.empty()) id.actuators.push_back(p.n / 2);
    return;
  }
  only_keys(*it, "identification", declared_keys("identification"));
  const std::string w = "identification";
  id.mode = read_string(*it, id_mode, w, std::string(default_string(id_mode)));
  id.tests = static_cast<int>(read_integer(*it, id_tests, w));
  if (const auto* an = it->get("actuators"))
    id.actuators = actuator_list(*an, "identification.actuators", p.n);
  if (const auto* apn = it->get("actuators_per_test")) {
    const std::string key = "identification.actuators_per_test";
    const auto* arr = apn->as_array();
    if (!arr) throw ScenarioError(key, "must be an array of arrays of actuator indices");
    require(!it->contains("actuators"), key,
            "replaces identification.actuators; give only one of them");
    require(static_cast<long long>(arr->size()) == id.tests, key,
            "needs one array per test (identification.tests = " + std::to_string(id.tests) +
                "), got " + std::to_string(arr->size()));
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string wi = key + "[" + std::to_string(i) + "]";
      id.actuators_per_test.push_back(actuator_list((*arr)[i], wi, p.n));
      require(!id.actuators_per_test.back().empty(), wi, "must name at least one actuator");
    }
  }
  if (id.actuators.empty()) id.actuators.push_back(p.n / 2);
  id.alpha = read_number(*it, id_alpha, w);
  id.wait = read_number(*it, id_wait, w);
  if (id.wait > 0)
    require(id.wait > p.theta + 5 * p.tau, "identification.wait",
            "must exceed theta + 5 tau = " + fmt(p.theta + 5 * p.tau) + " for steady state, got " +
                fmt(id.wait));
  id.scans_per_test = static_cast<int>(read_integer(*it, id_scans_per_test, w));
  id.estimate_variance = read_bool(*it, id_estimate_variance, w);
  id.fit_dynamics = read_bool(*it, id_fit_dynamics, w);
  id.constraint_set =
      read_string(*it, id_constraint_set, w, std::string(default_string(id_constraint_set)));
  require(s.constraint_sets.count(id.constraint_set) > 0, "identification.constraint_set",
          "no constraint set named \"" + id.constraint_set + "\"");
  id.parameters = read_numbers(*it, id_parameters, w, id.mode == "given");
  id.gain_radius = read_numbers(*it, id_gain_radius, w, id.mode == "given");
  if (id.mode == "given") {
    require(p.structure == core::StructureKind::circulant, "identification.mode",
            "\"given\" needs a circulant plant");
    require(id.parameters.size() >= 1 && id.parameters.size() <= p.n / 2 + 1,
            "identification.parameters", "needs 1.." + std::to_string(p.n / 2 + 1) + " entries");
    const int distinct = core::distinct_gain_count(p.n);
    require(id.gain_radius.size() == distinct, "identification.gain_radius",
            "needs one radius per distinct gain (" + std::to_string(distinct) + "), got " +
                std::to_string(id.gain_radius.size()));
  }
}

void parse_controllers(const toml::table& root, Scenario& s, const std::string& origin) {
  const auto* ct = table_at(root, "controllers", "", false);
  if (!ct) return;
  require(ct->size() <= limits::kMaxControllers, "controllers",
          "at most " + std::to_string(limits::kMaxControllers) + " instances, got " +
              std::to_string(ct->size()));
  for (const auto& [k, v] : *ct) {
    const std::string name(k.str());
    const std::string where = "controllers." + name;
    require_component_name(name, where);
    if (!v.is_table()) throw ScenarioError(where, "must be a table");
    const auto& t = *v.as_table();
    ControllerSpec spec;
    spec.name = name;
    spec.kind = name;
    // The run's keys are declared; every other key is the controller's own setting, validated
    // by the controller (config::validate_controllers).
    for (const auto& [kk, vv] : t) {
      const std::string key(kk.str());
      const std::string w = where + "." + key;
      if (key == ctl_kind.leaf()) {
        spec.kind = read_string(t, ctl_kind, where, name);
        require_component_name(spec.kind, w);
      } else if (key == ctl_command.leaf()) {
        spec.command = read_string(t, ctl_command, where);
        require(!spec.command.empty() && spec.command.find('\0') == std::string::npos, w,
                "must be a program name or path");
      } else if (key == ctl_args.leaf()) {
        const auto* arr = vv.as_array();
        if (!arr) throw ScenarioError(w, "must be an array of strings");
        for (std::size_t i = 0; i < arr->size(); ++i) {
          const auto* str = (*arr)[i].as_string();
          if (!str) throw ScenarioError(w + "[" + std::to_string(i) + "]", "must be a string");
          spec.args.emplace_back(str->get());
        }
      } else if (key == ctl_strength.leaf()) {
        spec.strength = static_cast<int>(read_integer(t, ctl_strength, where));
      } else {
        spec.settings.set(key, setting_value(vv, w));
      }
    }
    if (!spec.command.empty()) {
      fs::path cmd(spec.command);
      if (cmd.is_relative() && spec.command.find('/') != std::string::npos &&
          origin.find('/') != std::string::npos)
        spec.command = (fs::path(origin).parent_path() / cmd).lexically_normal().string();
    }
    s.controllers[name] = std::move(spec);
  }
}

void parse_run(const toml::table& root, Scenario& s) {
  const auto& p = s.plant;
  // The keys the horizons came from, for the messages below.
  std::string min_key = "run.duration", max_key = "run.duration";
  if (const auto* rt = table_at(root, "run", "", false)) {
    only_keys(*rt, "run", declared_keys("run"));
    const bool fixed = rt->get("duration") != nullptr;
    const bool has_min = rt->get("min_duration") != nullptr;
    const bool has_max = rt->get("max_duration") != nullptr;
    // `duration` is the fixed clock; with a min or max too, which one wins would be a guess.
    require(!fixed || (!has_min && !has_max), "run.duration",
            std::string("is the fixed clock (min_duration = max_duration = duration) and cannot "
                        "be combined with ") +
                (has_min ? "run.min_duration" : "run.max_duration") +
                "; give either duration or min_duration/max_duration");
    if (fixed) {
      s.run.max_duration = read_number(*rt, run_duration, "run");
      s.run.min_duration = s.run.max_duration;
    } else {
      min_key = "run.min_duration";
      max_key = has_max ? "run.max_duration" : "run.min_duration";
      s.run.min_duration = read_number(*rt, run_min_duration, "run");
      // Without a maximum the arm runs exactly its minimum (a fixed clock).
      s.run.max_duration = read_number(*rt, run_max_duration, "run", s.run.min_duration);
      require(s.run.min_duration <= s.run.max_duration, "run.min_duration",
              "must be <= run.max_duration (" + fmt(s.run.max_duration) + "), got " +
                  fmt(s.run.min_duration) + (has_min ? "" : " (the default)"));
    }
    s.run.settle_window = read_number(*rt, run_settle_window, "run");
    require(s.run.settle_window <= s.run.min_duration, "run.settle_window",
            "must be in (0, run.min_duration = " + fmt(s.run.min_duration) + "], got " +
                fmt(s.run.settle_window));
    s.run.settle_tolerance = read_number(*rt, run_settle_tolerance, "run");
    s.run.closed_loop_noise = read_bool(*rt, run_closed_loop_noise, "run");
    s.run.seed = static_cast<std::uint64_t>(read_integer(*rt, run_seed, "run"));
    s.run.wait_readers = static_cast<int>(read_integer(*rt, run_wait_readers, "run"));
    s.run.wait_readers_timeout = read_number(*rt, run_wait_readers_timeout, "run");
  }
  // Samples per arm, computed in double first: duration / Ts can be anything before the
  // bound, and a cast of an out-of-range double is undefined. The maximum bounds memory and
  // time; the minimum must still be a sample.
  const double samples = std::round(s.run.max_duration / p.sample_time);
  require(samples >= 1, max_key,
          "must last at least one sample (sample_time " + fmt(p.sample_time) + "), got " +
              fmt(s.run.max_duration));
  require(samples <= static_cast<double>(limits::kMaxArmSamples), max_key,
          "duration / sample_time = " + fmt(samples) +
              " samples per arm, more than the limit "
              "of " +
              std::to_string(limits::kMaxArmSamples));
  require(std::round(s.run.min_duration / p.sample_time) >= 1, min_key,
          "must last at least one sample (sample_time " + fmt(p.sample_time) + "), got " +
              fmt(s.run.min_duration));
  require(std::round(s.run.settle_window / p.sample_time) >= 1, "run.settle_window",
          "must span at least one sample (sample_time " + fmt(p.sample_time) + "), got " +
              fmt(s.run.settle_window));
}

ArmSpec parse_arm(const toml::table& t, const std::string& w, const Scenario& s) {
  const auto& p = s.plant;
  const long long min_samples = min_arm_samples(s);
  only_keys(t, w, declared_keys("arms[]"));
  ArmSpec a;
  a.controller = read_string(t, arm_controller, w);
  require_component_name(a.controller, w + ".controller");
  a.constraint_set =
      read_string(t, arm_constraint_set, w, std::string(default_string(arm_constraint_set)));
  require(s.constraint_sets.count(a.constraint_set) > 0, w + ".constraint_set",
          "no constraint set named \"" + a.constraint_set + "\"");
  a.name = read_string(t, arm_name, w, a.controller + "-" + a.constraint_set);
  require_safe_name(a.name, w + ".name");
  // The identification phase records and seeds its noise under this name.
  require(a.name != "identification", w + ".name",
          "\"identification\" is the name of the identification phase");
  if (const auto* sn = t.get("swaps")) {
    const auto* sa = sn->as_array();
    if (!sa) throw ScenarioError(w + ".swaps", "must be an array of {at, to} tables");
    require(sa->size() <= limits::kMaxSwapsPerArm, w + ".swaps",
            "at most " + std::to_string(limits::kMaxSwapsPerArm) + " swaps, got " +
                std::to_string(sa->size()));
    const auto allowed = declared_keys("arms[].swaps[]");
    double last = 0;
    long long last_k = 0;
    for (std::size_t j = 0; j < sa->size(); ++j) {
      const std::string ws = w + ".swaps[" + std::to_string(j) + "]";
      const auto* st = (*sa)[j].as_table();
      if (!st) throw ScenarioError(ws, "must be a table {at = ..., to = ...}");
      only_keys(*st, ws, allowed);
      SwapSpec sw;
      sw.at = read_number(*st, swap_at, ws);
      sw.to = read_string(*st, swap_to, ws);
      require_component_name(sw.to, ws + ".to");
      // Inside the minimum: an arm may end (settled) at any check from min_duration on,
      // and a swap must happen in every run of the scenario.
      require(sw.at > last && sw.at < s.run.min_duration, ws + ".at",
              "must increase and lie inside (0, run.min_duration = " + fmt(s.run.min_duration) +
                  "), got " + fmt(sw.at));
      // The hand-over happens at a sample: it must be one of the arm's, after sample 0
      // (where the arm's controller starts) and after the previous swap's.
      const long long k = swap_sample(s, sw);
      require(k >= 1 && k < min_samples, ws + ".at",
              "lands on sample " + std::to_string(k) +
                  ", outside the arm's guaranteed samples 1.." + std::to_string(min_samples - 1) +
                  " (sample_time " + fmt(p.sample_time) + ")");
      require(k > last_k, ws + ".at",
              "lands on sample " + std::to_string(k) + " like the swap before it");
      last = sw.at;
      last_k = k;
      a.swaps.push_back(sw);
    }
  }
  a.model = read_string(t, arm_model, w, std::string(default_string(arm_model)));
  a.standby = read_string(t, arm_standby, w);
  if (!a.standby.empty()) {
    require_component_name(a.standby, w + ".standby");
    require(a.standby != a.controller, w + ".standby",
            "must name another instance than the arm's controller \"" + a.controller + "\"");
    // The standby shadows the arm's one controller; swaps would leave it shadowing the
    // wrong one.
    require(a.swaps.empty(), w + ".standby",
            "an arm with a hot standby cannot have swaps (" + std::to_string(a.swaps.size()) +
                " given)");
  }
  return a;
}

void parse_arms(const toml::table& root, Scenario& s) {
  if (const auto* an = root.get("arms")) {
    const auto* arr = an->as_array();
    if (!arr) throw ScenarioError("arms", "must be an array of tables ([[arms]])");
    require(arr->size() <= limits::kMaxArms, "arms",
            "at most " + std::to_string(limits::kMaxArms) + " arms, got " +
                std::to_string(arr->size()));
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string w = "arms[" + std::to_string(i) + "]";
      const auto* t = (*arr)[i].as_table();
      if (!t) throw ScenarioError(w, "must be a table");
      ArmSpec a = parse_arm(*t, w, s);
      for (const auto& other : s.run.arms)
        require(other.name != a.name, w + ".name", "duplicate arm name \"" + a.name + "\"");
      s.run.arms.push_back(std::move(a));
    }
  }
  require(!s.run.arms.empty(), "arms", "at least one [[arms]] table is needed");
  // Every arm's series (y and u per lane, thinned to kKeptSeriesSamples) is kept in memory
  // for the report.
  const double kept = static_cast<double>(std::min(arm_samples(s), limits::kKeptSeriesSamples));
  const double recorded = static_cast<double>(s.run.arms.size()) * kept * s.plant.n;
  require(recorded <= limits::kMaxRecordedValues, "arms",
          "arms x kept samples x n = " + fmt(recorded) +
              " recorded values, more than the limit of " + fmt(limits::kMaxRecordedValues) +
              "; use fewer arms or a shorter run");
}

void parse_paper(const toml::table& root, Scenario& s) {
  const auto* pr = table_at(root, "paper", "", false);
  if (!pr) return;
  only_keys(*pr, "paper", declared_keys("paper"));
  if (const auto* sg = table_at(*pr, "sigma", "paper", false))
    for (const auto& [k, v] : *sg) {
      s.paper.sigma[std::string(k.str())] =
          get_double(*sg, std::string(k.str()), "paper.sigma", 0, true);
    }
  const Eigen::VectorXd g = read_numbers(*pr, paper_model_gains, "paper", false);
  s.paper.model_gains.assign(g.data(), g.data() + g.size());
  const Eigen::VectorXd r = read_numbers(*pr, paper_gain_radius, "paper", false);
  s.paper.gain_radius.assign(r.data(), r.data() + r.size());
  if (const auto* dg = table_at(*pr, "design", "paper", false))
    for (const auto& [ck, cv] : *dg) {
      const std::string w = "paper.design." + std::string(ck.str());
      if (!cv.is_table()) throw ScenarioError(w, "must be a table of fact = number");
      for (const auto& [fk, fv] : *cv.as_table())
        s.paper.design[std::string(ck.str())][std::string(fk.str())] =
            get_double(*cv.as_table(), std::string(fk.str()), w, 0, true);
    }
}

// ---- Cross-key checks: rules between keys, each naming the key a user changes.

// The bump size the identifier uses and whether the identification's constraint set allows
// it: the identifier's ident::scenario_bump_plan and ident::validate (BumpPlan) refuse the run
// otherwise. The same arithmetic, so check and run agree.
void check_bump_size(const Scenario& s) {
  const auto& id = s.identification;
  const auto& cs = s.constraint_set(id.constraint_set);
  auto pattern = [&](int test) {
    Eigen::VectorXd u = Eigen::VectorXd::Zero(s.plant.n);
    const auto& acts = id.actuators_per_test.empty()
                           ? id.actuators
                           : id.actuators_per_test[static_cast<std::size_t>(test)];
    for (const int a : acts) u(a) += 1.0;
    return u;
  };
  // ident::largest_allowed_alpha.
  double largest = bounds::kInf;
  const int rows = core::bending_row_count(s.plant.n, cs.periodic);
  for (int t = 0; t < id.tests; ++t) {
    const Eigen::VectorXd u = pattern(t);
    for (Eigen::Index i = 0; i < u.size(); ++i)
      if (u(i) > 0.0) largest = std::min(largest, cs.u_max > 0.0 ? cs.u_max / u(i) : 0.0);
    for (int r = 0; r < rows; ++r) {
      const double b = std::abs(core::bending_moment(u, r, cs.periodic));
      if (b > 0.0) largest = std::min(largest, cs.bend_limit / b);
    }
  }
  const std::string where = " of constraint set " + cs.name + " (identification.constraint_set)";
  if (id.alpha == 0) {
    require(largest >= bounds::kMinMagnitude, "identification.alpha",
            "0 asks for the largest bump" + where + ", which is " + fmt(largest) + ", below " +
                format_bound(bounds::kMinMagnitude) + "; widen the constraint set or give alpha");
    return;
  }
  require(id.alpha >= bounds::kMinMagnitude, "identification.alpha",
          "must be 0 (the largest allowed) or >= " + format_bound(bounds::kMinMagnitude) +
              ", got " + fmt(id.alpha));
  for (int t = 0; t < id.tests; ++t) {
    const core::ConstraintCheck c = core::check_constraints(id.alpha * pattern(t), cs);
    require(
        c.satisfied(), "identification.alpha",
        "a bump of " + fmt(id.alpha) + " in test " + std::to_string(t) + " breaks the " +
            (c.minmax_violations > 0
                 ? "min-max limits (u_min = " + fmt(cs.u_min) + ", u_max = " + fmt(cs.u_max) + ")"
                 : "bending limit (bend_limit = " + fmt(cs.bend_limit) + ")") +
            where + "; the largest allowed is " + fmt(largest) + " (0 picks it)");
  }
}

// A general plant's n^2 gains are identified only when the tests' inputs span R^n (the
// least-squares fit is rank deficient otherwise and the run fails).
void check_general_identifiable(const Scenario& s) {
  const auto& id = s.identification;
  if (s.plant.structure != core::StructureKind::general) return;
  const int n = s.plant.n;
  Eigen::MatrixXd patterns = Eigen::MatrixXd::Zero(n, id.tests);
  for (int t = 0; t < id.tests; ++t) {
    const auto& acts = id.actuators_per_test.empty()
                           ? id.actuators
                           : id.actuators_per_test[static_cast<std::size_t>(t)];
    for (const int a : acts) patterns(a, t) += 1.0;
  }
  const auto rank = Eigen::FullPivLU<Eigen::MatrixXd>(patterns).rank();
  require(rank == n,
          id.actuators_per_test.empty() ? "identification.actuators"
                                        : "identification.actuators_per_test",
          "the bump tests' inputs span only " + std::to_string(rank) +
              " of the n = " + std::to_string(n) + " directions, so they determine " +
              std::to_string(rank * n) + " of the " + std::to_string(n * n) +
              " gains of the general structure; step other actuators (identification.tests >= "
              "n, e.g. one actuator per test)");
}

void check_identification(Scenario& s) {
  if (s.identification.mode != "bump") return;
  // The gains' 95% intervals scale with the noise: without noise they are empty, every
  // sign looks certain, and an estimated variance is 0 / dof.
  require(s.plant.noise_variance > 0, "plant.noise_variance",
          "must be > 0 for bump identification (the 95% intervals scale with it), got " +
              fmt(s.plant.noise_variance));
  check_identification_size(s);
  check_bump_size(s);
  check_general_identifiable(s);
}

// Every controller an arm names is an instance of the run; one without a table is the
// built-in kind of that name with its defaults.
void add_implicit_controllers(Scenario& s) {
  for (const auto& arm : s.run.arms)
    for (const auto& name : s.arm_controllers(arm))
      if (!s.controllers.count(name)) {
        require(s.controllers.size() < limits::kMaxControllers, "controllers",
                "at most " + std::to_string(limits::kMaxControllers) + " instances");
        ControllerSpec spec;
        spec.name = name;
        spec.kind = name;
        spec.implicit = true;
        s.controllers[name] = std::move(spec);
      }
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& origin, FileAccess files) {
  if (text.size() > limits::kMaxTextBytes)
    throw ScenarioError(origin, "scenario text has " + std::to_string(text.size()) +
                                    " bytes, more than the limit of " +
                                    std::to_string(limits::kMaxTextBytes));
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << "TOML syntax error at line " << e.source().begin.line << ", column "
        << e.source().begin.column << ": " << e.description();
    throw ScenarioError(origin, msg.str());
  }
  Scenario s;
  s.source = text;
  s.origin = origin;
  check_top_level(root);
  parse_scenario_table(root, s, origin);
  parse_plant(root, s, origin, files);
  parse_constraint_sets(root, s);
  parse_disturbance(root, s);
  parse_identification(root, s);
  check_identification(s);
  parse_controllers(root, s, origin);
  parse_run(root, s);
  parse_arms(root, s);
  parse_paper(root, s);
  add_implicit_controllers(s);
  check_standbys(s);
  // The text components receive: self-contained, so no component ever opens a file a
  // message names (docs/DESIGN.md §7).
  if (!s.plant.matrix_file.empty()) s.source = with_inline_matrix(root, s.plant.matrix);
  return s;
}

std::vector<std::string> scenario_search_path() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("CDLAB_SCENARIO_DIR")) dirs.emplace_back(env);
  std::error_code ec;
  const auto exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    dirs.push_back((exe.parent_path() / "../share/cdlab/scenarios").lexically_normal().string());
  }
#ifdef CDLAB_SOURCE_SCENARIO_DIR
  dirs.emplace_back(CDLAB_SOURCE_SCENARIO_DIR);
#endif
  return dirs;
}

std::vector<std::string> shipped_scenarios() {
  std::set<std::string> names;
  for (const auto& d : scenario_search_path()) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.path().extension() == ".toml") names.insert(e.path().stem().string());
  }
  return {names.begin(), names.end()};
}

namespace {

// What a path that is not a regular file is, for the message ("a directory").
std::string file_kind(const fs::file_status& st) {
  switch (st.type()) {
    case fs::file_type::directory:
      return "a directory";
    case fs::file_type::fifo:
      return "a FIFO";
    case fs::file_type::character:
      return "a character device";
    case fs::file_type::block:
      return "a block device";
    case fs::file_type::socket:
      return "a socket";
    default:
      return "not a regular file";
  }
}

// The scenario's bytes, read only once the opened file is known to be a regular file below the
// limit: a device (/dev/zero) would grow memory for ever and a FIFO would block. The checks run
// on the opened descriptor (fstat), so a path swapped after the lookup cannot slip through, and
// O_NONBLOCK keeps the open itself from blocking on a FIFO.
std::string read_scenario_file(const fs::path& path) {
  const std::string p = path.string();
  const int fd = ::open(p.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) throw ScenarioError(p, std::string("cannot be opened: ") + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw ScenarioError(p, "cannot be read");
  if (!S_ISREG(st.st_mode))
    throw ScenarioError(p,
                        "is not a regular file (a directory, device or FIFO); a scenario is a "
                        "TOML file");
  if (static_cast<std::uintmax_t>(st.st_size) > limits::kMaxTextBytes)
    throw ScenarioError(p, "has " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                               std::to_string(limits::kMaxTextBytes));
  std::string text;
  text.reserve(static_cast<std::size_t>(st.st_size));
  char buf[65536];
  for (;;) {
    const ssize_t got = ::read(fd, buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw ScenarioError(p, "cannot be read");
    if (got == 0) break;
    // The file may grow after fstat: the bound holds for what is read.
    if (text.size() + static_cast<std::size_t>(got) > limits::kMaxTextBytes)
      throw ScenarioError(p, "grew beyond the limit of " + std::to_string(limits::kMaxTextBytes) +
                                 " bytes while being read");
    text.append(buf, static_cast<std::size_t>(got));
  }
  return text;
}

}  // namespace

Scenario load_scenario(const std::string& name_or_path) {
  fs::path path(name_or_path);
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  // A directory named like a shipped scenario (a run folder, say) is not a scenario file: a
  // bare name that is not a regular file is looked up among the shipped scenarios first.
  if (!fs::is_regular_file(st)) {
    bool found = false;
    if (name_or_path.find('/') == std::string::npos) {
      for (const auto& d : scenario_search_path()) {
        const fs::path candidate = fs::path(d) / (name_or_path + ".toml");
        if (fs::is_regular_file(candidate)) {
          path = candidate;
          found = true;
          break;
        }
      }
    }
    if (!found && fs::exists(st))
      throw ScenarioError(name_or_path, "is " + file_kind(st) +
                                            ", not a regular file; a scenario is a TOML file or "
                                            "the name of a shipped one");
    if (!found) {
      std::string known;
      for (const auto& s : shipped_scenarios()) known += (known.empty() ? "" : ", ") + s;
      throw ScenarioError(name_or_path, "no such scenario file or shipped scenario (shipped: " +
                                            (known.empty() ? std::string("none found") : known) +
                                            ")");
    }
  }
  const std::string text = read_scenario_file(path);
  return parse_scenario(text, path.string(), FileAccess::resolve);
}

}  // namespace cdlab::config
