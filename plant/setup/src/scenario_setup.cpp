#include "cdlab/plant/scenario_setup.hpp"

#include <cmath>

#include "cdlab/core/disturbance.hpp"
#include "cdlab/core/seed.hpp"

namespace cdlab::plant {

Eigen::VectorXd scenario_disturbance(const config::Scenario& s, std::uint64_t seed) {
  core::Rng rng(core::derive_seed(seed, "disturbance"));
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

PlantSettings scenario_plant_settings(const config::Scenario& s,
                                      const std::string& constraint_set) {
  PlantSettings p;
  p.n = s.plant.n;
  p.g = s.plant.true_matrix();
  p.tau = s.plant.tau;
  p.theta = s.plant.theta;
  p.ts = s.plant.sample_time;
  p.noise_sigma = std::sqrt(s.plant.noise_variance);
  p.integration =
      s.plant.integration == "modal" ? PlantIntegration::modal : PlantIntegration::full_state;
  p.cvode.max_steps = s.plant.cvode_max_steps;
  p.constraints = s.constraint_set(constraint_set);
  return p;
}

void reset_for_arm(PlantSimulator& plant, const config::Scenario& s, std::uint64_t seed,
                   const ArmSetup& setup) {
  plant.set_constraints(s.constraint_set(setup.constraint_set));
  const Eigen::VectorXd d =
      setup.disturbance_on ? scenario_disturbance(s, seed) : Eigen::VectorXd::Zero(s.plant.n);
  plant.reset(core::derive_seed(seed, setup.arm), d, setup.noise_on);
}

}  // namespace cdlab::plant
