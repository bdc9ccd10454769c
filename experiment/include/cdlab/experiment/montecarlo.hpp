#pragma once
// `cdlab montecarlo`: N seeds of a scenario through the in-process cores (the same cores and
// call order as the DDS path; a test checks one seed against a DDS run), J worker threads.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "cdlab/config/scenario.hpp"

namespace cdlab::experiment {

struct MonteCarloOptions {
  int runs = 50;
  int jobs = 2;
  std::uint64_t first_seed = 1;  ///< seeds first_seed .. first_seed + runs - 1
  bool progress = true;          ///< progress bar on stderr
};

/// Returns the montecarlo.json document (schema in the README).
nlohmann::json run_montecarlo(const config::Scenario& s, const MonteCarloOptions& o);

}  // namespace cdlab::experiment
