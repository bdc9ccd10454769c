#pragma once
// `cdlab montecarlo`: N seeds of a scenario through the in-process cores (the same cores and
// call order as the DDS path; a test checks one seed against a DDS run), J worker threads.
//
// A study is computed in two steps so that a sharded study (docs/STUDIES.md) gives the bytes
// of an unsharded one: every seed gives a SeedOutcome (the raw numbers), and
// aggregate_montecarlo turns the outcomes of all seeds, in seed order, into montecarlo.json.
// An unsharded run aggregates what it computed; `cdlab merge` aggregates what the shard files
// hold (doubles written by nlohmann::json read back to the bit).

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "cdlab/config/scenario.hpp"

namespace cdlab::experiment {

/// Shard K of N (1-based): the seeds first + begin .. first + end - 1, contiguous blocks
/// begin = floor((K-1) runs / N), end = floor(K runs / N). count == 1: the whole study.
struct Shard {
  int index = 1;
  int count = 1;
  bool sharded() const { return count > 1; }
};
inline constexpr int kMaxShards = 10000;

/// "K/N" with 1 <= K <= N <= kMaxShards. Throws std::invalid_argument naming --shard.
Shard parse_shard(const std::string& text);
/// Seed indices [begin, end) of `shard` in a study of `runs` seeds. Throws
/// std::invalid_argument when the shard count exceeds the runs (a shard would be empty).
std::pair<int, int> shard_range(int runs, const Shard& shard);

struct MonteCarloOptions {
  int runs = 50;
  int jobs = 2;
  std::uint64_t first_seed = 1;  ///< seeds first_seed .. first_seed + runs - 1
  bool progress = true;          ///< progress bar on stderr
  Shard shard;                   ///< only this shard's seeds
  void validate() const;         ///< throws std::invalid_argument naming the flag
};

/// The numbers one seed contributes to a study.
struct ArmOutcome {
  double sigma_final = 0.0;
  double two_sigma_final = 0.0;
  bool settled = true;
};
struct SeedOutcome {
  std::uint64_t seed = 0;
  Eigen::VectorXd gains, gain_radius, true_gains;  ///< identified, 95% radius, true
  std::vector<ArmOutcome> arms;                    ///< in scenario arm order
};

/// What the aggregate needs to know of the scenario besides the outcomes (a merge has no
/// scenario object, only shard files).
struct StudyHeader {
  struct Arm {
    std::string name, controller, constraint_set;
  };
  std::string scenario;
  std::vector<Arm> arms;
  int runs = 0;
  std::uint64_t first_seed = 1;
};
StudyHeader study_header(const config::Scenario& s, int runs, std::uint64_t first_seed);

/// Runs seeds first_seed + begin .. first_seed + end - 1 of each variant on `jobs` threads
/// (every (variant, seed) pair is one task, so threads stay busy across variants); result
/// [v][i - begin]. `variant(v)` builds variant v; it is called once per variant, from a worker,
/// and the scenario is freed once its seeds are done. Progress on stderr under `label` when
/// not empty. Throws naming the variant label and seed of the first failure.
std::vector<std::vector<SeedOutcome>> run_seed_batch(
    std::size_t variants, const std::function<config::Scenario(std::size_t)>& variant,
    const std::function<std::string(std::size_t)>& variant_label, std::uint64_t first_seed,
    int begin, int end, int jobs, const std::string& label);

/// montecarlo.json (schema in docs/STUDIES.md) from every seed's outcome, in seed order.
/// `seeds` must hold header.runs outcomes of header.arms.size() arms.
nlohmann::json aggregate_montecarlo(const StudyHeader& header,
                                    const std::vector<SeedOutcome>& seeds);

/// Returns the montecarlo.json document. Refused (std::invalid_argument) with a shard: use
/// run_montecarlo_shard.
nlohmann::json run_montecarlo(const config::Scenario& s, const MonteCarloOptions& o);

/// The shard file of o.shard (docs/STUDIES.md): header, shard, and each seed's raw outcome.
nlohmann::json run_montecarlo_shard(const config::Scenario& s, const MonteCarloOptions& o);

// ---- pieces shared by the sweep and the merge
/// A seed's outcome as shard-file JSON (non-finite doubles as "nan", "inf", "-inf": JSON has
/// none), and back. from_json validates types and sizes; errors name `where` and the field.
nlohmann::json outcome_json(const SeedOutcome& o);
SeedOutcome outcome_from_json(const nlohmann::json& j, std::size_t arms, const std::string& where);
nlohmann::json header_json(const StudyHeader& h);
/// FNV-1a 64 of the scenario text, "fnv1a64:<16 hex>": tells shards of different scenario
/// texts apart (an identity check against mix-ups, not a security measure).
std::string scenario_digest(const std::string& text);

}  // namespace cdlab::experiment
