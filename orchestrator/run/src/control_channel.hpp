#pragma once
// The orchestrator's side of Control and Status (docs/PROTOCOL.md "Control handling"):
//
//   out    Control samples of the run, seq increasing per Control; a Command names its fields
//          (no positional flags); RESET always carries the scenario text and the seed.
//   in     Status of every component: last seen, state word and run (heartbeats, any run),
//          whether its Status instance is alive (a lapsed liveliness lease or a deleted writer
//          makes it NOT_ALIVE: the process is gone), whether its latest heartbeat of this run
//          says "fault" (it stopped for good, e.g. a plant whose integrator failed); for the
//          run: the answer to each Control by (component, seq) as READY or FAULT with its
//          detail (told apart by the Status kind, never by text), unsolicited FAULTs and DONE
//          since clear_notices(), INFO and FAULT as events of the run record.
//   others Status of "orchestrator" with another run id: another orchestrator on this domain
//          and partition (at most ControlBook::kMaxOtherRuns remembered).
//   requests   Control SWAP, PAUSE and RESUME addressed to "orchestrator" of this run, queued
//          for the swap coordinator (at most kMaxQueuedRequests waiting; more are refused);
//          answered with Status READY/FAULT to the request's seq.
//   own Status   heartbeats with the orchestrator's state word (starting, running, finished,
//          failed) every 500 ms and on every change.
// What is remembered of peers, answers, other runs and requests, and its bounds, is decided by
// run::ControlBook (cdlab_run_logic, no DDS); this class converts samples and forwards them.

#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/liveliness_watch.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/run/control_book.hpp"
#include "display_relay.hpp"
#include "reader_census.hpp"

namespace cdlab::orchestrator {

using Clock = std::chrono::steady_clock;

/// One Control command, by field (docs/PROTOCOL.md lists which verb reads which).
struct Command {
  cdlab_msg_ControlCommand verb = cdlab_msg_CONTROL_RESET;
  std::string target{};                 ///< component id or "*"
  std::string arm{};                    ///< RESET: the arm ("identification" or an arm name)
  std::string constraint_set{};         ///< RESET, SET_CONSTRAINTS
  bool disturbance_on = false;          ///< RESET
  bool noise_on = false;                ///< RESET
  unsigned long long at_sample = 0;     ///< ACTIVATE, DEACTIVATE, IDENTIFY, PAUSE
  unsigned long long until_sample = 0;  ///< START (0: no end)
};

// The bookkeeping's values (cdlab_run_logic, no DDS).
using run::OperatorRequest;
using run::OtherRun;
using run::Peer;
using run::PublishedCount;
using run::Reply;
using run::RequestVerb;

class ControlChannel {
 public:
  /// An event of the run worth recording: kind ("fault", "info"), detail.
  using EventSink = std::function<void(const std::string& kind, const std::string& detail)>;

  /// `display` (may be null) gets every RESET sent, for late-joining displays.
  ControlChannel(dds::Participant& participant, std::string run_id, std::string scenario_toml,
                 std::uint64_t seed, DisplayRelay* display = nullptr);

  /// Wakes `ws` on Status and Control (tokens `first`, `first` + 1).
  void attach(dds::WaitSet& ws, dds_attach_t first) {
    ws.attach_each(first, {statuses_.condition(), controls_.condition()});
  }

  /// Publishes the command; returns its seq.
  unsigned long long send(const Command& c);

  /// Takes every Status and Control that arrived. `events` receives FAULT and INFO of the run.
  void drain(const EventSink& events);

  /// The answer of `component` to Control `seq`, once it arrived.
  std::optional<Reply> reply(const std::string& component, unsigned long long seq) const;
  /// nullptr until a Status of `component` arrived.
  const Peer* peer(const std::string& component) const;
  /// Whether `component`'s Status writer lapsed (or was deleted) at least `grace` ago
  /// without regaining its liveliness: the process is gone, not merely starved for a while.
  bool lost(const std::string& component, std::chrono::milliseconds grace) const;
  /// Whether the Control writer has matched a reader in the participant of each of
  /// `components` (known from its Status), so that a Control sent now reaches it. Control is
  /// volatile: a reader not yet matched on the writer's side never gets the sample, and a
  /// component's Status arriving says only that the other direction matched (with DDS
  /// Security the two directions finish their handshakes apart).
  bool reaches(const std::vector<std::string>& components) const;
  /// The run's component ids: always kept, whatever other ids flood the partition (at most
  /// ControlBook::kMaxPeers others are remembered).
  void set_run_components(const std::vector<std::string>& ids) { book_.set_run_components(ids); }
  /// Every component seen, by id.
  const std::map<std::string, Peer, std::less<>>& peers() const { return book_.peers(); }
  /// Other orchestrators (another run id) whose Status came, by run id.
  const std::map<std::string, OtherRun, std::less<>>& other_runs() const {
    return book_.other_runs();
  }

  /// The first unsolicited FAULT (control_seq 0) of `component` in this run since
  /// clear_notices().
  std::optional<std::string> fault_of(const std::string& component) const;
  /// Whether `component` sent Status DONE in this run since clear_notices().
  bool done(const std::string& component) const { return book_.done(component); }
  void clear_notices() { book_.clear_notices(); }

  /// The next queued swap request, oldest first.
  std::optional<OperatorRequest> next_request() { return book_.next_request(); }
  /// Answers a swap request: Status READY or FAULT with control_seq = its seq, k, detail.
  void answer_request(const OperatorRequest& r, const Reply& answer, unsigned long long k);

  /// The orchestrator's state word (published at once and with every heartbeat).
  void set_state(const std::string& state, const std::string& detail);
  void heartbeat_if_due();

  const std::string& run_id() const { return run_id_; }

 private:
  void publish(cdlab_msg_StatusKind kind, unsigned long long control_seq, unsigned long long k,
               const std::string& detail);

  std::string run_id_;
  std::string scenario_toml_;
  std::uint64_t seed_;
  DisplayRelay* display_;

  // Control out: the commands (seq increasing).
  dds::Writer<cdlab_msg_Control> control_writer_;
  dds::Sample<cdlab_msg_Control> control_out_;
  unsigned long long seq_ = 0;
  // Control in: the swap requests.
  dds::Subscription<cdlab_msg_Control> controls_;

  // Status in: what the components say.
  dds::Subscription<cdlab_msg_Status> statuses_;
  // The same topic, for the writers' liveliness only (holds one sample per instance).
  dds::Topic<cdlab_msg_Status> liveliness_topic_;
  dds::LivelinessWatch liveliness_;
  // Peers, answers, other runs, requests: what was heard, decided without DDS.
  run::ControlBook book_;
  // Status out: the orchestrator's state word.
  dds::Writer<cdlab_msg_Status> status_writer_;
  dds::Sample<cdlab_msg_Status> status_out_;
  std::string state_ = "starting";
  std::string state_detail_;
  Clock::time_point last_heartbeat_{};
};

}  // namespace cdlab::orchestrator
