#pragma once
// Maps each generated IDL type to its topic name, descriptor and QoS kind, so readers and
// writers are created from the type alone.

#include "cdlab.h"
#include "cdlab/dds/qos.hpp"

namespace cdlab::dds {

template <class T>
struct TopicTraits;

#define CDLAB_TOPIC(Type, Name, Kind)                                          \
  template <>                                                                  \
  struct TopicTraits<Type> {                                                   \
    static constexpr const char* name = Name;                                  \
    static constexpr TopicKind kind = Kind;                                    \
    static const dds_topic_descriptor_t* descriptor() { return &Type##_desc; } \
  }

CDLAB_TOPIC(cdlab_msg_Profile, "cdlab_Profile", TopicKind::profile);
CDLAB_TOPIC(cdlab_msg_ActuatorCommand, "cdlab_ActuatorCommand", TopicKind::command);
CDLAB_TOPIC(cdlab_msg_AppliedInput, "cdlab_AppliedInput", TopicKind::applied);
CDLAB_TOPIC(cdlab_msg_ProcessModel, "cdlab_ProcessModel", TopicKind::model);
CDLAB_TOPIC(cdlab_msg_Control, "cdlab_Control", TopicKind::control);
CDLAB_TOPIC(cdlab_msg_Status, "cdlab_Status", TopicKind::status);
CDLAB_TOPIC(cdlab_msg_ControllerDesign, "cdlab_ControllerDesign", TopicKind::design);
CDLAB_TOPIC(cdlab_msg_CommandRefusal, "cdlab_CommandRefusal", TopicKind::refusal);

#undef CDLAB_TOPIC

/// Display topics (docs/PROTOCOL.md "Display topics"): the orchestrator relays a decimated
/// copy of the run's Profiles and AppliedInputs (about 20 per second) and its latest RESET
/// for displays such as `cdlab dashboard`, which then match none of the plant's writers and
/// cost the loop nothing. Same types as the topics they copy; QoS: qos.hpp display_*.
inline constexpr const char* kDisplayProfileTopic = "cdlab_DisplayProfile";
inline constexpr const char* kDisplayAppliedTopic = "cdlab_DisplayAppliedInput";
inline constexpr const char* kDisplayResetTopic = "cdlab_DisplayReset";

}  // namespace cdlab::dds
