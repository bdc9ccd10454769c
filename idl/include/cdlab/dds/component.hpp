#pragma once
// The lifecycle every cdlab component shares (docs/PROTOCOL.md): the wait-set loop, the
// error policy, Control handling and heartbeats. A node only overrides hooks.
//
//   loop       wait for Control, the node's own readers or the wait budget; then
//              Control samples -> hooks, on_wake() (the node drains its readers and runs
//              its timers), a heartbeat every 500 ms.
//   Control    only samples whose target is this id or "*"; a repeated (run_id, seq) is
//              answered again with the first answer and not executed twice, an older one
//              is dropped; RESET takes the Control's run id (a RESET the node refuses
//              changes nothing: the run id and bookkeeping are put back, the FAULT answer
//              carries the refused RESET's run id); any other verb of another run
//              is refused (target = this id) or ignored (target "*"); SHUTDOWN ends run().
//              Each verb calls its hook; the hook's Answer becomes Status READY or FAULT
//              with control_seq = the Control's seq. A verb the node does not implement is
//              refused when addressed to it alone and answered READY "nothing to do" when
//              addressed to "*".
//   errors     an exception in a hook becomes Status FAULT "<call>: <what>" (the component
//              is Status.component_id) and the node stays up (ros2_control's
//              deactivate-on-failure); DDS calls that keep failing (20 loop iterations in
//              a row) end run() with exit code 1.
//   orchestrator   the component reads the Status of "orchestrator": once it has seen the
//              orchestrator of its run (its Status with that run id), and that Status
//              instance goes NOT_ALIVE (every orchestrator's writer lost its liveliness lease,
//              kStatusLeaseMs, or was deleted) or the liveliness of the writer of its latest
//              Status lapses (a listener: Cyclone does not always mark the instance at
//              once) before a STOP of the run came, it runs
//              on_stop() as if STOP had come and says so with Status INFO: an attached
//              component whose orchestrator was killed is idle, ready for the next run.

#include <array>
#include <atomic>
#include <chrono>
#include <optional>
#include <string>

#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/liveliness_watch.hpp"
#include "cdlab/dds/waitset.hpp"

namespace cdlab::dds {

/// The answer to a Control command.
struct Answer {
  enum class Kind { ready, refused, unsupported };
  Kind kind = Kind::ready;
  std::string detail;
  static Answer ready(std::string detail = {}) { return {Kind::ready, std::move(detail)}; }
  static Answer refuse(std::string detail) { return {Kind::refused, std::move(detail)}; }
  /// The component has nothing to do with this verb (the default of every hook).
  static Answer unsupported() { return {Kind::unsupported, {}}; }
};

/// "RESET", "ACTIVATE", ...
const char* verb_name(cdlab_msg_ControlCommand verb);

/// A null-safe view of an IDL string.
inline std::string_view text(const char* s) {
  return s != nullptr ? std::string_view(s) : std::string_view();
}

class Component {
 public:
  /// `id` is the component id on Status ("plant", "svd", ...).
  Component(std::string id, const DdsOptions& options);
  virtual ~Component();
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;

  const std::string& id() const { return id_; }
  Participant& participant() { return participant_; }
  const std::string& run_id() const { return run_id_; }

  /// Runs the loop until SHUTDOWN or SIGINT/SIGTERM (0), or until DDS keeps failing (1).
  int run();

  /// True once SIGINT/SIGTERM arrived or SHUTDOWN was received (any component).
  static bool stop_requested();
  static void request_stop();

 protected:
  // ------------------------------------------------------------------ hooks
  /// The state word on heartbeats (docs/PROTOCOL.md lists every word).
  virtual std::string state() const = 0;
  /// RESET: run_id() is already the Control's run id. A node that refuses the RESET (a
  /// refusal or an exception) must not have changed its state: it checks everything (the
  /// scenario parsed, the new arm built) before it commits; the component then goes back to
  /// the run it was in and answers FAULT with the RESET's run id.
  virtual Answer on_reset(const cdlab_msg_Control& c) = 0;
  virtual Answer on_identify(const cdlab_msg_Control&) { return Answer::unsupported(); }
  virtual Answer on_activate(const cdlab_msg_Control&) { return Answer::unsupported(); }
  virtual Answer on_deactivate(const cdlab_msg_Control&) { return Answer::unsupported(); }
  virtual Answer on_start(const cdlab_msg_Control&) { return Answer::unsupported(); }
  virtual Answer on_pause(const cdlab_msg_Control&) { return Answer::unsupported(); }
  virtual Answer on_resume(const cdlab_msg_Control&) { return Answer::unsupported(); }
  virtual Answer on_open_loop(const cdlab_msg_Control&) { return Answer::unsupported(); }
  virtual Answer on_set_constraints(const cdlab_msg_Control&) { return Answer::unsupported(); }
  /// STOP: back to idle or standby, nothing written any more. Default: nothing to do.
  virtual Answer on_stop(const cdlab_msg_Control&) { return Answer::ready("nothing to stop"); }
  /// SHUTDOWN or a signal: release what the node holds (called once, before run() returns).
  virtual void on_shutdown() {}
  /// After every wake-up: drain the node's readers, run its timers.
  virtual void on_wake() {}
  /// The longest the loop may sleep now (timers of the node); at most 100 ms is used.
  virtual std::chrono::nanoseconds wait_budget() const { return std::chrono::milliseconds(100); }

  // ------------------------------------------------------------------ services
  WaitSet& waitset() { return waitset_; }
  /// Wake the loop when `condition` triggers (a reader's condition()).
  void attach(dds_entity_t condition);
  /// `run_id`: the Status's run id when not ours (the answer to a refused RESET).
  void status(cdlab_msg_StatusKind kind, const std::string& state, const std::string& detail,
              unsigned long long control_seq = 0, const std::string* run_id = nullptr);
  /// Status FAULT (state "fault") with the current sample; also printed on stderr.
  void fault(const std::string& detail, unsigned long long control_seq = 0);
  void info(const std::string& detail) { status(cdlab_msg_STATUS_INFO, state(), detail); }
  /// Reports `writer`'s samples since the last RESET on every Status (Status.published), so
  /// an observer can tell a loss from a short run. At most kMaxPublished writers; the writer
  /// must outlive the component's loop.
  template <class T>
  void count_published(const Writer<T>& writer) {
    count_published(TopicTraits<T>::name, writer.written(), writer.get());
  }
  static constexpr std::size_t kMaxPublished = 8;  // the IDL bound of Status.published
  void set_sample(unsigned long long k) { k_ = k; }
  /// Takes a run id as a RESET would (a component armed from its command line).
  void adopt_run(const std::string& run_id) { run_id_ = run_id; }
  unsigned long long sample() const { return k_; }

  /// The error policy for a call outside Control handling: an exception becomes a FAULT
  /// "<call>: <what>"; returns false when one was caught. DdsError is rethrown (the loop
  /// counts those).
  template <class F>
  bool guarded(const char* call, F&& fn) {
    try {
      fn();
      return true;
    } catch (const DdsError&) {
      throw;
    } catch (const std::exception& e) {
      fault(std::string(call) + ": " + e.what());
      return false;
    }
  }

 private:
  void handle_controls();
  void handle_control(const cdlab_msg_Control& c);
  Answer dispatch(const cdlab_msg_Control& c);
  void answer(const Answer& a, const cdlab_msg_Control& c);
  void heartbeat_if_due();
  void count_published(const char* topic, const std::uint64_t& counter, dds_entity_t writer);
  /// Status.published from the counters, relative to the last RESET.
  void fill_published();
  /// Takes the Status samples that came; runs orchestrator_lost() when the run's
  /// orchestrator is gone.
  void watch_orchestrator();
  void orchestrator_found();
  void orchestrator_lost();

  std::string id_;
  std::chrono::milliseconds liveliness_grace_;
  Participant participant_;
  Subscription<cdlab_msg_Control> controls_;
  Writer<cdlab_msg_Status> status_writer_;
  // Status of everyone, for the orchestrator's instance and its liveliness only.
  Topic<cdlab_msg_Status> status_topic_;
  LivelinessWatch statuses_;
  Entity statuses_condition_;
  Sample<cdlab_msg_Status> status_in_;
  WaitSet waitset_;
  Sample<cdlab_msg_Status> status_sample_;
  struct Counted {
    const std::uint64_t* counter;
    std::uint64_t at_reset;
    dds_entity_t writer;
  };
  std::array<Counted, kMaxPublished> counted_{};
  std::size_t counted_size_ = 0;
  std::string run_id_;
  unsigned long long k_ = 0;
  std::chrono::steady_clock::time_point last_heartbeat_{};
  dds_attach_t next_token_ = 2;
  bool shut_down_ = false;  // on_shutdown() was called

  std::string orchestrator_run_;                   // run id of its latest Status
  dds_instance_handle_t orchestrator_writer_ = 0;  // the writer of that Status
  // The writer of run_id_'s orchestrator (the "orchestrator" instance is shared by every
  // orchestrator on the partition; only this one's liveliness counts).
  dds_instance_handle_t run_writer_ = 0;
  bool orchestrator_alive_ = false;         // its Status instance has a live writer
  bool orchestrator_seen_ = false;          // the orchestrator of run_id_ was seen alive
  bool stopped_ = false;                    // STOP of run_id_ was handled (nothing left to stop)
  Sample<cdlab_msg_Control> stop_control_;  // the STOP on_stop() gets when it is gone

  // Duplicate detection: the last handled (run, seq) and its answer.
  std::string last_run_;
  unsigned long long last_seq_ = 0;
  bool have_last_ = false;
  Answer last_answer_;
};

}  // namespace cdlab::dds
