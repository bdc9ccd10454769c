#pragma once
// The QoS of every cdlab topic, defined here and nowhere else (docs/DESIGN.md §2). Only standard
// DDS policies, so other vendors' stacks interoperate:
//   Profile, AppliedInput  reliable, keep-all (bounded), volatile: recorders see every sample
//   ActuatorCommand        reliable, keep-last 4, EXCLUSIVE ownership, automatic liveliness
//                          with a lease of kCommandLeaseMs, so a dead controller loses
//                          ownership within that lease
//   ProcessModel           reliable, keep-last 1, TRANSIENT_LOCAL: late joiners get the model
//   Control                reliable, keep-last 64, TRANSIENT_LOCAL: a component that stalled
//                          past the participant lease and was matched again gets the
//                          Controls it missed (qos.cpp)
//   Status                 reliable, keep-last 16 per component, TRANSIENT_LOCAL (a late
//                          orchestrator sees who is up); writers offer automatic liveliness
//                          with a lease of kStatusLeaseMs, so a process that dies loses its
//                          Status instance (NOT_ALIVE) within that lease
//   CommandRefusal         reliable, keep-last 1 per (run, arm, source), TRANSIENT_LOCAL
// Runs are isolated by domain id and by a partition named after the run group.

#include <dds/dds.h>

#include <cstdint>
#include <memory>
#include <string>

namespace cdlab::dds {

enum class TopicKind { profile, command, applied, model, control, status, design, refusal };

/// Liveliness lease of command writers, milliseconds: a dead owner loses the command instance
/// to its hot standby within it. 200 ms, so that in real time the whole gap (lease, the plant's
/// next tick and the standby's answer: up to two periods of 50 ms) stays within the 300 ms
/// the failover requirement allows; measured 350 ms with a 300 ms lease.
inline constexpr int kCommandLeaseMs = 200;
/// Liveliness lease of Status writers, milliseconds: how soon the orchestrator learns that an
/// attached component died, and a component that its orchestrator died.
inline constexpr int kStatusLeaseMs = 250;
/// Default grace after a Status lease lapse before the orchestrator calls an attached
/// component gone (--liveliness-grace of cdlab): a death is seen within kStatusLeaseMs + this,
/// about 0.45 s; a stall of up to about 0.35 s is forgiven (liveliness_watch.hpp).
inline constexpr int kPeerLapseGraceMs = 200;
/// Default grace before a component calls its orchestrator gone and stops (--liveliness-grace
/// of a component): idle within about 0.65-1 s.
inline constexpr int kOrchestratorLapseGraceMs = 400;

/// Owning wrapper of a dds_qos_t (movable, not copyable; nullptr once moved from).
class Qos {
 public:
  Qos();
  dds_qos_t* get() const { return qos_.get(); }

 private:
  struct Delete {
    void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
  };
  std::unique_ptr<dds_qos_t, Delete> qos_;
};

Qos topic_qos(TopicKind kind);
/// Writer QoS; `ownership_strength` matters for ActuatorCommand only.
Qos writer_qos(TopicKind kind, std::int32_t ownership_strength = 0);
Qos reader_qos(TopicKind kind);
/// reader_qos(kind) with keep-all history: a tap that must see every sample however late it
/// takes them (the tests' command tap; the kind's readers keep only the last few).
Qos keep_all_reader_qos(TopicKind kind);

/// The display topics (topics.hpp, docs/PROTOCOL.md "Display topics"). Data (Profile and
/// AppliedInput, decimated by the orchestrator): best-effort and keep-last on both sides, so a
/// display that falls behind loses frames and never holds the orchestrator's writer back; the
/// reader keeps `reader_depth` of them. The RESET relay: reliable, transient-local, keep-last 1
/// per run, so a display that joins mid-run gets the scenario and the arm at once.
Qos display_data_writer_qos();
Qos display_data_reader_qos(std::int32_t reader_depth);
Qos display_reset_qos();
/// Publisher / subscriber QoS placing the entities in one partition (run isolation).
Qos partition_qos(const std::string& partition);

}  // namespace cdlab::dds
