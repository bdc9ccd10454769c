#pragma once
// The models and designs of the run (docs/PROTOCOL.md "Identification and designs"): the
// latest ProcessModel the identifier published for the run (each new version also goes into
// the run record) and the latest ControllerDesign of every controller instance.

#include <Eigen/Dense>
#include <map>
#include <optional>
#include <string>

#include "cdlab/core/design_report.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/record/run_record.hpp"

namespace cdlab::orchestrator {

struct ReceivedDesign {
  std::string kind;                 ///< the controller's kind
  unsigned long model_version = 0;  ///< the ProcessModel version it was designed for
  bool unchanged = false;           ///< no redesign: the model's content was the one in force
  std::string arm;                  ///< the arm of the RESET it followed
  std::string model;                ///< "identified", or "true" (an oracle arm's design)
  core::DesignReport report;
};

class DesignCollector {
 public:
  DesignCollector(dds::Participant& participant, std::string run_id, RunRecord& record);

  /// Wakes `ws` on ProcessModel and ControllerDesign (tokens `first`, `first` + 1).
  void attach(dds::WaitSet& ws, dds_attach_t first) {
    ws.attach_each(first, {models_.condition(), designs_.condition()});
  }

  /// Takes what arrived. Throws std::runtime_error naming the component when a model or a
  /// design of the run cannot be read.
  void drain();

  /// The latest model of the run.
  const std::optional<core::ProcessModel>& model() const { return model_; }
  /// The true gains the identifier sent with the latest model (empty when unknown).
  const Eigen::VectorXd& true_gains() const { return true_gains_; }
  /// The latest design of `instance` (of any arm and model: callers check arm and model), or
  /// nullptr.
  const ReceivedDesign* design(const std::string& instance) const;

 private:
  std::string run_id_;
  RunRecord& record_;
  dds::Subscription<cdlab_msg_ProcessModel> models_;
  dds::Subscription<cdlab_msg_ControllerDesign> designs_;
  std::optional<core::ProcessModel> model_;
  Eigen::VectorXd true_gains_;
  std::map<std::string, ReceivedDesign> designs_by_instance_;
};

}  // namespace cdlab::orchestrator
