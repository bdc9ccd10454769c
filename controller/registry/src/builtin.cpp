#include "cdlab/controllers/builtin.hpp"

#include "cdlab/loopshaping/loopshaping_controller.hpp"
#include "cdlab/loopshaping/settings.hpp"
#include "cdlab/qpf/qpf_controller.hpp"
#include "cdlab/qpf/settings.hpp"
#include "cdlab/svd/settings.hpp"
#include "cdlab/svd/svd_controller.hpp"

namespace cdlab::controllers {

const core::ControllerRegistry& builtin_controllers() {
  static const core::ControllerRegistry registry = [] {
    core::ControllerRegistry r;
    r.add("svd", "SVD controller: robust IMC-PID on the directions whose gain sign is known",
          core::ControllerRegistry::factory_of<svd::SvdController>(), svd::settings_keys());
    r.add("qpf", "quadratic-penalty-function controller with move filter (industrial)",
          core::ControllerRegistry::factory_of<qpf::QpfController>(), qpf::settings_keys());
    r.add("loopshaping", "spatial-frequency loop shaping: spatial filter times temporal PI",
          core::ControllerRegistry::factory_of<loopshaping::LoopShapingController>(),
          loopshaping::settings_keys());
    return r;
  }();
  return registry;
}

}  // namespace cdlab::controllers
