#pragma once
// `cdlab sweep`: a Monte Carlo study at every value (or combination of values) of numeric
// scenario settings (docs/STUDIES.md). Each value is written into the scenario's TOML at its
// key and the text is parsed again by config::parse_scenario, and the controllers are built
// once, so every value gets exactly the validation a scenario file gets.

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/montecarlo.hpp"

namespace cdlab::experiment {

namespace sweep_limits {
inline constexpr std::size_t kMaxKeys = 4;            ///< --set options
inline constexpr std::size_t kMaxValues = 64;         ///< values of one --set
inline constexpr std::size_t kMaxCombinations = 256;  ///< product of the value counts
inline constexpr long long kMaxSeedRuns = 1000000;    ///< combinations x --runs
inline constexpr std::size_t kMaxKeyLength = 256;
inline constexpr std::size_t kMaxValueLength = 64;  ///< characters of one value
}  // namespace sweep_limits

/// One value of a --set: a TOML integer or float, as the user wrote it.
struct SweepValue {
  std::string text;
  bool integer = false;
  std::int64_t i = 0;
  double d = 0.0;
  double number() const { return integer ? static_cast<double>(i) : d; }
  nlohmann::json json() const;
};

/// --set KEY=V1,V2,...
struct SweepSetting {
  std::string key;
  std::vector<SweepValue> values;
};

/// Parses "KEY=V1,V2,..." (KEY a dotted TOML path, "a.b[0].c"; quoted parts for names with
/// dots: constraint_sets."CS.1".u_max). Throws std::invalid_argument naming the --set.
SweepSetting parse_set(const std::string& arg);

class Sweep {
 public:
  /// Validates every combination of `sets` on `base` (a value the scenario refuses, a key
  /// that is not a setting of the scenario or its defaults, a non-numeric target): throws
  /// std::invalid_argument naming the --set and the key.
  Sweep(const config::Scenario& base, std::vector<SweepSetting> sets);

  std::size_t combinations() const { return combinations_; }
  /// Value index per setting of combination c (the first --set varies slowest).
  std::vector<std::size_t> combination(std::size_t c) const;
  /// The scenario of combination c.
  config::Scenario variant(std::size_t c) const;
  /// "controllers.qpf.alpha=0.05, plant.noise_variance=0.01"
  std::string label(std::size_t c) const;
  const config::Scenario& base() const { return base_; }
  const std::vector<SweepSetting>& settings() const { return sets_; }
  /// [{"key": ..., "values": [...]}, ...]: what sweep.json and the shard files record.
  nlohmann::json settings_json() const;

 private:
  config::Scenario base_;
  std::vector<SweepSetting> sets_;
  std::size_t combinations_ = 1;
  std::string base_toml_;  // the base scenario's text, every variant starts from it
};

/// sweep.json from the settings record and each combination's outcomes (in seed order).
nlohmann::json aggregate_sweep(const StudyHeader& header, const nlohmann::json& settings,
                               const std::vector<std::vector<SeedOutcome>>& outcomes);
/// Number of combinations of a settings record (validated by the caller).
std::size_t settings_combinations(const nlohmann::json& settings);

/// The whole sweep (o.shard must be 1/1).
nlohmann::json run_sweep(const Sweep& sweep, const MonteCarloOptions& o);
/// The shard file of o.shard: every combination's outcomes of the shard's seeds.
nlohmann::json run_sweep_shard(const Sweep& sweep, const MonteCarloOptions& o);

}  // namespace cdlab::experiment
