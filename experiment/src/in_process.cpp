#include "cdlab/experiment/in_process.hpp"

#include <cmath>

#include "cdlab/experiment/setup.hpp"
#include "cdlab/identifier/bump_test_runner.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "cdlab/svd/design.hpp"

namespace cdlab::experiment {

core::ProcessModel identify_in_process(const config::Scenario& s, std::uint64_t seed,
                                       std::optional<ident::IdentificationResult>* details) {
  if (s.identification.mode == "given") return given_model(s);
  const ArmSetup setup = identification_setup(s);
  plant::PlantSimulator plant(plant_settings(s, setup.constraint_set));
  reset_plant(plant, s, seed, setup);
  ident::BumpTestRunner runner(bump_plan(s));
  while (!runner.done()) {
    const Eigen::VectorXd& u = runner.on_sample(plant.sample(), plant.time(), plant.measure());
    if (runner.done()) break;
    plant.apply(u);
    plant.advance();
  }
  std::optional<Eigen::VectorXd> truth;
  if (s.plant.structure != core::StructureKind::general) truth = s.plant.parameters;
  ident::IdentificationResult r =
      ident::identify(runner.data(), s.plant.n, identifier_settings(s), truth, 1);
  if (r.status != ident::IdentifyStatus::ok)
    throw std::runtime_error("identification failed: " + r.message);
  core::ProcessModel model = r.model;
  if (details) *details = std::move(r);
  return model;
}

SvdSummary summarize_svd(const config::Scenario& s, const core::ProcessModel& model) {
  const svd::SvdDesign d = svd::design_svd(model, svd_settings(s));
  SvdSummary out;
  for (const auto& dir : d.directions)
    if (dir.status == svd::DirectionStatus::controlled) {
      out.lambda.push_back(dir.tuning.lambda);
      out.mu.push_back(dir.mu_peak);
    }
  out.mu_total = d.info.system_mu;
  out.controlled_directions = d.info.controlled_directions;
  return out;
}

ExperimentResult run_in_process(const config::Scenario& s, std::uint64_t seed, bool keep_series) {
  ExperimentResult res;
  res.scenario = s.name;
  res.seed = seed;
  res.model = identify_in_process(s, seed, &res.identification);
  res.true_gains = true_gains(s);
  res.svd = summarize_svd(s, res.model);

  const Eigen::VectorXd d = disturbance(s, seed);
  const long samples = std::lround(s.run.duration / s.plant.sample_time);
  for (const auto& arm : s.run.arms) {
    const ArmSetup setup = arm_setup(s, arm);
    plant::PlantSimulator plant(plant_settings(s, setup.constraint_set));
    reset_plant(plant, s, seed, setup);
    // Both controllers run hot for the arm, as on the wire: each is built and designed for the
    // model; the one not in charge waits and starts bumpless when a swap hands it the loop.
    auto svd = make_controller(s, "svd", arm.constraint_set);
    auto qpf = make_controller(s, "qpf", arm.constraint_set);
    svd->set_model(res.model);
    qpf->set_model(res.model);
    core::ControllerCore* active = arm.controller == "svd" ? svd.get() : qpf.get();
    ArmRecorder rec(arm.name, arm.controller, s.constraint_set(arm.constraint_set), d,
                    s.run.duration, s.run.settle_window, keep_series);
    std::size_t next_swap = 0;
    Eigen::VectorXd command(s.plant.n);
    Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Zero(s.plant.n);
    active->start(plant.applied_input());
    for (long k = 0; k < samples; ++k) {
      if (next_swap < arm.swaps.size() &&
          k == std::lround(arm.swaps[next_swap].at / s.plant.sample_time)) {
        core::ControllerCore* incoming = arm.swaps[next_swap].to == "svd" ? svd.get() : qpf.get();
        if (incoming != active) {
          incoming->start(plant.applied_input());
          rec.event({k, plant.time(), "swap", active->name() + " -> " + incoming->name()});
          active = incoming;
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
    res.records.push_back(std::move(rec));
  }
  return res;
}

}  // namespace cdlab::experiment
