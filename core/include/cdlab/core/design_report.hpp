#pragma once
// What a controller tells about its design for the model in force (docs/DESIGN.md §5): a
// list of named facts, each a vector of numbers and/or a text. The report and summary.json
// show them as given ("lambda" per controlled direction, "mu_total", "alpha", ...); the
// DDS node publishes them on the ControllerDesign topic. Structured, so nobody parses text.

#include <string>
#include <vector>

namespace cdlab::core {

struct DesignFact {
  std::string name;            ///< short key, [a-z0-9_]+ ("lambda", "mu_total")
  std::vector<double> values;  ///< numbers (one, one per direction, ...); may be empty
  std::string text;            ///< a word or a short phrase; may be empty
  std::string unit;            ///< unit of the values ("time", "1", ...); may be empty
};

struct DesignReport {
  std::vector<DesignFact> facts;

  /// Appends a fact (chainable).
  DesignReport& add(std::string name, std::vector<double> values, std::string unit = {},
                    std::string text = {});
  DesignReport& add_text(std::string name, std::string text);
  /// The fact of that name, or nullptr.
  const DesignFact* find(const std::string& name) const;
  /// The first value of fact `name`, or `fallback` when there is none.
  double number(const std::string& name, double fallback = 0.0) const;
  bool empty() const { return facts.empty(); }
};

}  // namespace cdlab::core
