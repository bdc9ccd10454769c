#include "design_collector.hpp"

#include <stdexcept>

#include "cdlab/dds/component.hpp"
#include "cdlab/dds/convert.hpp"
#include "cdlab/orchestrator/report.hpp"

namespace cdlab::orchestrator {

DesignCollector::DesignCollector(dds::Participant& participant, std::string run_id,
                                 RunRecord& record)
    : run_id_(std::move(run_id)),
      record_(record),
      model_topic_(participant),
      design_topic_(participant),
      models_(participant, model_topic_),
      designs_(participant, design_topic_) {}

void DesignCollector::attach(dds::WaitSet& ws, dds_attach_t first) {
  ws.attach(models_.condition(), first);
  ws.attach(designs_.condition(), first + 1);
}

void DesignCollector::drain() {
  while (models_.take_valid(model_msg_)) {
    if (dds::text(model_msg_->run_id) != run_id_) continue;
    try {
      model_ = dds::from_message(*model_msg_);
      true_gains_ = dds::view(model_msg_->true_gains);
    } catch (const std::exception& e) {
      throw std::runtime_error("component identifier published an unusable model (version " +
                               std::to_string(model_msg_->version) + "): " + e.what());
    }
    record_.model(model_msg_->version, model_json(*model_).dump());
  }
  while (designs_.take_valid(design_msg_)) {
    if (dds::text(design_msg_->run_id) != run_id_) continue;
    const std::string instance(dds::text(design_msg_->component));
    ReceivedDesign d;
    d.kind = std::string(dds::text(design_msg_->kind));
    d.model_version = design_msg_->model_version;
    d.unchanged = design_msg_->unchanged;
    try {
      d.report = dds::from_message(*design_msg_);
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
