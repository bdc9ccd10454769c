#pragma once
// What every cdlab node shares: its participant, the Control reader, the Status writer with
// heartbeats, and a clean stop on SIGINT/SIGTERM. A node catches errors at its boundary,
// publishes them as a STATUS_FAULT and stays up (ros2_control's deactivate-on-failure).
//
// Control protocol (docs/PROTOCOL.md): RESET(scenario, seed, arm) -> every component forgets
// its state and answers READY; ACTIVATE(target, at_sample) -> `target` owns the commands from
// that sample on and every other command writer stops and unregisters; ACTIVATE with target
// "plant" starts the plant's clock; SHUTDOWN(target or "*") -> exit 0.

#include <atomic>
#include <chrono>
#include <string>

#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"

namespace cdlab::dds {

/// Wait-set tokens used by nodes.
enum NodeToken : dds_attach_t { kTokenWake = 0, kTokenControl = 1, kTokenData = 2, kTokenModel = 3 };

class Node {
 public:
  /// `component` is this node's id on Status ("plant", "svd", ...).
  Node(std::string component, const DdsOptions& options);
  virtual ~Node() = default;

  const std::string& component() const { return component_; }
  Participant& participant() { return participant_; }
  WaitSet& waitset() { return waitset_; }
  Reader<cdlab_msg_Control>& control() { return control_reader_; }

  /// Publishes a Status sample.
  void status(cdlab_msg_StatusKind kind, const std::string& state, const std::string& detail,
              unsigned long long control_seq = 0, unsigned long long k = 0);
  void fault(const std::string& detail, unsigned long long control_seq = 0) {
    status(cdlab_msg_STATUS_FAULT, "fault", detail, control_seq, k_);
  }
  /// Heartbeat if the last one is older than the heartbeat period (500 ms).
  void heartbeat_if_due(const std::string& state);

  void set_run_id(const std::string& run_id) { run_id_ = run_id; }
  const std::string& run_id() const { return run_id_; }
  void set_sample(unsigned long long k) { k_ = k; }

  /// True once SIGINT/SIGTERM arrived or SHUTDOWN was received.
  static bool stop_requested();
  static void request_stop();
  /// Installs SIGINT/SIGTERM handlers that request a stop and wake every node's wait set.
  void install_signal_handlers();

  /// Does a Control message target this component ("*" or its id)?
  bool targets_me(const cdlab_msg_Control& c) const;

 private:
  std::string component_;
  Participant participant_;
  Topic<cdlab_msg_Control> control_topic_;
  Topic<cdlab_msg_Status> status_topic_;
  Reader<cdlab_msg_Control> control_reader_;
  Writer<cdlab_msg_Status> status_writer_;
  WaitSet waitset_;
  Sample<cdlab_msg_Status> status_sample_;
  std::string run_id_;
  unsigned long long k_ = 0;
  std::chrono::steady_clock::time_point last_heartbeat_{};
};

}  // namespace cdlab::dds
