#pragma once
// The figure of `cdlab sweep` (docs/STUDIES.md): sigma_final median against the first --set
// key's value, the interquartile range as a band, one line per arm. With several keys, one
// figure per combination of the other keys' values (sweep-1.svg, sweep-2.svg, ...; each
// title names the fixed values); with one key, sweep.svg. The .dat and .gp files stay beside
// the SVGs (restyle and re-run `gnuplot sweep.gp`).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace cdlab::orchestrator {

struct SweepFigures {
  std::vector<std::string> svg;  ///< file names in the folder
  bool drawn = false;            ///< gnuplot ran without errors
};

/// Writes the data and scripts of `sweep` (a sweep.json document) into `dir` and draws them
/// with gnuplot when it is on PATH (a warning on stderr otherwise, or on gnuplot errors:
/// gnuplot.log in `dir`).
SweepFigures write_sweep_figures(const std::string& dir, const nlohmann::json& sweep);

}  // namespace cdlab::orchestrator
