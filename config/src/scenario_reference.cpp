#include "cdlab/config/scenario_reference.hpp"

#include <charconv>
#include <sstream>
#include <string_view>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/config/scenario_keys.hpp"

namespace cdlab::config {
namespace {

using nlohmann::json;

std::string type_name(KeyType t) {
  switch (t) {
    case KeyType::integer:
      return "integer";
    case KeyType::number:
      return "number";
    case KeyType::boolean:
      return "boolean";
    case KeyType::string:
      return "string";
    case KeyType::numbers:
      return "array of numbers";
    case KeyType::matrix:
      return "array of arrays of numbers";
    case KeyType::indices:
      return "array of actuator indices";
    case KeyType::index_lists:
      return "array of arrays of actuator indices";
    case KeyType::strings:
      return "array of strings";
  }
  return "?";
}

bool has_lo(const KeyDecl& k) { return k.has_lo(); }
bool has_hi(const KeyDecl& k) { return k.has_hi(); }

// A controller's setting states its default once, as default_number (what the struct uses);
// its text is derived from it unless the default is described ("from the model").
std::string setting_default_text(const KeyDecl& k) {
  if (!k.default_text.empty()) return std::string(k.default_text);
  if (k.numeric()) return format_bound(k.default_number);
  if (k.type == KeyType::boolean) return k.default_number != 0 ? "true" : "false";
  return {};
}

std::string bounds_text(const KeyDecl& k) {
  if (!k.choices.empty()) {
    std::string out;
    for (const auto c : k.choices) {
      if (!out.empty()) out += ", ";
      out += '`';
      out += c;
      out += '`';
    }
    return out;
  }
  if (!has_lo(k) && !has_hi(k)) return {};
  std::string out;
  if (k.type == KeyType::integer) {
    out = format_bound(k.lo);
    out += "..";
    out += k.hi >= 9.2e18 ? std::string("2^63 - 1") : format_bound(k.hi);
    return out;
  }
  const bool each = k.type != KeyType::number;
  if (has_lo(k) && has_hi(k)) {
    out = k.lo_open ? "(" : "[";
    out += format_bound(k.lo);
    out += ", ";
    out += format_bound(k.hi);
    out += k.hi_open ? ")" : "]";
  } else if (has_lo(k)) {
    out = k.lo_open ? "> " : ">= ";
    out += format_bound(k.lo);
  } else {
    out = k.hi_open ? "< " : "<= ";
    out += format_bound(k.hi);
  }
  if (!each) return out;
  std::string with = "each ";
  with += out;
  return with;
}

// A table cell: '|' would end the cell.
std::string cell(std::string_view text) {
  std::string out;
  for (const char c : text) {
    if (c == '|')
      out += "\\|";
    else
      out += c;
  }
  return out;
}

// "constraint_sets.<name>" -> "[constraint_sets.NAME]", "arms[]" -> "[[arms]]".
std::string table_heading(std::string_view path) {
  std::string p(path);
  for (std::size_t at; (at = p.find("<name>")) != std::string::npos;) p.replace(at, 6, "NAME");
  if (p == "arms[]") return "[[arms]]";
  if (p == "arms[].swaps[]") return "arms[].swaps = [{at, to}, ...]";
  std::string out = "[";
  out += p;
  out += ']';
  return out;
}

std::string key_text(const KeyDecl& k) {
  std::string p(k.leaf());
  return p == "<name>" ? "NAME" : p;
}

bool parses_as_number(std::string_view text, double& out) {
  const auto r = std::from_chars(text.data(), text.data() + text.size(), out);
  return r.ec == std::errc() && r.ptr == text.data() + text.size();
}

// ---- JSON Schema

json number_schema(const KeyDecl& k, const char* type) {
  json s = {{"type", type}};
  if (has_lo(k)) s[k.lo_open ? "exclusiveMinimum" : "minimum"] = k.lo;
  if (has_hi(k)) {
    if (k.type == KeyType::integer && k.hi >= 9.2e18)
      s["maximum"] = 9223372036854775807LL;
    else
      s[k.hi_open ? "exclusiveMaximum" : "maximum"] = k.hi;
  }
  return s;
}

json key_schema(const KeyDecl& k, std::string_view default_text) {
  json s;
  switch (k.type) {
    case KeyType::integer:
      s = number_schema(k, "integer");
      break;
    case KeyType::number:
      s = number_schema(k, "number");
      break;
    case KeyType::boolean:
      s = {{"type", "boolean"}};
      break;
    case KeyType::string:
      s = {{"type", "string"}};
      if (!k.choices.empty()) {
        json e = json::array();
        for (const auto c : k.choices) e.push_back(std::string(c));
        s["enum"] = e;
      }
      break;
    case KeyType::numbers:
      s = {{"type", "array"}, {"items", number_schema(k, "number")}};
      break;
    case KeyType::matrix:
      s = {{"type", "array"},
           {"items", {{"type", "array"}, {"items", number_schema(k, "number")}}}};
      break;
    case KeyType::indices:
      s = {{"type", "array"},
           {"uniqueItems", true},
           {"items", {{"type", "integer"}, {"minimum", 0}}}};
      break;
    case KeyType::index_lists:
      s = {{"type", "array"},
           {"items",
            {{"type", "array"},
             {"minItems", 1},
             {"uniqueItems", true},
             {"items", {{"type", "integer"}, {"minimum", 0}}}}}};
      break;
    case KeyType::strings:
      s = {{"type", "array"}, {"items", {{"type", "string"}}}};
      break;
  }
  std::string description(k.doc);
  if (!k.unit.empty()) {
    description += " Unit: ";
    description += k.unit;
    description += '.';
  }
  s["description"] = description;
  double d = 0;
  if (k.type == KeyType::string && !default_string(k).empty())
    s["default"] = std::string(default_string(k));
  else if (k.type == KeyType::boolean && (default_text == "true" || default_text == "false"))
    s["default"] = default_text == "true";
  else if (k.numeric() && parses_as_number(default_text, d))
    s["default"] = k.type == KeyType::integer ? json(static_cast<long long>(d)) : json(d);
  return s;
}
json key_schema(const KeyDecl& k) { return key_schema(k, k.default_text); }

// Names the parser accepts (scenario.cpp require_safe_name, require_component_name).
const char* kSafeName = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$";
const char* kComponentName = "^[a-z][a-z0-9_-]{0,31}$";

json& child(json& node, std::string_view segment) {
  if (segment == "<name>") {
    node["type"] = "object";
    return node["additionalProperties"];
  }
  if (segment.size() > 2 && segment.substr(segment.size() - 2) == "[]") {
    json& array = node["properties"][std::string(segment.substr(0, segment.size() - 2))];
    array["type"] = "array";
    return array["items"];
  }
  return node["properties"][std::string(segment)];
}

std::vector<std::string_view> split(std::string_view path) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    out.push_back(path.substr(start, dot == std::string_view::npos ? dot : dot - start));
    if (dot == std::string_view::npos) return out;
    start = dot + 1;
  }
}

// A kind's [controllers.NAME] table: the run's keys and its settings, nothing else.
json closed_table(const json& run_keys, const core::ControllerRegistry::Entry& kind) {
  json props = run_keys;
  for (const KeyDecl* k : kind.settings)
    props[std::string(k->leaf())] = key_schema(*k, setting_default_text(*k));
  return {{"properties", props}, {"additionalProperties", false}};
}

// The [controllers.NAME] tables of kinds that declare their settings: closed, the run's keys
// plus the kind's settings. The kind is `kind`, or the table's name without one
// (scenario.cpp), so a table named after a kind is typed by its name too.
void type_controller_tables(json& root, const core::ControllerRegistry& kinds) {
  json& controllers = root["properties"]["controllers"];
  json table = controllers["additionalProperties"];
  const json run_keys = table["properties"];
  json by_kind = json::array();
  for (const std::string& kind : kinds.kinds()) {
    const auto* entry = kinds.find(kind);
    if (entry->settings.empty()) continue;
    const json closed = closed_table(run_keys, *entry);
    by_kind.push_back(
        {{"if",
          {{"properties", {{"kind", {{"const", kind}}}}}, {"required", json::array({"kind"})}}},
         {"then", closed}});
    controllers["properties"][kind] = {
        {"allOf",
         {json{{"$ref", "#/definitions/controller"}},
          json{{"if", {{"not", {{"required", json::array({"kind"})}}}}}, {"then", closed}}}}};
  }
  if (!by_kind.empty()) table["allOf"] = by_kind;
  // Once, referred to by every table: the named kinds' and any other name's.
  root["definitions"]["controller"] = table;
  controllers["additionalProperties"] = {{"$ref", "#/definitions/controller"}};
}

}  // namespace

json scenario_json_schema(const core::ControllerRegistry& kinds) {
  json root = {{"$schema", "http://json-schema.org/draft-07/schema#"},
               {"$id", "https://cdlab.invalid/scenario.schema.json"},
               {"title", "cdlab scenario"},
               {"description",
                "A cdlab scenario (docs/SCENARIO.md). Generated from "
                "config/include/cdlab/config/scenario_keys.hpp by cdlab-scenario-doc --schema."},
               {"type", "object"},
               {"additionalProperties", false}};
  json required = json::array();
  for (const TableDecl& t : scenario_tables()) {
    const auto segments = split(t.path);
    json* node = &root;
    for (const auto seg : segments) node = &child(*node, seg);
    json& table = *node;
    table["type"] = "object";
    table["description"] = std::string(t.doc);
    table["additionalProperties"] = !t.closed;
    json keys_required = json::array();
    for (const KeyDecl* k : t.keys) {
      if (k->leaf() == "<name>") {
        table["additionalProperties"] = key_schema(*k);
        continue;
      }
      table["properties"][std::string(k->leaf())] = key_schema(*k);
      if (k->required) keys_required.push_back(std::string(k->leaf()));
    }
    if (!keys_required.empty()) table["required"] = keys_required;
    if (t.required && segments.size() == 1) {
      const std::string_view top = segments.front();
      required.push_back(std::string(top.substr(0, top.find('['))));
    }
  }
  root["required"] = required;
  root["properties"]["arms"]["minItems"] = 1;
  root["properties"]["arms"]["maxItems"] = limits::kMaxArms;
  root["properties"]["constraint_sets"]["propertyNames"] = {{"pattern", kSafeName}};
  root["properties"]["constraint_sets"]["maxProperties"] = limits::kMaxConstraintSets;
  root["properties"]["controllers"]["propertyNames"] = {{"pattern", kComponentName}};
  root["properties"]["controllers"]["maxProperties"] = limits::kMaxControllers;
  auto& arm = root["properties"]["arms"]["items"]["properties"];
  arm["swaps"]["maxItems"] = limits::kMaxSwapsPerArm;
  for (const char* k : {"controller", "standby"}) arm[k]["pattern"] = kComponentName;
  arm["swaps"]["items"]["properties"]["to"]["pattern"] = kComponentName;
  arm["name"]["pattern"] = kSafeName;
  root["properties"]["scenario"]["properties"]["name"]["pattern"] = kSafeName;
  type_controller_tables(root, kinds);
  return root;
}

json controller_table_schema(const core::ControllerRegistry::Entry& kind) {
  // The run's keys as the scenario's schema declares them.
  core::ControllerRegistry none;
  json table = scenario_json_schema(none)["definitions"]["controller"];
  table["$schema"] = "http://json-schema.org/draft-07/schema#";
  table["title"] = "cdlab [controllers.NAME] of kind " + kind.kind;
  if (kind.settings.empty()) return table;
  json closed = closed_table(table["properties"], kind);
  for (const char* k : {"$schema", "title", "description", "type"}) closed[k] = table[k];
  return closed;
}

std::string controller_settings_markdown(const core::ControllerRegistry::Entry& kind) {
  std::ostringstream o;
  o << "### kind `" << kind.kind << "`\n\n";
  if (!kind.description.empty()) o << kind.description << ".";
  if (kind.settings.empty()) {
    o << (kind.description.empty() ? "" : " ") << "Its settings are not declared.\n\n";
    return o.str();
  }
  if (!kind.description.empty()) o << "\n\n";
  o << "| key | type | default | bounds / choices | unit | description |\n"
       "|---|---|---|---|---|---|\n";
  for (const KeyDecl* k : kind.settings) {
    const std::string d = setting_default_text(*k);
    double x = 0;
    const bool literal =
        parses_as_number(d, x) || d == "true" || d == "false" || !default_string(*k).empty();
    std::string def = d;
    if (literal) {
      def = '`';
      def += d;
      def += '`';
    }
    o << "| `" << k->leaf() << "` | " << type_name(k->type) << " | " << cell(def) << " | "
      << cell(bounds_text(*k)) << " | " << cell(k->unit) << " | " << cell(k->doc) << " |\n";
  }
  o << "\n";
  return o.str();
}

std::string scenario_reference_markdown(const core::ControllerRegistry& kinds) {
  std::ostringstream o;
  o << "# Scenario reference\n\n"
       "<!-- Generated from config/include/cdlab/config/scenario_keys.hpp by\n"
       "     `cdlab-scenario-doc --markdown > docs/SCENARIO.md`; do not edit by hand (the test\n"
       "     config_scenario_reference fails when this file differs from the generated one). "
       "-->\n\n"
       "A scenario is one TOML file holding every number of an experiment (docs/DESIGN.md §7).\n"
       "Every key below is declared once, in `config/include/cdlab/config/scenario_keys.hpp`;\n"
       "the parser, `cdlab check`'s messages, `cdlab sweep --set`, the defaults, this page and\n"
       "the JSON Schema all come from that declaration. Unknown keys are refused (a misspelt\n"
       "key never falls back to a default); the other keys of `[controllers.NAME]` are its\n"
       "kind's settings (\"Controller settings\" below).\n\n"
       "Columns: *sweep* says whether `cdlab sweep --set KEY=...` may sweep the key\n"
       "(docs/STUDIES.md). A bound `[a, b]` includes its ends, `(a, b)` excludes them; "
       "\"each\" applies it to every element.\n\n"
       "## Bounds\n\n"
       "The bounds are the ones the run itself needs, stated up front so that `cdlab check`\n"
       "accepts nothing `cdlab run` refuses:\n\n"
       "- Magnitudes (parameters, matrix entries, noise variance, disturbance sigma, alpha,\n"
       "  gain radii) within "
    << format_bound(bounds::kMaxMagnitude)
    << ": the identified model and every design refuse values beyond 1e100\n"
       "  (`core::ProcessModel::kMaxMagnitude`); a gain sums up to n parameters and an\n"
       "  identified parameter adds the noise's standard deviation over the bump size.\n"
       "- Actuator limits within +-1e100 (the plant's limiter); a bend limit of at least "
    << format_bound(bounds::kMinMagnitude)
    << ",\n  and a bump (alpha, or the largest allowed when alpha = 0) of at least "
    << format_bound(bounds::kMinMagnitude)
    << " that the\n  identification's constraint set allows (the identifier's bump plan refuses "
       "the run otherwise).\n"
       "- Times in the scenario's unit: tau and sample_time in ["
    << format_bound(bounds::kMinTime) << ", " << format_bound(bounds::kMaxTime)
    << "], theta and wait at most\n  " << format_bound(bounds::kMaxTime)
    << " (nanoseconds to decades, whatever the unit); sample_time at most "
    << format_bound(bounds::kMaxSamplesPerLag)
    << " tau\n  (the plant's full-state CVODE integration, 1e5 steps per sample, fails from "
       "about 1e4:\n  measured at tau = 1e-5, Ts = 0.1) and tau at most "
    << format_bound(bounds::kMaxLagSamples)
    << " sample_time\n  (`core::ProcessModel::kMaxLagSamples`).\n"
       "- Sizes: `config::limits` (docs/DESIGN.md §7 \"Limits\").\n\n"
       "Rules between keys, checked after each key's own bounds and naming the key to change:\n"
       "`run.min_duration <= run.max_duration`, `run.settle_window <= run.min_duration`, every\n"
       "horizon at least one sample; `plant.parameters` has 1..n/2+1 (circulant) or 1..n\n"
       "(toeplitz) entries, a general plant takes exactly one of `plant.matrix` (n x n) and\n"
       "`plant.matrix_file`; `plant.noise_variance > 0` for bump identification;\n"
       "`disturbance.sigma > 0` unless `kind = \"none\"`; `identification.wait > theta + 5 tau`\n"
       "when given; the bump tests of a general plant must span R^n; arms, swaps and standbys\n"
       "name instances and constraint sets that exist; swaps land on samples inside\n"
       "min_duration.\n\n";
  for (const TableDecl& t : scenario_tables()) {
    o << "## `" << table_heading(t.path) << "`\n\n" << t.doc;
    if (t.required) o << " Required.";
    o << "\n\n| key | type | default | bounds / choices | unit | sweep | description |\n"
         "|---|---|---|---|---|---|---|\n";
    for (const KeyDecl* k : t.keys) {
      std::string def = k->required ? "required" : k->default_text.empty() ? "none" : "";
      if (def.empty()) {
        // A literal in code style; a described default ("the table's name") as text.
        double d = 0;
        const std::string_view t = k->default_text;
        const bool literal = parses_as_number(t, d) || t == "true" || t == "false" ||
                             !default_string(*k).empty() || t.front() == '[';
        if (literal) def += '`';
        def += t;
        if (literal) def += '`';
      }
      o << "| `" << key_text(*k) << "` | " << type_name(k->type) << " | " << cell(def) << " | "
        << cell(bounds_text(*k)) << " | " << cell(k->unit) << " | " << (k->sweepable ? "yes" : "no")
        << " | " << cell(k->doc) << " |\n";
    }
    o << "\n";
  }
  o << "## Controller settings\n\n"
       "Every other key of a `[controllers.NAME]` table is a setting of its kind, declared once\n"
       "beside the controller (`controller/<kind>/include/cdlab/<kind>/settings.hpp`, a\n"
       "`core::KeyDecl` each; an SDK controller declares its own the same way, docs/SDK.md):\n"
       "the controller reads it through the declaration, `cdlab check` refuses a bad value or an\n"
       "unknown key in its words, and the JSON Schema types the table by its `kind` (or by the\n"
       "table's name when it has no `kind`). Rules between settings (`mu_margin < mu_target`,\n"
       "`omega_max > omega_min`, `weight_cap >= initial_weight`) are the controller's\n"
       "validate()'s.\n\n";
  for (const std::string& kind : kinds.kinds())
    o << controller_settings_markdown(*kinds.find(kind));
  o << "## Editors\n\n"
       "`cdlab schema` prints the JSON Schema of this format (draft-07; the same schema is\n"
       "checked in as `docs/scenario.schema.json`, and `cdlab schema --markdown` prints this\n"
       "page). Save it once,\n\n"
       "```sh\n"
       "cdlab schema > cdlab.schema.json\n"
       "```\n\n"
       "and editors that read JSON Schema for TOML complete keys, show each key's documentation\n"
       "and flag bad values while you type:\n\n"
       "- [Taplo](https://taplo.tamasfe.dev) (CLI, and the *Even Better TOML* extension of VS\n"
       "  Code, which uses it): put a directive on the scenario's first line,\n\n"
       "  ```toml\n"
       "  #:schema ./cdlab.schema.json\n"
       "  ```\n\n"
       "  (a path relative to the file, or a `file://` / `https://` URL), or map every scenario\n"
       "  to the schema once in a `.taplo.toml` at the repository's root:\n\n"
       "  ```toml\n"
       "  [[rule]]\n"
       "  include = [\"scenarios/**/*.toml\"]\n"
       "  [rule.schema]\n"
       "  path = \"./cdlab.schema.json\"\n"
       "  ```\n\n"
       "  `taplo check scenarios/paper-5x5.toml` then validates from the command line.\n"
       "- The schema checks each key's type, bounds and choices and refuses unknown keys, a\n"
       "  shipped controller's settings included; rules between keys (above) are `cdlab\n"
       "  check`'s, which stays the complete check.\n";
  return o.str();
}

}  // namespace cdlab::config
