#include "cdlab/record/json_codecs.hpp"

#include <vector>

namespace cdlab::orchestrator {
using nlohmann::json;

namespace {

json vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

}  // namespace

json model_json(const core::ProcessModel& m) {
  json j;
  j["params"] = vec(m.parameters);
  j["gains"] = vec(m.gains);
  j["ci_radius"] = vec(m.gain_radius);
  j["confident"] = m.confident;
  j["tau"] = m.tau;
  j["theta"] = m.theta;
  return j;
}

json design_facts_json(const core::DesignReport& report) {
  json facts = json::object();
  for (const auto& f : report.facts) {
    json values;
    if (f.values.size() == 1)
      values = f.values.front();
    else
      values = f.values;
    if (f.values.empty() && !f.text.empty())
      facts[f.name] = f.text;
    else if (!f.text.empty())
      facts[f.name] = {{"values", values}, {"text", f.text}};
    else
      facts[f.name] = values;
  }
  return facts;
}

}  // namespace cdlab::orchestrator
