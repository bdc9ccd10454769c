#pragma once
// What every phase of a run waits on: one wait set over the orchestrator's readers, drained
// by pump(), with the supervision that turns a lost component into an error naming it (a
// child that exited, seen by waitpid on every pump, at least every 100 ms; a component whose
// heartbeat of this run says "fault"; with --attach, a component whose Status instance went
// NOT_ALIVE (liveliness lease dds::kStatusLeaseMs) or stopped for heartbeat_timeout),
// SIGINT/SIGTERM, and the Control round trips (send, wait for the READY of each component
// addressed, answer_timeout).

#include <signal.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/participant.hpp"
#include "cdlab/dds/signals.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/process/child_process.hpp"
#include "cdlab/record/run_record.hpp"
#include "cdlab/run/run_options.hpp"
#include "control_channel.hpp"
#include "design_collector.hpp"
#include "display_relay.hpp"
#include "sample_joiner.hpp"

namespace cdlab::orchestrator {

/// SIGINT/SIGTERM end the run: while a dds::StopSignals exists, pump() throws "interrupted"
/// after a signal.
class RunLoop {
 public:
  RunLoop(const config::Scenario& s, const RunOptions& o, std::string run_id, RunRecord& record);
  ~RunLoop();
  RunLoop(const RunLoop&) = delete;
  RunLoop& operator=(const RunLoop&) = delete;

  const config::Scenario& scenario() const { return s_; }
  const RunOptions& options() const { return o_; }
  /// The component ids of the run (plant, identifier, controller instances).
  const std::vector<std::string>& components() const { return components_; }
  ControlChannel& control() { return control_; }
  const dds::Participant& participant() const { return participant_; }
  SampleJoiner& samples() { return samples_; }
  DesignCollector& designs() { return designs_; }

  /// Starts every component as a child process (not with --attach); logs in <out>/logs.
  void start_children();
  bool has_children() const { return !children_.empty(); }
  /// From now on a component whose Status stops for heartbeat_timeout fails the run (--attach
  /// only; children are watched as processes).
  void watch_heartbeats() { watch_heartbeats_ = true; }
  /// No more supervision (children may exit, signals no longer interrupt): the end of a run
  /// and the cleanup after an error.
  void stop_supervising() { supervising_ = false; }

  /// Waits up to `wait` for data, takes everything that arrived, publishes the orchestrator's
  /// heartbeat when due, then checks the supervision (throws std::runtime_error naming the
  /// component, or "interrupted").
  void pump(std::chrono::milliseconds wait);

  unsigned long long send(const Command& c) { return control_.send(c); }
  /// Waits until every component of `who` answered Control `seq` or `timeout` passed; the
  /// answers that came are put into `replies`. Returns the components that did not answer.
  std::vector<std::string> collect(unsigned long long seq, const std::vector<std::string>& who,
                                   core::Timeout timeout, std::map<std::string, Reply>& replies);
  /// collect() with answer_timeout; throws naming the component that refused `what` (with its
  /// detail) or the ones that did not answer.
  void await(unsigned long long seq, const std::vector<std::string>& who, const std::string& what);
  /// The answer of one component to `seq` (READY or FAULT); throws when none comes within
  /// answer_timeout.
  Reply await_reply(unsigned long long seq, const std::string& component, const std::string& what);
  /// send() then await().
  void call(const Command& c, const std::vector<std::string>& who, const std::string& what);

  /// The components known to be gone: children that exited, components whose Status
  /// instance is NOT_ALIVE.
  std::vector<std::string> lost_components();

  /// While an arm runs with a hot standby: the death of the child `owner` is a failover (event
  /// "failover", the orchestrator's Status says so), not an error. Empty: no cover.
  void cover(const std::string& owner, const std::string& standby) {
    covered_owner_ = owner;
    covered_standby_ = standby;
  }
  /// The components whose death was a failover, in order.
  const std::vector<std::string>& failovers() const { return failovers_; }
  /// The plant's last sample when each failover was seen (same order).
  const std::vector<long long>& failover_samples() const { return failover_k_; }
  /// The plant's command-guard tallies received so far (CommandRefusal of this run, one per
  /// (arm, source), at most kMaxRefusals; docs/PROTOCOL.md "Command guard").
  const std::vector<RefusedCommands>& refusals() const { return refusals_; }

  /// Waits until the children exit (after SHUTDOWN); stops those still running after
  /// `timeout`. Returns the ids of those that had to be stopped.
  std::vector<std::string> wait_children_exit(core::Timeout timeout);

  /// An event of the run at the current sample of the current phase.
  void event(const std::string& kind, const std::string& detail);
  /// An event of the run at sample k of phase `phase`.
  void record_event(const std::string& phase, long long k, double t, const std::string& kind,
                    const std::string& detail) {
    record_.event(phase, k, t, kind, detail);
  }
  /// The run record, for the rows the report is made of (result_model, design, arm, ...).
  RunRecord& record() { return record_; }
  /// A row of the run record's table `published`.
  void record_published(const std::string& phase, const std::string& component,
                        const std::string& topic, unsigned long long count) {
    record_.published(phase, component, topic, count);
  }

 private:
  void supervise();
  void drain_refusals();

  const config::Scenario& s_;
  RunOptions o_;
  std::vector<std::string> components_;
  RunRecord& record_;
  // Declared before the DDS entities, so the children exit (SIGTERM in ~RunLoop) while this
  // process's writers linger on their way out, not after.
  std::vector<ChildProcess> children_;
  dds::Participant participant_;
  dds::WaitSet ws_;
  DisplayRelay display_;  ///< the display topics: before the channel and joiner that feed it
  ControlChannel control_;
  SampleJoiner samples_;
  DesignCollector designs_;
  bool watch_heartbeats_ = false;
  bool supervising_ = true;
  bool failed_over(const std::string& name, int code);
  std::string covered_owner_, covered_standby_;
  std::vector<std::string> failovers_;
  std::vector<long long> failover_k_;
  dds::Subscription<cdlab_msg_CommandRefusal> refusals_in_;
  std::vector<RefusedCommands> refusals_;
};

}  // namespace cdlab::orchestrator
