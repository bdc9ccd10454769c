#include "cdlab/dds/qos.hpp"

#include <cstddef>
#include <iterator>
#include <new>

namespace cdlab::dds {

Qos::Qos() : qos_(dds_create_qos()) {
  if (!qos_) throw std::bad_alloc();
}

namespace {

// Keep-all histories are bounded so a stalled reader cannot exhaust memory; a writer then
// blocks up to max_blocking_time (reliability), which is flow control, not loss.
constexpr int kKeepAllMaxSamples = 4096;

/// History and durability of a topic (qos.hpp lists them with the reasons).
struct TopicPolicy {
  TopicKind kind;
  dds_history_kind_t history;
  std::int32_t depth;  ///< keep-last depth (0 with keep-all)
  dds_durability_kind_t durability;
};

/// In TopicKind order. The design in force per (run, controller) is transient-local, like the
/// model: late joiners get it. Control is transient-local too: a process that stalls for longer
/// than the participant lease (1 s) is dropped by its peers and matched again when it is back,
/// and a volatile writer would give the re-matched reader nothing it sent meanwhile (a RESET
/// during the stall was never answered); the writer's history (the last 64 per run) reaches it
/// instead, and the components' (run, seq) check drops what they had handled already.
constexpr TopicPolicy kPolicies[] = {
    {TopicKind::profile, DDS_HISTORY_KEEP_ALL, 0, DDS_DURABILITY_VOLATILE},
    {TopicKind::command, DDS_HISTORY_KEEP_LAST, 4, DDS_DURABILITY_VOLATILE},
    {TopicKind::applied, DDS_HISTORY_KEEP_ALL, 0, DDS_DURABILITY_VOLATILE},
    {TopicKind::model, DDS_HISTORY_KEEP_LAST, 1, DDS_DURABILITY_TRANSIENT_LOCAL},
    {TopicKind::control, DDS_HISTORY_KEEP_LAST, 64, DDS_DURABILITY_TRANSIENT_LOCAL},
    {TopicKind::status, DDS_HISTORY_KEEP_LAST, 16, DDS_DURABILITY_TRANSIENT_LOCAL},
    {TopicKind::design, DDS_HISTORY_KEEP_LAST, 1, DDS_DURABILITY_TRANSIENT_LOCAL},
    {TopicKind::refusal, DDS_HISTORY_KEEP_LAST, 1, DDS_DURABILITY_TRANSIENT_LOCAL},
};

constexpr bool in_kind_order() {
  for (std::size_t i = 0; i < std::size(kPolicies); ++i)
    if (static_cast<std::size_t>(kPolicies[i].kind) != i) return false;
  return true;
}
static_assert(std::size(kPolicies) == static_cast<std::size_t>(TopicKind::refusal) + 1 &&
                  in_kind_order(),
              "one TopicPolicy per TopicKind, in enum order");

void common(dds_qos_t* q, TopicKind kind) {
  const TopicPolicy& p = kPolicies[static_cast<std::size_t>(kind)];
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  dds_qset_history(q, p.history, p.depth);
  if (p.history == DDS_HISTORY_KEEP_ALL)
    dds_qset_resource_limits(q, kKeepAllMaxSamples, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  dds_qset_durability(q, p.durability);
  if (kind == TopicKind::command) dds_qset_ownership(q, DDS_OWNERSHIP_EXCLUSIVE);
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
  // Readers of Status keep the default (infinite) requested lease, so a Status writer of any
  // lease matches; they still see a cdlab writer's instance go NOT_ALIVE when its lease lapses.
  if (kind == TopicKind::status)
    dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(kStatusLeaseMs));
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

Qos keep_all_reader_qos(TopicKind kind) {
  Qos q = reader_qos(kind);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, 0);
  return q;
}

Qos display_data_writer_qos() {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  return q;
}

Qos display_data_reader_qos(std::int32_t reader_depth) {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, reader_depth);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  return q;
}

Qos display_reset_qos() {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  return q;
}

Qos partition_qos(const std::string& partition) {
  Qos q;
  const char* names[] = {partition.c_str()};
  dds_qset_partition(q.get(), 1, names);
  return q;
}

}  // namespace cdlab::dds
