#pragma once
// Conversions between IDL messages and library types (the only place that knows both).

#include "cdlab.h"
#include "cdlab/core/design_report.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/dds/sample.hpp"

namespace cdlab::dds {

/// Library model -> message (run_id and true_gains are set by the caller).
void to_message(const core::ProcessModel& model, cdlab_msg_ProcessModel& msg);
/// Message -> library model; throws std::invalid_argument naming the field when the message
/// is inconsistent (lengths, non-finite values), so a node can report a fault and stay up.
core::ProcessModel from_message(const cdlab_msg_ProcessModel& msg);

/// Design facts -> message (the caller sets run_id, component, kind, model_version,
/// unchanged). Replaces the facts the message held.
void to_message(const core::DesignReport& report, cdlab_msg_ControllerDesign& msg);
/// Message -> design facts; throws std::invalid_argument for more than kMaxDesignFacts facts
/// or kMaxDesignValues values per fact (any participant can publish).
core::DesignReport from_message(const cdlab_msg_ControllerDesign& msg);
inline constexpr std::uint32_t kMaxDesignFacts = 64;
inline constexpr std::uint32_t kMaxDesignValues = 100000;

}  // namespace cdlab::dds
