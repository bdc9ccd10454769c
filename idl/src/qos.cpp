#include "cdlab/dds/qos.hpp"

#include <new>
#include <utility>

namespace cdlab::dds {

Qos::Qos() : qos_(dds_create_qos()) {
  if (qos_ == nullptr) throw std::bad_alloc();
}
Qos::~Qos() {
  if (qos_ != nullptr) dds_delete_qos(qos_);
}
Qos::Qos(Qos&& other) noexcept : qos_(std::exchange(other.qos_, nullptr)) {}
Qos& Qos::operator=(Qos&& other) noexcept {
  if (this != &other) {
    if (qos_ != nullptr) dds_delete_qos(qos_);
    qos_ = std::exchange(other.qos_, nullptr);
  }
  return *this;
}

namespace {

// Keep-all histories are bounded so a stalled reader cannot exhaust memory; a writer then
// blocks up to max_blocking_time (reliability), which is flow control, not loss.
constexpr int kKeepAllMaxSamples = 4096;

void common(dds_qos_t* q, TopicKind kind) {
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  switch (kind) {
    case TopicKind::profile:
    case TopicKind::applied:
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      dds_qset_resource_limits(q, kKeepAllMaxSamples, DDS_LENGTH_UNLIMITED,
                               DDS_LENGTH_UNLIMITED);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      break;
    case TopicKind::command:
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 4);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_ownership(q, DDS_OWNERSHIP_EXCLUSIVE);
      break;
    case TopicKind::model:
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
    case TopicKind::control:
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      break;
    case TopicKind::status:
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 16);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
    case TopicKind::design:
      // The design in force per (run, controller): late joiners get it.
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
  }
}

}  // namespace

Qos topic_qos(TopicKind kind) {
  Qos q;
  common(q.get(), kind);
  return q;
}

Qos writer_qos(TopicKind kind, std::int32_t ownership_strength) {
  Qos q;
  common(q.get(), kind);
  if (kind == TopicKind::command) {
    dds_qset_ownership_strength(q.get(), ownership_strength);
    dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(kCommandLeaseMs));
  }
  return q;
}

Qos reader_qos(TopicKind kind) {
  Qos q;
  common(q.get(), kind);
  if (kind == TopicKind::command) {
    // Requested lease must be >= offered (request/offered); equal is the tightest that
    // still matches every cdlab command writer.
    dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(kCommandLeaseMs));
  }
  return q;
}

Qos partition_qos(const std::string& partition) {
  Qos q;
  const char* names[] = {partition.c_str()};
  dds_qset_partition(q.get(), 1, names);
  return q;
}

}  // namespace cdlab::dds
