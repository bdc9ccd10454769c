#include "cdlab/experiment/in_process.hpp"

#include <cmath>

#include "cdlab/config/controllers.hpp"
#include "cdlab/config/true_model.hpp"
#include "cdlab/controllers/builtin.hpp"
#include "cdlab/experiment/verdict.hpp"
#include "cdlab/identifier/bump_test_runner.hpp"
#include "cdlab/identifier/scenario_setup.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "cdlab/plant/scenario_setup.hpp"

namespace cdlab::experiment {

core::ProcessModel identify_in_process(const config::Scenario& s, std::uint64_t seed,
                                       std::optional<ident::IdentificationResult>* details) {
  if (s.identification.mode == "given") return ident::scenario_given_model(s);
  const plant::ArmSetup setup = plant::identification_setup(s);
  plant::PlantSimulator plant(plant::scenario_plant_settings(s, setup.constraint_set));
  plant::reset_for_arm(plant, s, seed, setup);
  ident::BumpTestRunner runner(ident::scenario_bump_plan(s));
  while (!runner.done()) {
    const Eigen::VectorXd& u = runner.on_sample(plant.sample(), plant.time(), plant.measure());
    if (runner.done()) break;
    plant.apply(u);
    plant.advance();
  }
  std::optional<Eigen::VectorXd> truth;
  if (s.plant.structure != core::StructureKind::general) truth = s.plant.parameters;
  ident::IdentificationResult r =
      ident::identify(runner.data(), s.plant.n, ident::scenario_identifier_settings(s), truth, 1);
  if (r.status != ident::IdentifyStatus::ok)
    throw std::runtime_error("identification failed: " + r.message);
  core::ProcessModel model = r.model;
  if (details) *details = std::move(r);
  return model;
}

std::map<std::string, core::DesignReport> design_reports(const config::Scenario& s,
                                                         const core::ProcessModel& model) {
  const auto& registry = controllers::builtin_controllers();
  std::map<std::string, core::DesignReport> out;
  for (const auto& [name, spec] : s.controllers) {
    if (!registry.has(spec.kind)) continue;
    auto c = config::build_controller(registry, s, name, s.identification.constraint_set);
    c->set_model(model);
    out[name] = c->design_report();
  }
  return out;
}

ExperimentResult run_in_process(const config::Scenario& s, std::uint64_t seed, bool keep_series) {
  const auto& registry = controllers::builtin_controllers();
  ExperimentResult res;
  res.scenario = s.name;
  res.seed = seed;
  res.model = identify_in_process(s, seed, &res.identification);
  res.true_gains = config::true_gains(s);
  res.designs = design_reports(s, res.model);

  const Eigen::VectorXd d = plant::scenario_disturbance(s, seed);
  // Each arm runs until its recorder says it is over (settled, or its maximum).
  const SettleRule rule = settle_rule(s);
  std::optional<core::ProcessModel> truth;  // computed at the first oracle arm
  for (const auto& arm : s.run.arms) {
    const plant::ArmSetup setup = plant::arm_setup(s, arm);
    plant::PlantSimulator plant(plant::scenario_plant_settings(s, setup.constraint_set));
    plant::reset_for_arm(plant, s, seed, setup);
    // Every controller of the arm runs hot, as on the wire: each is built and designed for the
    // model; one not in charge waits and starts bumpless when a swap hands it the loop.
    std::map<std::string, std::unique_ptr<core::ControllerCore>> hot;
    // An oracle arm (model = "true") designs for the plant's own model, as the nodes do on
    // its RESET; its designs are kept beside the identified ones, never in their place.
    const bool oracle = arm.model == "true";
    if (oracle && !truth) truth = config::true_model(s);
    for (const auto& name : s.arm_controllers(arm)) {
      hot[name] = config::build_controller(registry, s, name, arm.constraint_set);
      hot[name]->set_model(oracle ? *truth : res.model);
      if (oracle) res.arm_designs[arm.name][name] = hot[name]->design_report();
    }
    core::ControllerCore* active = hot.at(arm.controller).get();
    std::string active_name = arm.controller;
    ArmRecorder rec(arm.name, arm.controller, s.constraint_set(arm.constraint_set), d, rule,
                    keep_series);
    std::size_t next_swap = 0;
    Eigen::VectorXd command(s.plant.n);
    Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Zero(s.plant.n);
    active->start(plant.applied_input());
    for (long k = 0; !rec.done(); ++k) {
      if (next_swap < arm.swaps.size() &&
          k == std::lround(arm.swaps[next_swap].at / s.plant.sample_time)) {
        const std::string& to = arm.swaps[next_swap].to;
        core::ControllerCore* incoming = hot.at(to).get();
        if (incoming != active) {
          incoming->start(plant.applied_input());
          rec.event({k, plant.time(), "swap", active_name + " -> " + to, to});
          active = incoming;
          active_name = to;
        }
        ++next_swap;
      }
      active->step(plant.measure(), plant.applied_input(), limited, command);
      const auto& limit = plant.apply(command);
      rec.add(k, plant.time(), plant.noise_free_output(), command, plant.applied_input());
      for (Eigen::Index i = 0; i < limited.size(); ++i)
        limited(i) = limit.info.limited.size() == limited.size() && limit.info.limited(i);
      plant.advance();
    }
    res.arms.push_back(rec.metrics());
    res.arms.back().model = arm.model;
    require_finite(res.arms.back());  // as the DDS run: a NaN result fails, naming the arm
    res.records.push_back(std::move(rec));
  }
  return res;
}

}  // namespace cdlab::experiment
