#pragma once
// The ActuatorCommand side of every command writer (identifier, controllers): which samples
// it owns, the repeat cache and the hand-over (docs/PROTOCOL.md "Lockstep", "Swaps").
//
//   ownership   this writer's source in a core::OwnershipTimeline (the rule the plant's guard
//               and the orchestrator use too): ACTIVATE at K turns ownership on from sample K,
//               DEACTIVATE at K turns it off from K. A swap A -> B -> A is three switches;
//               nothing is lost or reordered whatever order the Controls arrive in.
//   answering   write(k, u) sends ActuatorCommand{k}; a repeated Profile k gets the same
//               command again (resend), never a second step.
//   hand-over   right after answering k, if k + 1 is not owned, the instance is unregistered
//               so ownership passes at once to the next strongest live writer.
// Nothing allocates per sample: the command sample is sized by reset().

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "cdlab/core/ownership_timeline.hpp"
#include "cdlab/dds/endpoint.hpp"

namespace cdlab::dds {

class CommandWriter {
 public:
  /// Switches kept per run (bounded: a run that swaps more often is refused).
  static constexpr std::size_t kMaxSwitches = core::OwnershipTimeline::kMaxSwitches;

  CommandWriter(Participant& participant, const std::string& controller_id,
                std::int32_t ownership_strength);
  ~CommandWriter();
  CommandWriter(const CommandWriter&) = delete;
  CommandWriter& operator=(const CommandWriter&) = delete;

  /// A new run or arm: ownership off everywhere, nothing answered, the instance given up.
  void reset(const std::string& run_id, int n);
  /// Ownership from sample `at` on (ACTIVATE / IDENTIFY). Throws std::length_error past
  /// kMaxSwitches.
  void activate(unsigned long long at);
  /// No ownership from sample `at` on (DEACTIVATE, STOP). Unregisters at once when the
  /// last answered sample was at - 1 or later.
  void deactivate(unsigned long long at);
  /// Everything off (STOP): no sample owned any more, the instance given up.
  void stop();

  bool owns(unsigned long long k) const { return timeline_.owns(id_, k); }
  /// Owns some sample >= k (active now or later).
  bool owns_from(unsigned long long k) const { return timeline_.owns_from(id_, k); }
  /// Sample k was answered already (a repeated Profile): resend() it.
  bool answered(unsigned long long k) const { return answered_ && last_k_ == k; }
  /// Whether k - 1 was answered by this writer (continuity: no bumpless restart needed).
  bool answered_previous(unsigned long long k) const {
    return answered_ && k > 0 && last_k_ == k - 1;
  }
  void resend();
  /// Sends ActuatorCommand{k, u}; then gives up the instance when k + 1 is not owned.
  void write(unsigned long long k, const Eigen::Ref<const Eigen::VectorXd>& u);
  /// Gives up the instance (no-op when not registered).
  void release();

  std::uint32_t matched_readers() const { return writer_.matched_readers(); }
  const Writer<cdlab_msg_ActuatorCommand>& writer() const { return writer_; }

 private:
  Writer<cdlab_msg_ActuatorCommand> writer_;
  Sample<cdlab_msg_ActuatorCommand> command_;
  std::string id_;
  core::OwnershipTimeline timeline_;  // one source: id_
  bool answered_ = false;
  unsigned long long last_k_ = 0;
  bool registered_ = false;
};

}  // namespace cdlab::dds
