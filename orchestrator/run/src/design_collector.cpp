#include "design_collector.hpp"

#include <stdexcept>
#include <string_view>

#include "cdlab/config/scenario.hpp"

#include "cdlab/dds/component.hpp"
#include "cdlab/dds/convert.hpp"
#include "cdlab/record/json_codecs.hpp"

namespace cdlab::orchestrator {

DesignCollector::DesignCollector(dds::Participant& participant, std::string run_id,
                                 RunRecord& record)
    : run_id_(std::move(run_id)), record_(record), models_(participant), designs_(participant) {}

void DesignCollector::drain() {
  while (models_.take()) {
    const cdlab_msg_ProcessModel& msg = models_.sample();
    if (dds::text(msg.run_id) != run_id_) continue;
    try {
      model_ = dds::from_message(msg);
      true_gains_ = dds::view(msg.true_gains);
    } catch (const std::exception& e) {
      throw std::runtime_error("component identifier published an unusable model (version " +
                               std::to_string(msg.version) + "): " + e.what());
    }
    record_.model(msg.version, model_json(*model_).dump());
  }
  while (designs_.take()) {
    const cdlab_msg_ControllerDesign& msg = designs_.sample();
    if (dds::text(msg.run_id) != run_id_) continue;
    const std::string instance(dds::text(msg.component_id));
    ReceivedDesign d;
    d.kind = std::string(dds::text(msg.kind));
    d.model_version = msg.model_version;
    d.unchanged = msg.unchanged;
    // Names of at most a scenario name's length; anything longer matches no arm anyway.
    const std::string_view arm = dds::text(msg.arm), model = dds::text(msg.model);
    if (arm.size() <= config::limits::kMaxNameLength) d.arm = std::string(arm);
    if (model == "identified" || model == "true") d.model = std::string(model);
    try {
      d.report = dds::from_message(msg);
    } catch (const std::exception& e) {
      throw std::runtime_error("component " + instance +
                               " published an unusable design: " + e.what());
    }
    designs_by_instance_[instance] = std::move(d);
  }
}

const ReceivedDesign* DesignCollector::design(const std::string& instance) const {
  const auto it = designs_by_instance_.find(instance);
  return it == designs_by_instance_.end() ? nullptr : &it->second;
}

}  // namespace cdlab::orchestrator
