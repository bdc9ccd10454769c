#include "cdlab/core/design_report.hpp"

namespace cdlab::core {

DesignReport& DesignReport::add(std::string name, std::vector<double> values, std::string unit,
                                std::string text) {
  facts.push_back({std::move(name), std::move(values), std::move(text), std::move(unit)});
  return *this;
}

DesignReport& DesignReport::add_text(std::string name, std::string text) {
  facts.push_back({std::move(name), {}, std::move(text), {}});
  return *this;
}

const DesignFact* DesignReport::find(const std::string& name) const {
  for (const auto& f : facts)
    if (f.name == name) return &f;
  return nullptr;
}

double DesignReport::number(const std::string& name, double fallback) const {
  const DesignFact* f = find(name);
  return f != nullptr && !f->values.empty() ? f->values.front() : fallback;
}

}  // namespace cdlab::core
