#include "cdlab/identifier/scenario_setup.hpp"

#include <cmath>
#include <stdexcept>

#include "cdlab/core/pseudo_svd.hpp"

namespace cdlab::ident {

BumpPlan scenario_bump_plan(const config::Scenario& s) {
  const auto& id = s.identification;
  BumpPlan plan;
  plan.name = s.name;
  plan.n = s.plant.n;
  plan.actuators = id.actuators;
  plan.actuators_per_test = id.actuators_per_test;
  plan.tests = id.tests;
  plan.scans = id.scans_per_test;
  plan.sample_time = s.plant.sample_time;
  plan.prior_tau = s.plant.tau;
  plan.prior_theta = s.plant.theta;
  if (id.wait > 0) plan.settle_taus = (id.wait - s.plant.theta) / s.plant.tau;
  const auto& cs = s.constraint_set(id.constraint_set);
  plan.alpha = id.alpha > 0 ? id.alpha : 1.0;
  if (id.alpha == 0) plan.alpha = largest_allowed_alpha(plan, cs);
  validate(plan, cs);
  return plan;
}

IdentifierSettings scenario_identifier_settings(const config::Scenario& s) {
  IdentifierSettings st;
  st.structure = s.plant.structure;
  st.parameters = s.plant.structure == core::StructureKind::general
                      ? s.plant.n * s.plant.n
                      : static_cast<int>(s.plant.parameters.size());
  st.least_squares.noise_variance = s.plant.noise_variance;
  st.least_squares.estimate_variance = s.identification.estimate_variance;
  st.fit_dynamics = s.identification.fit_dynamics;
  st.prior_tau = s.plant.tau;
  st.prior_theta = s.plant.theta;
  return st;
}

core::ProcessModel scenario_given_model(const config::Scenario& s) {
  const auto& id = s.identification;
  if (id.mode != "given") throw std::invalid_argument("identification.mode is not \"given\"");
  core::ProcessModel m;
  m.structure = core::StructureKind::circulant;
  m.n = s.plant.n;
  m.version = 1;
  m.parameters = id.parameters;
  m.gains = core::circulant_gain_map(m.n, static_cast<int>(id.parameters.size())) * id.parameters;
  m.gain_radius = id.gain_radius;
  m.confident.resize(static_cast<std::size_t>(m.gains.size()));
  for (Eigen::Index i = 0; i < m.gains.size(); ++i)
    m.confident[static_cast<std::size_t>(i)] = std::abs(m.gains(i)) > m.gain_radius(i);
  m.tau = s.plant.tau;
  m.theta = s.plant.theta;
  m.noise_variance = s.plant.noise_variance;
  m.validate();
  return m;
}

}  // namespace cdlab::ident
