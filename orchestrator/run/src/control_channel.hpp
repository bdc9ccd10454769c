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
//          and partition (at most kMaxOtherRuns remembered).
//   requests   Control SWAP, PAUSE and RESUME addressed to "orchestrator" of this run, queued
//          for the swap coordinator (at most kMaxQueuedRequests waiting; more are refused);
//          answered with Status READY/FAULT to the request's seq.
//   own Status   heartbeats with the orchestrator's state word (starting, running, finished,
//          failed) every 500 ms and on every change.

#include <chrono>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/liveliness_watch.hpp"
#include "cdlab/dds/waitset.hpp"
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

/// A component's answer to one Control.
struct Reply {
  bool ready = false;  ///< Status READY; false: FAULT (refused)
  std::string detail;  ///< what was done, or why it was refused
};

/// One entry of Status.published: samples a component wrote on a topic since its RESET.
struct PublishedCount {
  std::string topic;
  unsigned long long count = 0;
  std::uint32_t readers = 0;  ///< readers its writer had matched when it wrote that Status
};

/// What is known of a component from its Status.
struct Peer {
  Clock::time_point last_seen{};
  std::string state;                 ///< state word of its latest Status
  std::string run_id;                ///< run of its latest Status
  bool alive = true;                 ///< its Status instance has a live writer
  dds_instance_handle_t writer = 0;  ///< the writer of its latest Status
  /// Its first Status: a transient-local writer's history (up to 16 old samples) comes in
  /// a burst right after that.
  Clock::time_point first_seen{};
  /// Its latest heartbeat of this run carried the state word "fault": it stopped for good.
  bool failed = false;
  std::string failure;  ///< why (that heartbeat's detail, else its first FAULT's)
  /// The participant of `writer` (all zero until Cyclone has its publication data).
  Guid participant{};
  /// Status.published of its latest Status of this run (at most 8 topics).
  std::vector<PublishedCount> published;
};

/// Another orchestrator seen on the domain and partition.
struct OtherRun {
  std::string run_id;
  std::string state;  ///< its state word (starting, running, finished, failed)
  Clock::time_point first_seen{};
  Clock::time_point last_seen{};
};

/// A request of an operator (`cdlab swap`, `cdlab pause`, `cdlab resume`, the dashboard):
/// Control SWAP, PAUSE or RESUME addressed to "orchestrator".
struct OperatorRequest {
  unsigned long long seq = 0;
  cdlab_msg_ControlCommand verb = cdlab_msg_CONTROL_SWAP;
  std::string controller;            ///< SWAP: instance to hand the loop to
  std::string arm;                   ///< empty: the arm running
  unsigned long long at_sample = 0;  ///< 0: the orchestrator chooses
};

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
  /// kMaxPeers others are remembered; control_channel.cpp).
  void set_run_components(const std::vector<std::string>& ids) {
    run_components_ = std::set<std::string>(ids.begin(), ids.end());
  }
  /// Every component seen, by id.
  const std::map<std::string, Peer>& peers() const { return peers_; }
  /// Other orchestrators (another run id) whose Status came, by run id.
  const std::map<std::string, OtherRun>& other_runs() const { return others_; }

  /// The first unsolicited FAULT (control_seq 0) of `component` in this run since
  /// clear_notices().
  std::optional<std::string> fault_of(const std::string& component) const;
  /// Whether `component` sent Status DONE in this run since clear_notices().
  bool done(const std::string& component) const { return done_.count(component) > 0; }
  void clear_notices();

  /// The next queued swap request, oldest first.
  std::optional<OperatorRequest> next_request();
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
  std::deque<OperatorRequest> requests_;
  // Requests seen, by seq: a repeat is answered again with the first answer (or dropped while
  // the first is still queued).
  std::map<unsigned long long, std::optional<std::pair<Reply, unsigned long long>>> requested_;

  // Status in: what the components say.
  dds::Subscription<cdlab_msg_Status> statuses_;
  // The same topic, for the writers' liveliness only (holds one sample per instance).
  dds::Topic<cdlab_msg_Status> liveliness_topic_;
  dds::LivelinessWatch liveliness_;
  std::map<std::pair<std::string, unsigned long long>, Reply> replies_;
  std::map<std::string, Peer> peers_;
  std::set<std::string> run_components_;
  std::map<std::string, OtherRun> others_;
  std::map<std::string, std::string> faults_;
  std::set<std::string> done_;
  // Status out: the orchestrator's state word.
  dds::Writer<cdlab_msg_Status> status_writer_;
  dds::Sample<cdlab_msg_Status> status_out_;
  std::string state_ = "starting";
  std::string state_detail_;
  Clock::time_point last_heartbeat_{};
};

}  // namespace cdlab::orchestrator
