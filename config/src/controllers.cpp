#include "cdlab/config/controllers.hpp"

namespace cdlab::config {

core::ControllerContext controller_context(const Scenario& s, const std::string& name) {
  const ControllerSpec& spec = s.controller(name);
  core::ControllerContext ctx;
  ctx.name = spec.name;
  ctx.n = s.plant.n;
  ctx.sample_time = s.plant.sample_time;
  ctx.settings = spec.settings;
  return ctx;
}

namespace {

std::string kinds_of(const core::ControllerRegistry& registry) {
  std::string k;
  for (const auto& x : registry.kinds()) k += (k.empty() ? "" : ", ") + x;
  return k.empty() ? std::string("none") : k;
}

// The key that named an instance without a table: the first arm, swap or standby using it.
std::string key_naming(const Scenario& s, const std::string& name) {
  for (std::size_t i = 0; i < s.run.arms.size(); ++i) {
    const ArmSpec& arm = s.run.arms[i];
    std::string w = "arms[";
    w += std::to_string(i);
    w += ']';
    if (arm.controller == name) return w + ".controller";
    for (std::size_t j = 0; j < arm.swaps.size(); ++j)
      if (arm.swaps[j].to == name) {
        w += ".swaps[";
        w += std::to_string(j);
        w += "].to";
        return w;
      }
    if (arm.standby == name) return w + ".standby";
  }
  return "controllers." + name;
}

}  // namespace

std::unique_ptr<core::ControllerCore> build_controller(const core::ControllerRegistry& registry,
                                                       const Scenario& s, const std::string& name,
                                                       const std::string& constraint_set) {
  const ControllerSpec& spec = s.controller(name);
  const std::string where = "controllers." + name;
  if (!registry.has(spec.kind)) {
    // An arm named an instance the scenario has no table for: say so, not a table's key.
    if (spec.implicit)
      throw ScenarioError(key_naming(s, name),
                          "no controller \"" + name + "\": the scenario has no [controllers." +
                              name + "] table and \"" + name +
                              "\" is no built-in kind (built in: " + kinds_of(registry) +
                              "); name one of those, or add the table (kind = ..., or command = "
                              "\"...\" for an external controller)");
    if (spec.external())
      throw ScenarioError(where, "is an external controller (command = \"" + spec.command +
                                     "\"); only `cdlab run` can start it");
    throw ScenarioError(
        where + ".kind", registry.kinds().empty()
                             ? "no controller kind \"" + spec.kind + "\" here"
                             : "no built-in controller kind \"" + spec.kind + "\" (built in: " +
                                   [&] {
                                     std::string k;
                                     for (const auto& x : registry.kinds())
                                       k += (k.empty() ? "" : ", ") + x;
                                     return k;
                                   }() +
                                   "); an external one needs command = \"...\"");
  }
  const core::ConstraintSet& cs = s.constraint_set(constraint_set);
  try {
    auto c = registry.make(spec.kind, controller_context(s, name));
    c->set_constraints(cs);
    return c;
  } catch (const core::SettingError& e) {
    throw ScenarioError(where + "." + e.key(), e.problem());
  }
}

void validate_controllers(const core::ControllerRegistry& registry, const Scenario& s) {
  for (const auto& [name, spec] : s.controllers) {
    if (!registry.has(spec.kind) && spec.external()) continue;
    bool used = false;
    for (const auto& arm : s.run.arms)
      for (const auto& c : s.arm_controllers(arm))
        if (c == name) {
          (void)build_controller(registry, s, name, arm.constraint_set);
          used = true;
        }
    if (!used) (void)build_controller(registry, s, name, s.identification.constraint_set);
  }
}

}  // namespace cdlab::config
