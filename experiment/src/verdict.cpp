#include "cdlab/experiment/verdict.hpp"

#include <cmath>

#include "cdlab/core/text_format.hpp"

namespace cdlab::experiment {

std::string non_finite_metrics(const ArmMetrics& a) {
  const std::pair<const char*, double> values[] = {
      {"sigma_initial", a.sigma_initial},         {"sigma_final", a.sigma_final},
      {"two_sigma_initial", a.two_sigma_initial}, {"two_sigma_final", a.two_sigma_final},
      {"sigma_window_min", a.sigma_window_min},   {"sigma_window_max", a.sigma_window_max}};
  std::vector<std::string> bad;
  for (const auto& [name, v] : values)
    if (!std::isfinite(v)) bad.push_back(std::string(name) + " = " + core::format_number(v));
  return core::join(bad);
}

void require_finite(const ArmMetrics& a) {
  const std::string bad = non_finite_metrics(a);
  if (!bad.empty())
    throw std::runtime_error("arm " + a.name + " (" + a.controller + " at " + a.constraint_set +
                             "): results are not finite (" + bad +
                             "); the plant's output diverged or a controller wrote NaN/Inf");
}

bool closed_loop(const ArmMetrics& a) { return a.commanded > 0; }

std::vector<ArmFailure> failed_arms(const ExperimentResult& r) {
  std::vector<ArmFailure> out;
  for (const auto& a : r.arms) {
    if (const std::string bad = non_finite_metrics(a); !bad.empty())
      out.push_back({a.name, "results are not finite (" + bad + ")"});
    else if (!closed_loop(a))
      out.push_back({a.name, "never closed the loop: none of its " + std::to_string(a.samples) +
                                 " applied inputs came from a command of " + a.controller +
                                 " (every command was refused by the plant or the input held)"});
  }
  return out;
}

std::vector<std::string> refused_commands(const ExperimentResult& r) {
  std::vector<std::string> out;
  for (const auto& rec : r.records)
    for (const auto& e : rec.events())
      if (e.kind == "refused") out.push_back("arm " + rec.name() + ": " + e.detail);
  return out;
}

}  // namespace cdlab::experiment
