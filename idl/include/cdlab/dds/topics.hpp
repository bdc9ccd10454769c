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

}  // namespace cdlab::dds
