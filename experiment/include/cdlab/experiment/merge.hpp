#pragma once
// `cdlab merge`: the shard files of one sharded study (`cdlab montecarlo|sweep --shard K/N`)
// into exactly the document the unsharded study writes (docs/STUDIES.md). Shard files come
// from elsewhere (a cluster's jobs): they are untrusted, size-bounded, type-checked field by
// field, and an error names the file and the field, never quoting the file's contents.

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace cdlab::experiment {

inline constexpr std::uintmax_t kMaxShardFileBytes = std::uintmax_t{1} << 30;  ///< 1 GiB

struct MergedStudy {
  std::string kind;         ///< "montecarlo" or "sweep"
  std::string scenario;     ///< the scenario's name (default output folder)
  nlohmann::json document;  ///< montecarlo.json or sweep.json
};

/// Reads, validates and merges the shard files. Throws std::invalid_argument naming the file
/// and the field, or the shards that are missing, duplicated or of another study.
MergedStudy merge_shard_files(const std::vector<std::string>& paths);

/// The same for shard documents already in memory; names[i] names docs[i] in messages.
MergedStudy merge_shards(const std::vector<nlohmann::json>& docs,
                         const std::vector<std::string>& names);

}  // namespace cdlab::experiment
