#pragma once
// What `cdlab montecarlo`, `cdlab sweep` and `cdlab merge` share: the seed options, the
// shard files and the study folders (docs/STUDIES.md).

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/montecarlo.hpp"

namespace cdlab::cli {

/// The seed options every study takes (montecarlo, sweep).
void add_study_options(CLI::App& app, experiment::MonteCarloOptions& o, std::string& shard,
                       std::string& out, bool& quiet, const std::string& out_help);

/// One study of a scenario. `prepare` checks the study's own options (std::invalid_argument
/// on a bad one); `run_shard` computes one shard's document, `run_all` the whole study and
/// writes it into the folder.
struct Study {
  std::string kind;           ///< "montecarlo" or "sweep": messages and the shard file's name
  std::string folder_suffix;  ///< of the default folder runs/<scenario><suffix>
  std::function<void()> prepare;
  std::function<nlohmann::json()> run_shard;
  std::function<void(const std::filesystem::path&)> run_all;
};

/// Parses --shard, validates the options and runs `study` (one shard into a shard file for
/// `cdlab merge`, or all of it). A bad option is exit status 2, "cdlab KIND: why".
int run_study(const Study& study, const config::Scenario& s, experiment::MonteCarloOptions& o,
              const std::string& shard, const std::string& out);

/// montecarlo.json into `dir`, also on stdout.
void write_montecarlo(const std::filesystem::path& dir, const nlohmann::json& j);
/// sweep.json and its figures into `dir`, the medians as a table on stdout.
void write_sweep(const std::filesystem::path& dir, const nlohmann::json& sw);

}  // namespace cdlab::cli
