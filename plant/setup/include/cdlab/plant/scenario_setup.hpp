#pragma once
// From a scenario to a configured plant (docs/DESIGN.md §3, §7). The plant node and the
// in-process experiment set their PlantSimulator up here, from the same scenario and seed, so
// both paths compute the same numbers bit for bit.
//
// Seeds: the disturbance uses the stream "disturbance" (the same profile for every arm of a
// run); the measurement noise of an arm uses the stream named after the arm
// ("identification", "svd", ...), see core/seed.hpp.

#include <Eigen/Dense>
#include <cstdint>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/plant/plant_simulator.hpp"

namespace cdlab::plant {

/// How the plant is set up for one arm (or for identification).
struct ArmSetup {
  std::string arm = "identification";
  std::string constraint_set = "CS-1";
  bool disturbance_on = false;
  bool noise_on = true;
};
ArmSetup identification_setup(const config::Scenario& s);
ArmSetup arm_setup(const config::Scenario& s, const config::ArmSpec& arm);

/// The run's output disturbance d (applied as a step at t = 0).
Eigen::VectorXd scenario_disturbance(const config::Scenario& s, std::uint64_t seed);

PlantSettings scenario_plant_settings(const config::Scenario& s, const std::string& constraint_set);
/// Resets a plant for an arm: constraint set, disturbance (or zero), noise seed and switch.
void reset_for_arm(PlantSimulator& plant, const config::Scenario& s, std::uint64_t seed,
                   const ArmSetup& setup);

}  // namespace cdlab::plant
