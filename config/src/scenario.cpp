#include "cdlab/config/scenario.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "cdlab/core/pseudo_svd.hpp"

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
    if (required) throw ScenarioError(join(where, key), "missing table");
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

long long get_int(const toml::table& t, const std::string& key, const std::string& where,
                  long long fallback, bool required = false) {
  const auto* node = t.get(key);
  if (!node) {
    if (required) throw ScenarioError(join(where, key), "missing");
    return fallback;
  }
  if (!node->is_integer()) throw ScenarioError(join(where, key), "must be an integer");
  return node->as_integer()->get();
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

std::string fmt(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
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

Scenario parse_scenario(const std::string& text, const std::string& origin) {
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
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    static const std::set<std::string> top = {"scenario",    "plant",          "constraint_sets",
                                              "disturbance", "identification", "controllers",
                                              "run",         "arms",           "paper"};
    if (top.count(key)) continue;
    if (v.is_table())
      throw ScenarioError(key, "unknown table; a controller's settings go in [controllers." + key +
                                   "] (tables: scenario, plant, constraint_sets, disturbance, "
                                   "identification, controllers, run, arms, paper)");
    throw ScenarioError(key, "unknown key at the top level");
  }

  const auto& sc = *table_at(root, "scenario", "", true);
  only_keys(sc, "scenario", {"name", "description"});
  s.name = get_string(sc, "name", "scenario", "", true);
  require(!s.name.empty(), "scenario.name", "must not be empty");
  s.description = get_string(sc, "description", "scenario", "");

  // ---- plant
  const auto& pt = *table_at(root, "plant", "", true);
  only_keys(pt, "plant",
            {"n", "structure", "parameters", "matrix_file", "tau", "theta", "sample_time",
             "noise_variance"});
  auto& p = s.plant;
  const long long n = get_int(pt, "n", "plant", 0, true);
  require(n >= 2 && n <= 100000, "plant.n",
          "must be an integer in 2..100000, got " + std::to_string(n));
  p.n = static_cast<int>(n);
  const std::string kind = get_string(pt, "structure", "plant", "circulant");
  try {
    p.structure = core::structure_kind_from_string(kind);
  } catch (const std::exception&) {
    throw ScenarioError("plant.structure",
                        "must be circulant, toeplitz or general, got \"" + kind + "\"");
  }
  if (p.structure == core::StructureKind::general) {
    p.matrix_file = get_string(pt, "matrix_file", "plant", "", true);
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
  } else {
    p.parameters = get_vector(pt, "parameters", "plant", true);
    const int m = static_cast<int>(p.parameters.size());
    const int max_m = p.structure == core::StructureKind::circulant ? p.n / 2 + 1 : p.n;
    require(m >= 1 && m <= max_m, "plant.parameters",
            "needs 1.." + std::to_string(max_m) + " entries for n = " + std::to_string(p.n) +
                ", got " + std::to_string(m));
  }
  p.tau = get_double(pt, "tau", "plant", 1.0);
  require(p.tau > 0, "plant.tau", "must be > 0, got " + fmt(p.tau));
  p.theta = get_double(pt, "theta", "plant", 1.0);
  require(p.theta >= 0, "plant.theta", "must be >= 0, got " + fmt(p.theta));
  p.sample_time = get_double(pt, "sample_time", "plant", 0.1);
  require(p.sample_time > 0, "plant.sample_time", "must be > 0, got " + fmt(p.sample_time));
  p.noise_variance = get_double(pt, "noise_variance", "plant", 0.04);
  require(p.noise_variance >= 0, "plant.noise_variance",
          "must be >= 0, got " + fmt(p.noise_variance));

  // ---- constraint sets
  const bool periodic = p.structure == core::StructureKind::circulant;
  if (const auto* cst = table_at(root, "constraint_sets", "", false)) {
    for (const auto& [k, v] : *cst) {
      const std::string csname(k.str());
      const std::string where = "constraint_sets." + csname;
      if (!v.is_table()) throw ScenarioError(where, "must be a table");
      const auto& t = *v.as_table();
      only_keys(t, where, {"u_min", "u_max", "bend_limit", "periodic"});
      core::ConstraintSet c;
      c.name = csname;
      c.u_min = get_double(t, "u_min", where, 0, true);
      c.u_max = get_double(t, "u_max", where, 0, true);
      c.bend_limit = get_double(t, "bend_limit", where, 0, true);
      c.periodic = get_bool(t, "periodic", where, periodic);
      require(c.u_min < c.u_max, where,
              "u_min (" + fmt(c.u_min) + ") must be below u_max (" + fmt(c.u_max) + ")");
      require(c.u_min <= 0 && c.u_max >= 0, where, "the operating point u = 0 must be allowed");
      require(c.bend_limit > 0, where + ".bend_limit", "must be > 0, got " + fmt(c.bend_limit));
      s.constraint_sets[csname] = c;
    }
  }
  if (s.constraint_sets.empty()) {
    s.constraint_sets["CS-1"] = core::ConstraintSet::cs1(periodic);
    s.constraint_sets["CS-2"] = core::ConstraintSet::cs2(periodic);
  }

  // ---- disturbance
  if (const auto* dt = table_at(root, "disturbance", "", false)) {
    only_keys(*dt, "disturbance", {"kind", "rho", "sigma"});
    auto& d = s.disturbance;
    d.kind = get_string(*dt, "kind", "disturbance", periodic ? "periodic-ar1" : "flat-ar1");
    require(d.kind == "periodic-ar1" || d.kind == "flat-ar1" || d.kind == "none",
            "disturbance.kind", "must be periodic-ar1, flat-ar1 or none, got \"" + d.kind + "\"");
    d.rho = get_double(*dt, "rho", "disturbance", 0.8);
    require(d.rho > -1 && d.rho < 1, "disturbance.rho", "must be in (-1, 1), got " + fmt(d.rho));
    d.sigma = get_double(*dt, "sigma", "disturbance", 0.12);
    require(d.sigma >= 0, "disturbance.sigma", "must be >= 0, got " + fmt(d.sigma));
  }

  // ---- identification
  if (const auto* it = table_at(root, "identification", "", false)) {
    only_keys(*it, "identification",
              {"mode", "tests", "actuators", "alpha", "wait", "scans_per_test", "estimate_variance",
               "fit_dynamics", "constraint_set", "parameters", "gain_radius"});
    auto& id = s.identification;
    const std::string w = "identification";
    id.mode = get_string(*it, "mode", w, "bump");
    require(id.mode == "bump" || id.mode == "given", "identification.mode",
            "must be bump or given, got \"" + id.mode + "\"");
    id.tests = static_cast<int>(get_int(*it, "tests", w, 5));
    require(id.tests >= 1 && id.tests <= 1000, "identification.tests",
            "must be in 1..1000, got " + std::to_string(id.tests));
    const Eigen::VectorXd act = get_vector(*it, "actuators", w);
    for (Eigen::Index i = 0; i < act.size(); ++i) {
      const double a = act(i);
      require(a == std::floor(a) && a >= 0 && a < p.n,
              "identification.actuators[" + std::to_string(i) + "]",
              "must be an actuator index in 0.." + std::to_string(p.n - 1) + ", got " + fmt(a));
      id.actuators.push_back(static_cast<int>(a));
    }
    if (id.actuators.empty()) id.actuators.push_back(p.n / 2);
    id.alpha = get_double(*it, "alpha", w, 1.0);
    require(id.alpha >= 0, "identification.alpha",
            "must be >= 0 (0: largest allowed), got " + fmt(id.alpha));
    id.wait = get_double(*it, "wait", w, 0.0);
    require(id.wait >= 0, "identification.wait", "must be >= 0, got " + fmt(id.wait));
    if (id.wait > 0)
      require(id.wait > p.theta + 5 * p.tau, "identification.wait",
              "must exceed theta + 5 tau = " + fmt(p.theta + 5 * p.tau) +
                  " for steady state, got " + fmt(id.wait));
    id.scans_per_test = static_cast<int>(get_int(*it, "scans_per_test", w, 1));
    require(id.scans_per_test >= 1, "identification.scans_per_test", "must be >= 1");
    id.estimate_variance = get_bool(*it, "estimate_variance", w, false);
    id.fit_dynamics = get_bool(*it, "fit_dynamics", w, true);
    id.constraint_set = get_string(*it, "constraint_set", w, "CS-1");
    require(s.constraint_sets.count(id.constraint_set) > 0, "identification.constraint_set",
            "no constraint set named \"" + id.constraint_set + "\"");
    id.parameters = get_vector(*it, "parameters", w, id.mode == "given");
    id.gain_radius = get_vector(*it, "gain_radius", w, id.mode == "given");
    if (id.mode == "given") {
      require(p.structure == core::StructureKind::circulant, "identification.mode",
              "\"given\" needs a circulant plant");
      require(id.parameters.size() >= 1 && id.parameters.size() <= p.n / 2 + 1,
              "identification.parameters", "needs 1.." + std::to_string(p.n / 2 + 1) + " entries");
      const int distinct = core::distinct_gain_count(p.n);
      require(id.gain_radius.size() == distinct, "identification.gain_radius",
              "needs one radius per distinct gain (" + std::to_string(distinct) + "), got " +
                  std::to_string(id.gain_radius.size()));
      for (Eigen::Index i = 0; i < id.gain_radius.size(); ++i)
        require(id.gain_radius(i) >= 0, "identification.gain_radius[" + std::to_string(i) + "]",
                "must be >= 0");
    }
  } else if (s.identification.actuators.empty()) {
    s.identification.actuators.push_back(p.n / 2);
  }

  // ---- controllers: [controllers.NAME]; the keys kind, command, args and strength are the
  // run's, every other key is the controller's own setting (validated by the controller).
  if (const auto* ct = table_at(root, "controllers", "", false)) {
    for (const auto& [k, v] : *ct) {
      const std::string name(k.str());
      const std::string where = "controllers." + name;
      require_component_name(name, where);
      if (!v.is_table()) throw ScenarioError(where, "must be a table");
      ControllerSpec spec;
      spec.name = name;
      spec.kind = name;
      for (const auto& [kk, vv] : *v.as_table()) {
        const std::string key(kk.str());
        const std::string w = where + "." + key;
        if (key == "kind") {
          spec.kind = get_string(*v.as_table(), "kind", where, name);
          require_component_name(spec.kind, w);
        } else if (key == "command") {
          spec.command = get_string(*v.as_table(), "command", where, "");
          require(!spec.command.empty(), w, "must not be empty");
        } else if (key == "args") {
          const auto* arr = vv.as_array();
          if (!arr) throw ScenarioError(w, "must be an array of strings");
          for (std::size_t i = 0; i < arr->size(); ++i) {
            const auto* str = (*arr)[i].as_string();
            if (!str) throw ScenarioError(w + "[" + std::to_string(i) + "]", "must be a string");
            spec.args.emplace_back(str->get());
          }
        } else if (key == "strength") {
          const long long st = get_int(*v.as_table(), "strength", where, 10);
          require(st >= 1 && st <= 29, w,
                  "must be in 1..29 (the identifier writes with 30), got " + std::to_string(st));
          spec.strength = static_cast<int>(st);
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

  // ---- run
  if (const auto* rt = table_at(root, "run", "", false)) {
    only_keys(*rt, "run", {"duration", "settle_window", "closed_loop_noise", "seed"});
    s.run.duration = get_double(*rt, "duration", "run", 60.0);
    require(s.run.duration > 0, "run.duration", "must be > 0, got " + fmt(s.run.duration));
    s.run.settle_window = get_double(*rt, "settle_window", "run", 10.0);
    require(s.run.settle_window > 0 && s.run.settle_window <= s.run.duration, "run.settle_window",
            "must be in (0, run.duration], got " + fmt(s.run.settle_window));
    s.run.closed_loop_noise = get_bool(*rt, "closed_loop_noise", "run", false);
    const long long seed = get_int(*rt, "seed", "run", 1);
    require(seed >= 0, "run.seed", "must be >= 0");
    s.run.seed = static_cast<std::uint64_t>(seed);
  }
  if (const auto* an = root.get("arms")) {
    const auto* arr = an->as_array();
    if (!arr) throw ScenarioError("arms", "must be an array of tables ([[arms]])");
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string w = "arms[" + std::to_string(i) + "]";
      const auto* t = (*arr)[i].as_table();
      if (!t) throw ScenarioError(w, "must be a table");
      only_keys(*t, w, {"name", "controller", "constraint_set", "swaps"});
      ArmSpec a;
      a.controller = get_string(*t, "controller", w, "", true);
      require_component_name(a.controller, w + ".controller");
      a.constraint_set = get_string(*t, "constraint_set", w, "CS-1");
      require(s.constraint_sets.count(a.constraint_set) > 0, w + ".constraint_set",
              "no constraint set named \"" + a.constraint_set + "\"");
      a.name = get_string(*t, "name", w, a.controller + "-" + a.constraint_set);
      if (const auto* sn = t->get("swaps")) {
        const auto* sa = sn->as_array();
        if (!sa) throw ScenarioError(w + ".swaps", "must be an array of {at, to} tables");
        double last = 0;
        for (std::size_t j = 0; j < sa->size(); ++j) {
          const std::string ws = w + ".swaps[" + std::to_string(j) + "]";
          const auto* st = (*sa)[j].as_table();
          if (!st) throw ScenarioError(ws, "must be a table {at = ..., to = ...}");
          only_keys(*st, ws, {"at", "to"});
          SwapSpec sw;
          sw.at = get_double(*st, "at", ws, 0, true);
          sw.to = get_string(*st, "to", ws, "", true);
          require_component_name(sw.to, ws + ".to");
          require(sw.at > last && sw.at < s.run.duration, ws + ".at",
                  "must increase and lie inside (0, run.duration), got " + fmt(sw.at));
          last = sw.at;
          a.swaps.push_back(sw);
        }
      }
      for (const auto& other : s.run.arms)
        require(other.name != a.name, w + ".name", "duplicate arm name \"" + a.name + "\"");
      s.run.arms.push_back(a);
    }
  }
  require(!s.run.arms.empty(), "arms", "at least one [[arms]] table is needed");

  // ---- paper reference numbers (for reports only)
  if (const auto* pr = table_at(root, "paper", "", false)) {
    only_keys(*pr, "paper", {"sigma", "model_gains", "gain_radius", "design"});
    if (const auto* sg = table_at(*pr, "sigma", "paper", false))
      for (const auto& [k, v] : *sg) {
        auto x = v.value<double>();
        if (!x) throw ScenarioError("paper.sigma." + std::string(k.str()), "must be a number");
        s.paper.sigma[std::string(k.str())] = *x;
      }
    const Eigen::VectorXd g = get_vector(*pr, "model_gains", "paper");
    s.paper.model_gains.assign(g.data(), g.data() + g.size());
    const Eigen::VectorXd r = get_vector(*pr, "gain_radius", "paper");
    s.paper.gain_radius.assign(r.data(), r.data() + r.size());
    if (const auto* dg = table_at(*pr, "design", "paper", false))
      for (const auto& [ck, cv] : *dg) {
        const std::string w = "paper.design." + std::string(ck.str());
        if (!cv.is_table()) throw ScenarioError(w, "must be a table of fact = number");
        for (const auto& [fk, fv] : *cv.as_table()) {
          auto x = fv.value<double>();
          if (!x) throw ScenarioError(w + "." + std::string(fk.str()), "must be a number");
          s.paper.design[std::string(ck.str())][std::string(fk.str())] = *x;
        }
      }
  }
  // Every controller an arm names is an instance of the run; one without a table is the
  // built-in kind of that name with its defaults.
  for (const auto& arm : s.run.arms)
    for (const auto& name : s.arm_controllers(arm))
      if (!s.controllers.count(name)) {
        ControllerSpec spec;
        spec.name = name;
        spec.kind = name;
        s.controllers[name] = std::move(spec);
      }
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

Scenario load_scenario(const std::string& name_or_path) {
  fs::path path(name_or_path);
  // A directory named like a shipped scenario (a run folder, say) is not a scenario file.
  if (!fs::is_regular_file(path)) {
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
    if (!found) {
      std::string known;
      for (const auto& s : shipped_scenarios()) known += (known.empty() ? "" : ", ") + s;
      throw ScenarioError(name_or_path, "no such scenario file or shipped scenario (shipped: " +
                                            (known.empty() ? std::string("none found") : known) +
                                            ")");
    }
  }
  std::ifstream in(path);
  if (!in) throw ScenarioError(path.string(), "cannot be read");
  std::stringstream buf;
  buf << in.rdbuf();
  return parse_scenario(buf.str(), path.string());
}

}  // namespace cdlab::config
