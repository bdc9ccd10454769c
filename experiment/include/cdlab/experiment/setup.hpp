#pragma once
// From a scenario to configured component cores. The DDS nodes and the in-process Monte Carlo
// build their cores here, from the same scenario and seed, so both paths compute the same
// numbers bit for bit (lockstep determinism, DESIGN §2).
//
// Seeds: every random draw derives from the run's seed. The disturbance uses the stream
// "disturbance" (the same profile for every arm of a run); the measurement noise of an arm
// uses the stream named after the arm ("identification", "svd", ...).

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/controller.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/identifier/bump_plan.hpp"
#include "cdlab/identifier/identify.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "cdlab/qpf/settings.hpp"
#include "cdlab/svd/settings.hpp"

namespace cdlab::experiment {

/// A seed for one named stream of a run: splitmix64(seed ^ fnv1a(stream)).
std::uint64_t derive_seed(std::uint64_t seed, std::string_view stream);

/// The run's output disturbance d (applied as a step at t = 0).
Eigen::VectorXd disturbance(const config::Scenario& s, std::uint64_t seed);

/// How the plant is set up for one arm (or for identification).
struct ArmSetup {
  std::string arm = "identification";
  std::string constraint_set = "CS-1";
  bool disturbance_on = false;
  bool noise_on = true;
};
ArmSetup identification_setup(const config::Scenario& s);
ArmSetup arm_setup(const config::Scenario& s, const config::ArmSpec& arm);

plant::PlantSettings plant_settings(const config::Scenario& s, const std::string& constraint_set);
/// Resets a plant for an arm: constraint set, disturbance (or zero), noise seed and switch.
void reset_plant(plant::PlantSimulator& plant, const config::Scenario& s, std::uint64_t seed,
                 const ArmSetup& setup);

/// The bump plan of the scenario, validated against its constraint set (alpha = 0 becomes the
/// largest allowed). Throws std::invalid_argument naming the violated limit.
ident::BumpPlan bump_plan(const config::Scenario& s);
ident::IdentifierSettings identifier_settings(const config::Scenario& s);
/// identification.mode = "given": the model of the scenario (e.g. the paper's Table 1).
core::ProcessModel given_model(const config::Scenario& s);
/// The true distinct gains (circulant: by spatial frequency; otherwise signed pseudo-SVD).
Eigen::VectorXd true_gains(const config::Scenario& s);

svd::SvdSettings svd_settings(const config::Scenario& s);
qpf::QpfSettings qpf_settings(const config::Scenario& s);
/// "svd" or "qpf" (for qpf, the constraint set it enforces).
std::unique_ptr<core::ControllerCore> make_controller(const config::Scenario& s,
                                                      const std::string& kind,
                                                      const std::string& constraint_set);

}  // namespace cdlab::experiment
