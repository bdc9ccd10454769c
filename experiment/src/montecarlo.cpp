#include "cdlab/experiment/montecarlo.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "cdlab/experiment/in_process.hpp"

namespace cdlab::experiment {
namespace {

using nlohmann::json;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  // Linear interpolation between order statistics (type 7, as numpy's default).
  const double h = (static_cast<double>(v.size()) - 1) * q;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::string seed_range(std::uint64_t first, int runs) {
  return std::to_string(first) + ".." +
         std::to_string(first + static_cast<std::uint64_t>(runs) - 1);
}

// JSON has no NaN or infinity (nlohmann writes null): a shard keeps them as strings so a
// diverged arm merges to the bytes of the unsharded run.
json number_json(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return x;
}

double number_from(const json& j, const std::string& where) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    const auto& s = j.get_ref<const std::string&>();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
  }
  throw std::invalid_argument(where + ": must be a number (or \"nan\", \"inf\", \"-inf\")");
}

json vector_json(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(number_json(v(i)));
  return a;
}

Eigen::VectorXd vector_from(const json& j, const std::string& where) {
  if (!j.is_array()) throw std::invalid_argument(where + ": must be an array of numbers");
  if (j.size() > static_cast<std::size_t>(config::limits::kMaxLanes))
    throw std::invalid_argument(where + ": has " + std::to_string(j.size()) +
                                " entries, more than the limit of " +
                                std::to_string(config::limits::kMaxLanes));
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i)
    v(static_cast<Eigen::Index>(i)) = number_from(j[i], where + "[" + std::to_string(i) + "]");
  return v;
}

const json& field(const json& j, const char* key, const std::string& where) {
  if (!j.is_object()) throw std::invalid_argument(where + ": must be an object");
  const auto it = j.find(key);
  if (it == j.end()) throw std::invalid_argument(where + "." + key + ": missing");
  return *it;
}

}  // namespace

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  Shard sh;
  auto number = [&](std::size_t from, std::size_t to, int& out) {
    const char* b = text.data() + from;
    const char* e = text.data() + to;
    const auto r = std::from_chars(b, e, out);
    return from < to && r.ec == std::errc() && r.ptr == e;
  };
  const bool ok = text.size() <= 32 && slash != std::string::npos && number(0, slash, sh.index) &&
                  number(slash + 1, text.size(), sh.count);
  if (!ok || sh.count < 1 || sh.count > kMaxShards || sh.index < 1 || sh.index > sh.count) {
    const bool printable = text.size() <= 32 && std::all_of(text.begin(), text.end(), [](char c) {
                             return c >= 0x20 && c < 0x7f;
                           });
    throw std::invalid_argument(
        "--shard: must be K/N with 1 <= K <= N <= " + std::to_string(kMaxShards) +
        (printable ? ", got \"" + text + "\"" : std::string()));
  }
  return sh;
}

std::pair<int, int> shard_range(int runs, const Shard& shard) {
  if (shard.count > runs)
    throw std::invalid_argument("--shard " + std::to_string(shard.index) + "/" +
                                std::to_string(shard.count) + ": more shards than the " +
                                std::to_string(runs) + " runs (a shard would have no seed)");
  const auto r = static_cast<long long>(runs);
  return {static_cast<int>((shard.index - 1) * r / shard.count),
          static_cast<int>(shard.index * r / shard.count)};
}

void MonteCarloOptions::validate() const {
  if (runs < 1) throw std::invalid_argument("--runs must be >= 1, got " + std::to_string(runs));
  if (jobs < 1) throw std::invalid_argument("--jobs must be >= 1, got " + std::to_string(jobs));
  if (first_seed > UINT64_MAX - static_cast<std::uint64_t>(runs - 1))
    throw std::invalid_argument("--first-seed " + std::to_string(first_seed) + " + --runs " +
                                std::to_string(runs) + " passes 2^64 - 1");
  (void)shard_range(runs, shard);
}

StudyHeader study_header(const config::Scenario& s, int runs, std::uint64_t first_seed) {
  StudyHeader h;
  h.scenario = s.name;
  for (const auto& a : s.run.arms) h.arms.push_back({a.name, a.controller, a.constraint_set});
  h.runs = runs;
  h.first_seed = first_seed;
  return h;
}

std::vector<std::vector<SeedOutcome>> run_seed_batch(
    std::size_t variants, const std::function<config::Scenario(std::size_t)>& variant,
    const std::function<std::string(std::size_t)>& variant_label, std::uint64_t first_seed,
    int begin, int end, int jobs, const std::string& label) {
  const auto per = static_cast<std::size_t>(end - begin);
  const std::size_t total = variants * per;
  std::vector<std::vector<SeedOutcome>> out(variants, std::vector<SeedOutcome>(per));
  std::vector<std::string> errors(total);
  std::vector<char> failed(total, 0);
  // Variant-major tasks: a variant's scenario is built by the first task that needs it and
  // dropped after its last, so about `jobs` variants are alive at once.
  struct Slot {
    std::once_flag once;  // built outside the shared lock: parsing a big scenario blocks no one
    std::shared_ptr<const config::Scenario> scenario;
    std::string error;
    std::size_t left = 0;
  };
  std::vector<Slot> slots(variants);
  for (auto& sl : slots) sl.left = per;
  std::mutex slots_mutex, print;
  std::atomic<std::size_t> next{0}, finished{0};
  auto worker = [&] {
    for (std::size_t t = next++; t < total; t = next++) {
      const std::size_t v = t / per, i = t % per;
      Slot& sl = slots[v];
      std::call_once(sl.once, [&] {
        try {
          auto built = std::make_shared<const config::Scenario>(variant(v));
          std::lock_guard<std::mutex> lock(slots_mutex);
          sl.scenario = std::move(built);
        } catch (const std::exception& e) {
          sl.error = e.what();
        }
      });
      std::shared_ptr<const config::Scenario> sc;
      std::string build_error;
      {
        std::lock_guard<std::mutex> lock(slots_mutex);
        sc = sl.scenario;
        build_error = sl.error;
      }
      const std::uint64_t seed = first_seed + static_cast<std::uint64_t>(begin) + i;
      if (!sc) {
        failed[t] = 1;
        errors[t] = build_error;
      } else {
        try {
          const auto res = run_in_process(*sc, seed, false);
          SeedOutcome& r = out[v][i];
          r.seed = seed;
          r.gains = res.model.gains;
          r.gain_radius = res.model.gain_radius;
          r.true_gains = res.true_gains;
          for (const auto& a : res.arms)
            r.arms.push_back({a.sigma_final, a.two_sigma_final, a.settled});
        } catch (const std::exception& e) {
          failed[t] = 1;
          errors[t] = e.what();
        }
      }
      {
        std::lock_guard<std::mutex> lock(slots_mutex);
        if (--slots[v].left == 0) slots[v].scenario.reset();
      }
      const std::size_t done = ++finished;
      if (!label.empty()) {
        std::lock_guard<std::mutex> lock(print);
        const std::size_t width = 40;
        const std::size_t filled = done * width / total;
        std::fprintf(stderr, "\r%s [%s%s] %zu/%zu", label.c_str(), std::string(filled, '#').c_str(),
                     std::string(width - filled, '.').c_str(), done, total);
        if (done == total) std::fprintf(stderr, "\n");
      }
    }
  };
  std::vector<std::thread> pool;
  const auto threads = std::min<std::size_t>(static_cast<std::size_t>(jobs), total);
  for (std::size_t j = 0; j < threads; ++j) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  for (std::size_t t = 0; t < total; ++t)
    if (failed[t]) {
      const std::string v = variant_label ? variant_label(t / per) : std::string();
      throw std::runtime_error(
          (v.empty() ? "" : v + ", ") + "seed " +
          std::to_string(first_seed + static_cast<std::uint64_t>(begin) + t % per) + ": " +
          errors[t]);
    }
  return out;
}

json aggregate_montecarlo(const StudyHeader& h, const std::vector<SeedOutcome>& out) {
  if (out.empty() || out.size() != static_cast<std::size_t>(h.runs))
    throw std::invalid_argument("aggregate_montecarlo: " + std::to_string(out.size()) +
                                " outcomes for " + std::to_string(h.runs) + " runs");
  const double runs = static_cast<double>(h.runs);
  json j;
  j["scenario"] = h.scenario;
  j["runs"] = h.runs;
  j["first_seed"] = h.first_seed;
  j["seeds"] = seed_range(h.first_seed, h.runs);
  const Eigen::Index g = out.front().gains.size();
  for (const auto& r : out)
    if (r.gains.size() != g || r.gain_radius.size() != g || r.true_gains.size() != g ||
        r.arms.size() != h.arms.size())
      throw std::invalid_argument("aggregate_montecarlo: seed " + std::to_string(r.seed) +
                                  " has other sizes than seed " + std::to_string(out.front().seed));
  json gains = json::array();
  for (Eigen::Index i = 0; i < g; ++i) {
    int sign_ok = 0, covered = 0, confident = 0;
    for (const auto& r : out) {
      sign_ok += r.gains(i) * r.true_gains(i) > 0;
      covered += std::abs(r.gains(i) - r.true_gains(i)) <= r.gain_radius(i);
      confident += std::abs(r.gains(i)) > r.gain_radius(i);
    }
    gains.push_back({{"true_gain", out.front().true_gains(i)},
                     {"sign_correct_probability", sign_ok / runs},
                     {"ci_coverage", covered / runs},
                     {"confident_share", confident / runs}});
  }
  j["gains"] = gains;
  json arms = json::array();
  for (std::size_t a = 0; a < h.arms.size(); ++a) {
    std::vector<double> sigma, two_sigma;
    int settled = 0;
    for (const auto& r : out) {
      sigma.push_back(r.arms[a].sigma_final);
      two_sigma.push_back(r.arms[a].two_sigma_final);
      settled += r.arms[a].settled;
    }
    arms.push_back({{"name", h.arms[a].name},
                    {"controller", h.arms[a].controller},
                    {"constraint_set", h.arms[a].constraint_set},
                    {"sigma_final_median", quantile(sigma, 0.5)},
                    {"sigma_final_q25", quantile(sigma, 0.25)},
                    {"sigma_final_q75", quantile(sigma, 0.75)},
                    {"two_sigma_final_median", quantile(two_sigma, 0.5)},
                    {"two_sigma_final_q25", quantile(two_sigma, 0.25)},
                    {"two_sigma_final_q75", quantile(two_sigma, 0.75)},
                    {"settled_share", settled / runs}});
  }
  j["arms"] = arms;
  // beats[A][B]: the share of seeds in which arm A ends with a smaller sigma_final than arm B
  // (the paper's comparisons are beats["svd"]["qpf-cs1"] and beats["qpf-cs1"]["qpf-cs2"]).
  json beats = json::object();
  for (std::size_t a = 0; a < h.arms.size(); ++a)
    for (std::size_t b = 0; b < h.arms.size(); ++b) {
      if (a == b) continue;
      int n = 0;
      for (const auto& r : out) n += r.arms[a].sigma_final < r.arms[b].sigma_final;
      beats[h.arms[a].name][h.arms[b].name] = n / runs;
    }
  j["beats"] = beats;
  return j;
}

namespace {

std::vector<SeedOutcome> run_range(const config::Scenario& s, const MonteCarloOptions& o, int begin,
                                   int end) {
  o.validate();
  auto batch = run_seed_batch(
      1, [&](std::size_t) { return s; }, nullptr, o.first_seed, begin, end, o.jobs,
      o.progress ? s.name : std::string());
  return std::move(batch.front());
}

}  // namespace

json run_montecarlo(const config::Scenario& s, const MonteCarloOptions& o) {
  if (o.shard.sharded())
    throw std::invalid_argument("run_montecarlo: a shard run writes a shard file");
  return aggregate_montecarlo(study_header(s, o.runs, o.first_seed), run_range(s, o, 0, o.runs));
}

json header_json(const StudyHeader& h) {
  json arms = json::array();
  for (const auto& a : h.arms)
    arms.push_back(
        {{"name", a.name}, {"controller", a.controller}, {"constraint_set", a.constraint_set}});
  return {{"scenario", h.scenario}, {"arms", arms}, {"runs", h.runs}, {"first_seed", h.first_seed}};
}

json outcome_json(const SeedOutcome& o) {
  json arms = json::array();
  for (const auto& a : o.arms)
    arms.push_back({{"sigma_final", number_json(a.sigma_final)},
                    {"two_sigma_final", number_json(a.two_sigma_final)},
                    {"settled", a.settled}});
  return {{"seed", o.seed},
          {"gains", vector_json(o.gains)},
          {"gain_radius", vector_json(o.gain_radius)},
          {"true_gains", vector_json(o.true_gains)},
          {"arms", arms}};
}

SeedOutcome outcome_from_json(const json& j, std::size_t arms, const std::string& where) {
  SeedOutcome o;
  const json& seed = field(j, "seed", where);
  if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<std::int64_t>() >= 0))
    throw std::invalid_argument(where + ".seed: must be an unsigned integer");
  o.seed = seed.get<std::uint64_t>();
  o.gains = vector_from(field(j, "gains", where), where + ".gains");
  o.gain_radius = vector_from(field(j, "gain_radius", where), where + ".gain_radius");
  o.true_gains = vector_from(field(j, "true_gains", where), where + ".true_gains");
  if (o.gain_radius.size() != o.gains.size() || o.true_gains.size() != o.gains.size())
    throw std::invalid_argument(where + ": gains, gain_radius and true_gains differ in length");
  const json& a = field(j, "arms", where);
  if (!a.is_array() || a.size() != arms)
    throw std::invalid_argument(where + ".arms: must be an array of " + std::to_string(arms) +
                                " arms");
  for (std::size_t i = 0; i < arms; ++i) {
    const std::string w = where + ".arms[" + std::to_string(i) + "]";
    ArmOutcome ao;
    ao.sigma_final = number_from(field(a[i], "sigma_final", w), w + ".sigma_final");
    ao.two_sigma_final = number_from(field(a[i], "two_sigma_final", w), w + ".two_sigma_final");
    const json& st = field(a[i], "settled", w);
    if (!st.is_boolean()) throw std::invalid_argument(w + ".settled: must be true or false");
    ao.settled = st.get<bool>();
    o.arms.push_back(ao);
  }
  return o;
}

std::string scenario_digest(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return std::string("fnv1a64:") + buf;
}

json run_montecarlo_shard(const config::Scenario& s, const MonteCarloOptions& o) {
  o.validate();
  const auto [begin, end] = shard_range(o.runs, o.shard);
  const auto seeds = run_range(s, o, begin, end);
  json results = json::array();
  for (const auto& r : seeds) results.push_back(outcome_json(r));
  return {{"format", "cdlab-shard-1"},
          {"kind", "montecarlo"},
          {"scenario_digest", scenario_digest(s.source)},
          {"header", header_json(study_header(s, o.runs, o.first_seed))},
          {"shard", {{"index", o.shard.index}, {"count", o.shard.count}}},
          {"results", results}};
}

}  // namespace cdlab::experiment
