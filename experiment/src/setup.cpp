#include "cdlab/experiment/setup.hpp"

#include <cmath>
#include <stdexcept>

#include "cdlab/core/disturbance.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/qpf/qpf_controller.hpp"
#include "cdlab/svd/svd_controller.hpp"

namespace cdlab::experiment {

std::uint64_t derive_seed(std::uint64_t seed, std::string_view stream) {
  // FNV-1a of the stream name, mixed into the seed by splitmix64: fixed arithmetic, so the
  // same (seed, stream) gives the same generator on every host and build.
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : stream) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  std::uint64_t z = seed ^ h;
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

Eigen::VectorXd disturbance(const config::Scenario& s, std::uint64_t seed) {
  core::Rng rng(derive_seed(seed, "disturbance"));
  const auto& d = s.disturbance;
  if (d.kind == "none") return Eigen::VectorXd::Zero(s.plant.n);
  if (d.kind == "flat-ar1") return core::flat_ar1(s.plant.n, d.rho, d.sigma, rng);
  return core::periodic_ar1(s.plant.n, d.rho, d.sigma, rng);
}

ArmSetup identification_setup(const config::Scenario& s) {
  return {"identification", s.identification.constraint_set, false, true};
}

ArmSetup arm_setup(const config::Scenario& s, const config::ArmSpec& arm) {
  return {arm.name, arm.constraint_set, true, s.run.closed_loop_noise};
}

plant::PlantSettings plant_settings(const config::Scenario& s, const std::string& constraint_set) {
  plant::PlantSettings p;
  p.n = s.plant.n;
  p.g = s.plant.true_matrix();
  p.tau = s.plant.tau;
  p.theta = s.plant.theta;
  p.ts = s.plant.sample_time;
  p.noise_sigma = std::sqrt(s.plant.noise_variance);
  p.constraints = s.constraint_set(constraint_set);
  return p;
}

void reset_plant(plant::PlantSimulator& plant, const config::Scenario& s, std::uint64_t seed,
                 const ArmSetup& setup) {
  plant.set_constraints(s.constraint_set(setup.constraint_set));
  const Eigen::VectorXd d =
      setup.disturbance_on ? disturbance(s, seed) : Eigen::VectorXd::Zero(s.plant.n);
  plant.reset(derive_seed(seed, setup.arm), d, setup.noise_on);
}

ident::BumpPlan bump_plan(const config::Scenario& s) {
  const auto& id = s.identification;
  ident::BumpPlan plan;
  plan.name = s.name;
  plan.n = s.plant.n;
  plan.actuators = id.actuators;
  plan.tests = id.tests;
  plan.scans = id.scans_per_test;
  plan.sample_time = s.plant.sample_time;
  plan.prior_tau = s.plant.tau;
  plan.prior_theta = s.plant.theta;
  if (id.wait > 0) plan.settle_taus = (id.wait - s.plant.theta) / s.plant.tau;
  const auto& cs = s.constraint_set(id.constraint_set);
  plan.alpha = id.alpha > 0 ? id.alpha : 1.0;
  if (id.alpha == 0) plan.alpha = ident::largest_allowed_alpha(plan, cs);
  ident::validate(plan, cs);
  return plan;
}

ident::IdentifierSettings identifier_settings(const config::Scenario& s) {
  ident::IdentifierSettings st;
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

core::ProcessModel given_model(const config::Scenario& s) {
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

Eigen::VectorXd true_gains(const config::Scenario& s) {
  if (s.plant.structure == core::StructureKind::circulant)
    return core::circulant_gain_map(s.plant.n, static_cast<int>(s.plant.parameters.size())) *
           s.plant.parameters;
  return core::pseudo_svd(s.plant.true_matrix()).gains;
}

svd::SvdSettings svd_settings(const config::Scenario& s) {
  svd::SvdSettings st;
  st.sample_time = s.plant.sample_time;
  st.lambda_min_factor = s.svd.lambda_min_factor;
  st.mu_target = s.svd.mu_target;
  return st;
}

qpf::QpfSettings qpf_settings(const config::Scenario& s) {
  qpf::QpfSettings st;
  st.beta = s.qpf.beta;
  st.initial_weight = s.qpf.rho0;
  st.violation_tolerance = s.qpf.violation_tolerance;
  st.weight_growth = s.qpf.weight_growth;
  st.weight_cap = s.qpf.weight_cap;
  st.max_resolves = s.qpf.max_resolves;
  st.sample_time = s.plant.sample_time;
  st.lambda_factor = s.svd.lambda_min_factor;
  if (s.qpf.alpha > 0) st.alpha = s.qpf.alpha;
  return st;
}

std::unique_ptr<core::ControllerCore> make_controller(const config::Scenario& s,
                                                      const std::string& kind,
                                                      const std::string& constraint_set) {
  if (kind == "svd") return std::make_unique<svd::SvdController>(svd_settings(s));
  if (kind == "qpf")
    return std::make_unique<qpf::QpfController>(qpf_settings(s), s.constraint_set(constraint_set));
  throw std::invalid_argument("controller kind \"" + kind + "\": must be svd or qpf");
}

}  // namespace cdlab::experiment
