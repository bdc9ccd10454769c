#pragma once
// The controller SDK's entry point (docs/SDK.md): a controller becomes a full DDS
// participant of a cdlab run, with the same flags, Control handling and swaps as
// the shipped ones, by implementing core::ControllerCore and calling one function:
//
//   #include <cdlab/sdk/controller_node.hpp>
//   class MyController : public cdlab::core::ControllerCore {
//    public:
//     static constexpr const char* kKind = "my-controller";
//     static cdlab::core::KeyDecls settings_keys();  // optional: its settings, declared
//     explicit MyController(const cdlab::core::ControllerContext& ctx);
//     ...
//   };
//   int main(int argc, char** argv) {
//     return cdlab::sdk::run_controller_node<MyController>(argc, argv);
//   }
//
// What the node does with the controller (docs/PROTOCOL.md): on RESET it reads the scenario
// from the Control, builds the controller from [controllers.ID] (kind must match), gives it
// the arm's constraint set and the run's model when one is known; on every new ProcessModel
// it calls set_model() and publishes design_report() on ControllerDesign; on ACTIVATE at K it
// owns the commands from sample K and starts the controller bumplessly from that Profile's
// u_applied; per Profile it calls step() and writes the ActuatorCommand. A throw in any call
// becomes a Status FAULT naming the call; the node stays up.
//
// Flags: --id (component id = the scenario's [controllers.ID]; default the kind), --strength
// (ownership strength; default 10), --check-scenario FILE (validate [controllers.ID] of that
// scenario with this controller and exit: 0 valid, 2 not), --settings-schema and
// --settings-doc (the JSON Schema and the reference of its [controllers.ID] table, from its
// declared settings, and exit), --timeline FILE (a benchmarking
// aid: the instants of each lockstep sample, written at exit; bench/README.md), the DDS
// options of every cdlab executable (--domain, --partition, --dds-interface, --dds-peer,
// --dds-config). Exit codes:
// 0 on SHUTDOWN or SIGINT/SIGTERM, 1 when DDS fails, 2 on a bad option.

#include <string>

#include "cdlab/core/controller.hpp"

namespace cdlab::sdk {

/// Serves the kinds of `registry` (--controller KIND picks one when it holds several).
/// `program` names the executable in --help and messages.
int run_controller_node(int argc, char** argv, const core::ControllerRegistry& registry,
                        const std::string& program);

/// Serves the one kind T (T::kKind; T constructible from a core::ControllerContext). When T
/// declares its settings (static core::KeyDecls settings_keys(), docs/SDK.md), the registry
/// holds them: --settings-schema and --settings-doc print them.
template <class T>
int run_controller_node(int argc, char** argv) {
  core::ControllerRegistry registry;
  if constexpr (requires { core::KeyDecls{T::settings_keys()}; })
    registry.add(T::kKind, "", core::ControllerRegistry::factory_of<T>(), T::settings_keys());
  else
    registry.add(T::kKind, "", core::ControllerRegistry::factory_of<T>());
  return run_controller_node(argc, argv, registry, std::string("cdlab controller ") + T::kKind);
}

}  // namespace cdlab::sdk
