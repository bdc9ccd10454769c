#include "cdlab/experiment/sweep.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "cdlab/config/controllers.hpp"
#include "cdlab/config/scenario_keys.hpp"
#include "cdlab/controllers/builtin.hpp"

namespace cdlab::experiment {
namespace {

using nlohmann::json;

// Quoted only when printable and short, so an error message stays one readable line.
std::string shown(const std::string& text) {
  const bool printable = text.size() <= 300 && std::all_of(text.begin(), text.end(), [](char c) {
                           return c >= 0x20 && c < 0x7f;
                         });
  return printable ? "\"" + text + "\"" : "(unprintable)";
}

struct KeyPart {
  std::string name;
  std::vector<std::size_t> indices;
};

std::vector<KeyPart> parse_key(const std::string& key, const std::string& flag) {
  auto bad = [&](const std::string& why) {
    return std::invalid_argument(flag + ": key " + shown(key) + " " + why +
                                 " (a dotted TOML path: plant.noise_variance, "
                                 "controllers.qpf.alpha, arms[0].swaps[0].at, "
                                 "constraint_sets.\"CS.1\".u_max)");
  };
  if (key.empty() || key.size() > sweep_limits::kMaxKeyLength)
    throw bad("must have 1-" + std::to_string(sweep_limits::kMaxKeyLength) + " characters");
  std::vector<KeyPart> parts;
  std::size_t p = 0;
  while (true) {
    KeyPart part;
    if (p < key.size() && key[p] == '"') {
      const auto close = key.find('"', p + 1);
      if (close == std::string::npos || close == p + 1) throw bad("has an unterminated quote");
      part.name = key.substr(p + 1, close - p - 1);
      p = close + 1;
    } else {
      const std::size_t start = p;
      while (p < key.size() &&
             (std::isalnum(static_cast<unsigned char>(key[p])) || key[p] == '_' || key[p] == '-'))
        ++p;
      if (p == start) throw bad("has an empty or invalid part at character " + std::to_string(p));
      part.name = key.substr(start, p - start);
    }
    for (const char c : part.name)
      if (c < 0x20 || c == 0x7f) throw bad("has a control character");
    while (p < key.size() && key[p] == '[') {
      const auto close = key.find(']', p);
      std::size_t idx = 0;
      const auto r = std::from_chars(
          key.data() + p + 1, key.data() + (close == std::string::npos ? p + 1 : close), idx);
      if (close == std::string::npos || close == p + 1 || r.ptr != key.data() + close ||
          r.ec != std::errc() || idx > 1000000)
        throw bad("has a bad array index");
      part.indices.push_back(idx);
      p = close + 1;
    }
    parts.push_back(std::move(part));
    if (p == key.size()) break;
    if (key[p] != '.') throw bad("has an unexpected character at " + std::to_string(p));
    ++p;
  }
  return parts;
}

SweepValue parse_value(const std::string& text, const std::string& flag) {
  auto bad = [&](const std::string& why) {
    return std::invalid_argument(flag + ": value " + shown(text) + " " + why);
  };
  if (text.empty()) throw bad("is empty (values are separated by ',')");
  if (text.size() > sweep_limits::kMaxValueLength)
    throw bad("is longer than " + std::to_string(sweep_limits::kMaxValueLength) + " characters");
  SweepValue v;
  v.text = text;
  // A leading '+' is allowed (from_chars takes none); one sign at most.
  const std::size_t from = text[0] == '+' ? 1 : 0;
  const char* b = text.data() + from;
  const char* e = text.data() + text.size();
  if (b == e || *b == '+' || (from == 1 && *b == '-')) throw bad("is not a number");
  const char* digits_from = *b == '-' ? b + 1 : b;
  const bool integer_text =
      digits_from < e && std::all_of(digits_from, e, [](char c) { return c >= '0' && c <= '9'; });
  if (integer_text) {
    const auto r = std::from_chars(b, e, v.i);
    if (r.ec != std::errc() || r.ptr != e) throw bad("is outside the 64-bit integers");
    v.integer = true;
    return v;
  }
  const auto r = std::from_chars(b, e, v.d);
  if (r.ec != std::errc() || r.ptr != e) throw bad("is not a number");
  if (!std::isfinite(v.d)) throw bad("is not finite");
  return v;
}

std::string node_kind(const toml::node& n) {
  if (n.is_string()) return "a string";
  if (n.is_boolean()) return "true/false";
  if (n.is_array()) return "an array";
  if (n.is_table()) return "a table";
  return "not a number";
}

/// Writes `value` at `parts` in `root`. Missing tables on the way and a missing last key are
/// created (a default the scenario did not write); an array element must exist. Returns
/// whether the key was absent (so a refusal of it means: not a setting at all).
bool assign(toml::table& root, const std::vector<KeyPart>& parts, const SweepValue& value,
            const std::string& key, const std::string& flag) {
  auto fail = [&](const std::string& why) { return std::invalid_argument(flag + ": " + why); };
  toml::node* node = &root;
  std::string path;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const KeyPart& part = parts[k];
    const bool last = k + 1 == parts.size();
    toml::table* t = node->as_table();
    if (!t) throw fail(path + " is " + node_kind(*node) + ", it has no key " + shown(part.name));
    path += (path.empty() ? "" : ".") + part.name;
    toml::node* child = t->get(part.name);
    if (!child) {
      if (!part.indices.empty())
        throw fail(path +
                   " does not exist in the scenario (an array element must be written "
                   "in the scenario to be swept)");
      if (last) {
        if (value.integer)
          t->insert(part.name, value.i);
        else
          t->insert(part.name, value.d);
        return true;
      }
      t->insert(part.name, toml::table{});
      child = t->get(part.name);
    }
    for (const std::size_t idx : part.indices) {
      toml::array* a = child->as_array();
      if (!a) throw fail(path + " is " + node_kind(*child) + ", not an array");
      if (idx >= a->size())
        throw fail(path + " has " + std::to_string(a->size()) + " elements, no [" +
                   std::to_string(idx) + "]");
      // Appended piecewise: GCC 12 warns (-Wrestrict, falsely) on "[" + to_string(i) + "]".
      path += '[';
      path += std::to_string(idx);
      path += ']';
      child = a->get(idx);
    }
    node = child;
  }
  (void)key;
  if (auto* i = node->as_integer()) {
    if (!value.integer)
      throw fail(path + " is an integer setting, " + shown(value.text) + " is not an integer");
    *i = value.i;
    return false;
  }
  if (auto* d = node->as_floating_point()) {
    *d = value.number();
    return false;
  }
  throw fail(path + " is " + node_kind(*node) +
             " in the scenario, not a number: --set takes "
             "numeric settings only");
}

// A scenario without [constraint_sets] uses CS-1 and CS-2 by default; a sweep of a limit
// writes the defaults out first, so "constraint_sets.CS-1.u_max" is a key of its defaults.
void write_default_constraint_sets(toml::table& root, const config::Scenario& base) {
  if (root.contains("constraint_sets")) return;
  toml::table sets;
  for (const auto& [name, cs] : base.constraint_sets)
    sets.insert(name, toml::table{{"u_min", cs.u_min},
                                  {"u_max", cs.u_max},
                                  {"bend_limit", cs.bend_limit},
                                  {"periodic", cs.periodic}});
  root.insert("constraint_sets", std::move(sets));
}

// Whether --set may sweep the key is the key's declaration's (config/scenario_keys.hpp): only
// numeric keys declared sweepable. A controller's own setting (controllers.NAME.KEY with a key
// the run does not declare) is the controller's to validate, numeric or not.
void refuse_unsweepable(const std::vector<KeyPart>& parts, const std::string& key,
                        const std::string& flag, const std::string& with_values) {
  std::vector<std::string> segments;
  for (const KeyPart& p : parts) segments.push_back(p.indices.empty() ? p.name : p.name + "[]");
  const config::KeyDecl* decl = config::find_key(segments);
  if (decl == nullptr) {
    if (parts.front().name == "controllers" && parts.size() == 3 && parts[2].indices.empty())
      return;
    throw std::invalid_argument(with_values + ": " + key +
                                " is not a setting of the scenario or its defaults (no such key "
                                "in docs/SCENARIO.md)");
  }
  if (decl->sweepable) return;
  if (!decl->sweep_note.empty())
    throw std::invalid_argument(flag + ": " + std::string(decl->sweep_note));
  static const std::map<config::KeyType, std::string> kinds = {
      {config::KeyType::boolean, "true/false"}, {config::KeyType::string, "a string"},
      {config::KeyType::numbers, "an array"},   {config::KeyType::matrix, "an array"},
      {config::KeyType::indices, "an array"},   {config::KeyType::index_lists, "an array"},
      {config::KeyType::strings, "an array"},   {config::KeyType::number, "a number"},
      {config::KeyType::integer, "an integer"}};
  throw std::invalid_argument(with_values + ": " + key + " is " + kinds.at(decl->type) +
                              " in the scenario, not a number: --set takes numeric settings only");
}

bool key_covers(const std::string& key, const std::string& error_key) {
  return !error_key.empty() &&
         (error_key == key ||
          (key.size() > error_key.size() && key.compare(0, error_key.size(), error_key) == 0 &&
           (key[error_key.size()] == '.' || key[error_key.size()] == '[')));
}

}  // namespace

json SweepValue::json() const { return integer ? nlohmann::json(i) : nlohmann::json(d); }

SweepSetting parse_set(const std::string& arg) {
  const std::string flag = "--set " + (arg.size() <= 300 ? arg : arg.substr(0, 300) + "...");
  const auto eq = arg.find('=');
  if (eq == std::string::npos)
    throw std::invalid_argument(flag + ": must be KEY=V1,V2,... (no '=')");
  SweepSetting s;
  s.key = arg.substr(0, eq);
  (void)parse_key(s.key, flag);
  const std::string list = arg.substr(eq + 1);
  std::size_t start = 0;
  while (true) {
    const auto comma = std::min(list.find(',', start), list.size());
    if (s.values.size() == sweep_limits::kMaxValues)
      throw std::invalid_argument(flag + ": more than " + std::to_string(sweep_limits::kMaxValues) +
                                  " values");
    s.values.push_back(parse_value(list.substr(start, comma - start), flag));
    if (comma == list.size()) break;
    start = comma + 1;
  }
  for (std::size_t a = 0; a < s.values.size(); ++a)
    for (std::size_t b = 0; b < a; ++b)
      if (s.values[a].number() == s.values[b].number())
        throw std::invalid_argument(flag + ": value " + s.values[a].text + " appears twice");
  return s;
}

Sweep::Sweep(const config::Scenario& base, std::vector<SweepSetting> sets)
    : base_(base), sets_(std::move(sets)) {
  if (sets_.empty()) throw std::invalid_argument("--set: at least one is needed");
  if (sets_.size() > sweep_limits::kMaxKeys)
    throw std::invalid_argument("--set: at most " + std::to_string(sweep_limits::kMaxKeys) +
                                " keys, got " + std::to_string(sets_.size()));
  for (std::size_t a = 0; a < sets_.size(); ++a) {
    const std::string flag = "--set " + sets_[a].key;
    if (sets_[a].values.empty()) throw std::invalid_argument(flag + ": no values");
    for (std::size_t b = 0; b < a; ++b)
      if (sets_[a].key == sets_[b].key)
        throw std::invalid_argument(flag + ": the key is given twice (one --set per key)");
    combinations_ *= sets_[a].values.size();
    if (combinations_ > sweep_limits::kMaxCombinations)
      throw std::invalid_argument("--set: more than " +
                                  std::to_string(sweep_limits::kMaxCombinations) +
                                  " combinations of values");
    const auto parts = parse_key(sets_[a].key, flag);
    const std::string& top = parts.front().name;
    if (top == "controllers" && parts.size() >= 2 && parts[1].indices.empty() &&
        !base_.controllers.count(parts[1].name)) {
      std::string known;
      for (const auto& [n, spec] : base_.controllers) known += (known.empty() ? "" : ", ") + n;
      throw std::invalid_argument(flag + ": no controller instance " + shown(parts[1].name) +
                                  " in scenario " + base_.name + " (instances: " + known + ")");
    }
    std::string with_values = "--set " + sets_[a].key;
    with_values += '=';
    for (std::size_t v = 0; v < sets_[a].values.size(); ++v) {
      if (v > 0) with_values += ',';
      with_values += sets_[a].values[v].text;
    }
    refuse_unsweepable(parts, sets_[a].key, flag, with_values);
  }
  base_toml_ = base_.source;
  // Every combination is built and validated now: a bad value fails before a seed runs.
  for (std::size_t c = 0; c < combinations_; ++c) (void)variant(c);
}

std::vector<std::size_t> Sweep::combination(std::size_t c) const {
  std::vector<std::size_t> idx(sets_.size());
  for (std::size_t k = sets_.size(); k-- > 0;) {
    idx[k] = c % sets_[k].values.size();
    c /= sets_[k].values.size();
  }
  return idx;
}

std::string Sweep::label(std::size_t c) const {
  const auto idx = combination(c);
  std::string out;
  for (std::size_t k = 0; k < sets_.size(); ++k)
    out += (k ? ", " : "") + sets_[k].key + "=" + sets_[k].values[idx[k]].text;
  return out;
}

config::Scenario Sweep::variant(std::size_t c) const {
  const auto idx = combination(c);
  toml::table root;
  try {
    root = toml::parse(base_toml_, base_.origin);
  } catch (const toml::parse_error&) {
    throw std::invalid_argument("scenario " + base_.name + ": its text does not parse again");
  }
  std::vector<bool> absent(sets_.size());
  for (std::size_t k = 0; k < sets_.size(); ++k) {
    const std::string flag = "--set " + sets_[k].key + "=" + sets_[k].values[idx[k]].text;
    const auto parts = parse_key(sets_[k].key, flag);
    if (parts.front().name == "constraint_sets") write_default_constraint_sets(root, base_);
    absent[k] = assign(root, parts, sets_[k].values[idx[k]], sets_[k].key, flag);
  }
  std::ostringstream text;
  text << toml::toml_formatter{root};
  const std::string origin = base_.origin + " with " + label(c);
  try {
    config::Scenario s = config::parse_scenario(text.str(), origin, config::FileAccess::none);
    config::validate_controllers(controllers::builtin_controllers(), s);
    return s;
  } catch (const config::ScenarioError& e) {
    // Name the --set the refusal is about when its key is the one refused.
    for (std::size_t k = 0; k < sets_.size(); ++k)
      if (key_covers(sets_[k].key, e.key())) {
        const std::string flag = "--set " + sets_[k].key + "=" + sets_[k].values[idx[k]].text;
        if (absent[k] &&
            (e.key() != sets_[k].key || std::string(e.what()).find("unknown") != std::string::npos))
          throw std::invalid_argument(flag + ": " + sets_[k].key +
                                      " is not a setting of the scenario or its defaults (" +
                                      e.what() + ")");
        throw std::invalid_argument(flag + ": " + e.what());
      }
    throw std::invalid_argument("with " + label(c) + ": " + e.what());
  }
}

json Sweep::settings_json() const {
  json out = json::array();
  for (const auto& s : sets_) {
    json values = json::array();
    for (const auto& v : s.values) values.push_back(v.json());
    out.push_back({{"key", s.key}, {"values", values}});
  }
  return out;
}

std::size_t settings_combinations(const json& settings) {
  std::size_t n = 1;
  for (const auto& s : settings) n *= s.at("values").size();
  return n;
}

json aggregate_sweep(const StudyHeader& header, const json& settings,
                     const std::vector<std::vector<SeedOutcome>>& outcomes) {
  const std::size_t combos = settings_combinations(settings);
  if (outcomes.size() != combos)
    throw std::invalid_argument("aggregate_sweep: " + std::to_string(outcomes.size()) +
                                " combinations of outcomes for " + std::to_string(combos));
  json j;
  j["scenario"] = header.scenario;
  j["runs"] = header.runs;
  j["first_seed"] = header.first_seed;
  j["seeds"] = std::to_string(header.first_seed) + ".." +
               std::to_string(header.first_seed + static_cast<std::uint64_t>(header.runs) - 1);
  j["settings"] = settings;
  json points = json::array();
  for (std::size_t c = 0; c < combos; ++c) {
    json mc = aggregate_montecarlo(header, outcomes[c]);
    json values = json::object();
    std::size_t rest = c;
    for (std::size_t k = settings.size(); k-- > 0;) {
      const auto& vals = settings[k].at("values");
      values[settings[k].at("key").get<std::string>()] = vals[rest % vals.size()];
      rest /= vals.size();
    }
    points.push_back(
        {{"values", values}, {"gains", mc["gains"]}, {"arms", mc["arms"]}, {"beats", mc["beats"]}});
  }
  j["points"] = points;
  return j;
}

namespace {

std::vector<std::vector<SeedOutcome>> run_sweep_range(const Sweep& sw, const MonteCarloOptions& o,
                                                      int begin, int end) {
  o.validate();
  if (static_cast<long long>(sw.combinations()) * o.runs > sweep_limits::kMaxSeedRuns)
    throw std::invalid_argument("--runs " + std::to_string(o.runs) + " x " +
                                std::to_string(sw.combinations()) + " combinations is more than " +
                                std::to_string(sweep_limits::kMaxSeedRuns) + " seed runs");
  return run_seed_batch(
      sw.combinations(), [&](std::size_t c) { return sw.variant(c); },
      [&](std::size_t c) { return sw.label(c); }, o.first_seed, begin, end, o.jobs,
      o.progress ? sw.base().name + " sweep" : std::string());
}

}  // namespace

json run_sweep(const Sweep& sw, const MonteCarloOptions& o) {
  if (o.shard.sharded()) throw std::invalid_argument("run_sweep: a shard run writes a shard file");
  return aggregate_sweep(study_header(sw.base(), o.runs, o.first_seed), sw.settings_json(),
                         run_sweep_range(sw, o, 0, o.runs));
}

json run_sweep_shard(const Sweep& sw, const MonteCarloOptions& o) {
  o.validate();
  const auto [begin, end] = shard_range(o.runs, o.shard);
  const auto out = run_sweep_range(sw, o, begin, end);
  json variants = json::array();
  for (const auto& v : out) {
    json results = json::array();
    for (const auto& r : v) results.push_back(outcome_json(r));
    variants.push_back(results);
  }
  return {{"format", "cdlab-shard-1"},
          {"kind", "sweep"},
          {"scenario_digest", scenario_digest(sw.base().source)},
          {"header", header_json(study_header(sw.base(), o.runs, o.first_seed))},
          {"settings", sw.settings_json()},
          {"shard", {{"index", o.shard.index}, {"count", o.shard.count}}},
          {"variants", variants}};
}

}  // namespace cdlab::experiment
