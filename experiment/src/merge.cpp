#include "cdlab/experiment/merge.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/montecarlo.hpp"
#include "cdlab/experiment/sweep.hpp"

namespace cdlab::experiment {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ParsedShard {
  std::string name;  // the file, as given
  std::string kind, digest;
  StudyHeader header;
  std::string header_dump, settings_dump;
  json settings;
  int index = 0, count = 0, begin = 0, end = 0;
  std::vector<std::vector<SeedOutcome>> variants;
};

[[noreturn]] void fail(const std::string& name, const std::string& what) {
  throw std::invalid_argument(name + ": " + what);
}

const json& at(const json& j, const char* key, const std::string& name, const std::string& where) {
  const std::string w = where.empty() ? key : where + "." + key;
  if (!j.is_object()) fail(name, (where.empty() ? "the document" : where) + ": must be an object");
  const auto it = j.find(key);
  if (it == j.end()) fail(name, w + ": missing");
  return *it;
}

long long integer(const json& j, const char* key, long long lo, long long hi,
                  const std::string& name, const std::string& where) {
  const json& v = at(j, key, name, where);
  const std::string w = where.empty() ? key : where + "." + key;
  if (!v.is_number_integer()) fail(name, w + ": must be an integer");
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    fail(name, w + ": must be in " + std::to_string(lo) + ".." + std::to_string(hi));
  const long long x = v.get<long long>();
  if (x < lo || x > hi)
    fail(name, w + ": must be in " + std::to_string(lo) + ".." + std::to_string(hi));
  return x;
}

// Names end up in messages and in the merged document: the scenario parser's name rule.
std::string safe_name(const json& j, const char* key, const std::string& name,
                      const std::string& where) {
  const json& v = at(j, key, name, where);
  const std::string w = where.empty() ? key : where + "." + key;
  if (!v.is_string()) fail(name, w + ": must be a string");
  const auto& s = v.get_ref<const std::string&>();
  bool ok = !s.empty() && s.size() <= config::limits::kMaxNameLength &&
            std::isalnum(static_cast<unsigned char>(s[0]));
  for (const char c : s)
    ok = ok && c > 0 &&
         (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-');
  if (!ok) fail(name, w + ": must be a name of 1-64 characters A-Z, a-z, 0-9, '.', '_', '-'");
  return s;
}

std::vector<SeedOutcome> results(const json& arr, const ParsedShard& p, const std::string& where) {
  if (!arr.is_array()) fail(p.name, where + ": must be an array");
  const auto n = static_cast<std::size_t>(p.end - p.begin);
  if (arr.size() != n)
    fail(p.name, where + ": has " + std::to_string(arr.size()) + " results, shard " +
                     std::to_string(p.index) + "/" + std::to_string(p.count) + " of " +
                     std::to_string(p.header.runs) + " runs has " + std::to_string(n));
  std::vector<SeedOutcome> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::string w = where + "[" + std::to_string(i) + "]";
    try {
      out.push_back(outcome_from_json(arr[i], p.header.arms.size(), w));
    } catch (const std::invalid_argument& e) {
      fail(p.name, e.what());
    }
    const std::uint64_t expected =
        p.header.first_seed + static_cast<std::uint64_t>(p.begin) + static_cast<std::uint64_t>(i);
    if (out.back().seed != expected)
      fail(p.name, w + ".seed: must be " + std::to_string(expected) + " (seed " +
                       std::to_string(p.begin + static_cast<int>(i) + 1) + " of the study)");
  }
  return out;
}

ParsedShard parse(const json& doc, const std::string& name) {
  ParsedShard p;
  p.name = name;
  const json& format = at(doc, "format", name, "");
  if (!format.is_string() || format.get_ref<const std::string&>() != "cdlab-shard-1")
    fail(name, "format: not a cdlab shard file (expected \"cdlab-shard-1\")");
  const json& kind = at(doc, "kind", name, "");
  if (!kind.is_string() || (kind.get_ref<const std::string&>() != "montecarlo" &&
                            kind.get_ref<const std::string&>() != "sweep"))
    fail(name, "kind: must be \"montecarlo\" or \"sweep\"");
  p.kind = kind.get<std::string>();
  const json& digest = at(doc, "scenario_digest", name, "");
  if (!digest.is_string() || digest.get_ref<const std::string&>().size() != 24 ||
      digest.get_ref<const std::string&>().rfind("fnv1a64:", 0) != 0)
    fail(name, "scenario_digest: must be \"fnv1a64:\" and 16 hex digits");
  p.digest = digest.get<std::string>();

  const json& h = at(doc, "header", name, "");
  p.header.scenario = safe_name(h, "scenario", name, "header");
  const json& arms = at(h, "arms", name, "header");
  if (!arms.is_array() || arms.empty() || arms.size() > config::limits::kMaxArms)
    fail(name, "header.arms: must be an array of 1-" + std::to_string(config::limits::kMaxArms) +
                   " arms");
  for (std::size_t i = 0; i < arms.size(); ++i) {
    const std::string w = "header.arms[" + std::to_string(i) + "]";
    p.header.arms.push_back({safe_name(arms[i], "name", name, w),
                             safe_name(arms[i], "controller", name, w),
                             safe_name(arms[i], "constraint_set", name, w)});
  }
  p.header.runs = static_cast<int>(integer(h, "runs", 1, 1000000, name, "header"));
  const json& first = at(h, "first_seed", name, "header");
  if (!first.is_number_unsigned()) fail(name, "header.first_seed: must be an unsigned integer");
  p.header.first_seed = first.get<std::uint64_t>();
  if (p.header.first_seed > UINT64_MAX - static_cast<std::uint64_t>(p.header.runs - 1))
    fail(name, "header: first_seed + runs - 1 passes 2^64 - 1");
  p.header_dump = header_json(p.header).dump();

  const json& sh = at(doc, "shard", name, "");
  p.count = static_cast<int>(integer(sh, "count", 1, kMaxShards, name, "shard"));
  p.index = static_cast<int>(integer(sh, "index", 1, p.count, name, "shard"));
  if (p.count > p.header.runs) fail(name, "shard.count: more shards than header.runs");
  std::tie(p.begin, p.end) = shard_range(p.header.runs, Shard{p.index, p.count});

  if (p.kind == "montecarlo") {
    p.variants.push_back(results(at(doc, "results", name, ""), p, "results"));
    return p;
  }
  const json& st = at(doc, "settings", name, "");
  if (!st.is_array() || st.empty() || st.size() > sweep_limits::kMaxKeys)
    fail(name,
         "settings: must be an array of 1-" + std::to_string(sweep_limits::kMaxKeys) + " settings");
  std::size_t combos = 1;
  for (std::size_t k = 0; k < st.size(); ++k) {
    const std::string w = "settings[" + std::to_string(k) + "]";
    const json& key = at(st[k], "key", name, w);
    if (!key.is_string() || key.get_ref<const std::string&>().empty() ||
        key.get_ref<const std::string&>().size() > sweep_limits::kMaxKeyLength ||
        !std::all_of(key.get_ref<const std::string&>().begin(),
                     key.get_ref<const std::string&>().end(),
                     [](char c) { return c >= 0x20 && c < 0x7f; }))
      fail(name, w + ".key: must be a printable string of 1-" +
                     std::to_string(sweep_limits::kMaxKeyLength) + " characters");
    const json& values = at(st[k], "values", name, w);
    if (!values.is_array() || values.empty() || values.size() > sweep_limits::kMaxValues)
      fail(name, w + ".values: must be an array of 1-" + std::to_string(sweep_limits::kMaxValues) +
                     " numbers");
    for (std::size_t i = 0; i < values.size(); ++i)
      if (!values[i].is_number())
        fail(name, w + ".values[" + std::to_string(i) + "]: must be a number");
    if (st[k].size() != 2) fail(name, w + ": has keys other than key and values");
    combos *= values.size();
    if (combos > sweep_limits::kMaxCombinations)
      fail(name, "settings: more than " + std::to_string(sweep_limits::kMaxCombinations) +
                     " combinations");
  }
  p.settings = st;
  p.settings_dump = st.dump();
  const json& vars = at(doc, "variants", name, "");
  if (!vars.is_array() || vars.size() != combos)
    fail(name, "variants: must be an array of " + std::to_string(combos) +
                   " combinations (one per combination of the settings)");
  for (std::size_t c = 0; c < combos; ++c)
    p.variants.push_back(results(vars[c], p, "variants[" + std::to_string(c) + "]"));
  return p;
}

std::string range_text(const StudyHeader& h) {
  return "seeds " + std::to_string(h.first_seed) + ".." +
         std::to_string(h.first_seed + static_cast<std::uint64_t>(h.runs) - 1);
}

MergedStudy combine(std::vector<ParsedShard> shards) {
  if (shards.empty()) throw std::invalid_argument("cdlab merge: no shard files given");
  const ParsedShard& ref = shards.front();
  for (const auto& p : shards) {
    auto differs = [&](const std::string& what) {
      throw std::invalid_argument(p.name + " and " + ref.name +
                                  " are not shards of one study: " + what);
    };
    if (p.kind != ref.kind)
      differs(p.name + " is a " + p.kind + " shard, " + ref.name + " a " + ref.kind + " shard");
    if (p.header.scenario != ref.header.scenario)
      differs(p.name + " is of scenario " + p.header.scenario + ", " + ref.name + " of " +
              ref.header.scenario);
    if (p.digest != ref.digest)
      differs("they ran different texts of scenario " + ref.header.scenario +
              " (scenario_digest differs)");
    if (p.header.runs != ref.header.runs || p.header.first_seed != ref.header.first_seed)
      differs(p.name + " is of the study of " + range_text(p.header) + ", " + ref.name + " of " +
              range_text(ref.header));
    if (p.header_dump != ref.header_dump) differs("their arms differ");
    if (p.settings_dump != ref.settings_dump) differs("their --set settings differ");
    if (p.count != ref.count)
      differs(p.name + " is shard " + std::to_string(p.index) + "/" + std::to_string(p.count) +
              ", " + ref.name + " shard " + std::to_string(ref.index) + "/" +
              std::to_string(ref.count));
  }
  std::vector<const ParsedShard*> by_index(static_cast<std::size_t>(ref.count), nullptr);
  for (const auto& p : shards) {
    const ParsedShard*& slot = by_index[static_cast<std::size_t>(p.index - 1)];
    if (slot)
      throw std::invalid_argument(slot->name + " and " + p.name + " are both shard " +
                                  std::to_string(p.index) + "/" + std::to_string(p.count));
    slot = &p;
  }
  std::string missing;
  int n_missing = 0;
  for (std::size_t k = 0; k < by_index.size(); ++k)
    if (!by_index[k] && ++n_missing <= 20)
      missing += (missing.empty() ? "" : ", ") + std::to_string(k + 1);
  if (n_missing > 0)
    throw std::invalid_argument("cdlab merge: " + std::to_string(n_missing) + " of the " +
                                std::to_string(ref.count) + " shards missing: " + missing +
                                (n_missing > 20 ? ", ..." : ""));

  std::vector<std::vector<SeedOutcome>> all(ref.variants.size());
  for (auto& v : all) v.reserve(static_cast<std::size_t>(ref.header.runs));
  for (const ParsedShard* p : by_index)
    for (std::size_t v = 0; v < all.size(); ++v)
      for (const auto& o : p->variants[v]) all[v].push_back(o);
  MergedStudy m;
  m.kind = ref.kind;
  m.scenario = ref.header.scenario;
  try {
    m.document = ref.kind == "montecarlo" ? aggregate_montecarlo(ref.header, all.front())
                                          : aggregate_sweep(ref.header, ref.settings, all);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("cdlab merge: the shards disagree: ") + e.what());
  }
  return m;
}

struct TooDeep {};

}  // namespace

MergedStudy merge_shards(const std::vector<json>& docs, const std::vector<std::string>& names) {
  if (docs.size() != names.size()) throw std::invalid_argument("merge_shards: sizes differ");
  if (docs.size() > static_cast<std::size_t>(kMaxShards))
    throw std::invalid_argument("cdlab merge: more than " + std::to_string(kMaxShards) +
                                " shard files");
  std::vector<ParsedShard> shards;
  for (std::size_t i = 0; i < docs.size(); ++i) shards.push_back(parse(docs[i], names[i]));
  return combine(std::move(shards));
}

MergedStudy merge_shard_files(const std::vector<std::string>& paths) {
  if (paths.size() > static_cast<std::size_t>(kMaxShards))
    throw std::invalid_argument("cdlab merge: more than " + std::to_string(kMaxShards) +
                                " shard files");
  std::vector<ParsedShard> shards;
  for (const auto& path : paths) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) fail(path, "not a regular file");
    const auto size = fs::file_size(path, ec);
    if (ec) fail(path, "cannot be read");
    if (size > kMaxShardFileBytes)
      fail(path, "has " + std::to_string(size) + " bytes, more than the limit of " +
                     std::to_string(kMaxShardFileBytes) + " (use more shards)");
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "cannot be read");
    std::string text(static_cast<std::size_t>(size), '\0');
    in.read(text.data(), static_cast<std::streamsize>(size));
    text.resize(static_cast<std::size_t>(in.gcount()));
    json doc;
    try {
      // A shard file nests 5 levels; deeper input is refused before it is built.
      doc = json::parse(text, [](int depth, json::parse_event_t, json&) {
        if (depth > 16) throw TooDeep{};
        return true;
      });
    } catch (const json::parse_error& e) {
      // e.what() quotes the input: only the position is reported.
      fail(path, "not valid JSON (error at byte " + std::to_string(e.byte) + ")");
    } catch (const TooDeep&) {
      fail(path, "nests deeper than a shard file does");
    }
    text.clear();
    text.shrink_to_fit();
    shards.push_back(parse(doc, path));
  }
  return combine(std::move(shards));
}

}  // namespace cdlab::experiment
