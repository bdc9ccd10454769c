#pragma once
// The control channel's bookkeeping (docs/PROTOCOL.md "Control handling"), apart from DDS: the
// ControlChannel takes Status and Control samples off the wire, converts them into the values
// below and forwards them here, with the time they were taken. Everything here is a decision
// about what was heard, and what to remember of it:
//
//   peers      every component by id: last and first seen, state word, run, liveliness, the
//              writer of its latest Status, its Status.published counts, whether its latest
//              heartbeat of this run says "fault". Anyone may write Status under any id, so at
//              most kMaxPeers ids are kept: when a new id finds the memory full, the ids not
//              heard of for kPeerForgottenAfter go; when every id is fresh the new one is not
//              kept (a real component keeps sending heartbeats). The run's own components are
//              always kept.
//   answers    READY/FAULT of this run by (component, control seq); an unsolicited FAULT (seq
//              0) per component, the first one kept; DONE per component; until clear_notices().
//   others     Status of "orchestrator" with another run id: at most kMaxOtherRuns, the one seen
//              least recently gives way.
//   requests   SWAP, PAUSE and RESUME for "orchestrator" of this run: queued (at most
//              kMaxQueuedRequests waiting, more refused), remembered by seq (at most
//              kMaxRememberedRequests, the lowest seq forgotten first), so a repeat is answered
//              again with the first answer, or dropped while the first still waits.
//
// Pure: no DDS include; time is passed in.

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace cdlab::run {

using Clock = std::chrono::steady_clock;
/// A DDS participant's GUID (the same array the DDS layer's discovery uses).
using ParticipantId = std::array<std::uint8_t, 16>;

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
  std::string state;         ///< state word of its latest Status
  std::string run_id;        ///< run of its latest Status
  bool alive = true;         ///< its Status instance has a live writer
  std::uint64_t writer = 0;  ///< the writer (instance handle) of its latest Status
  /// Its first Status: a transient-local writer's history (up to 16 old samples) comes in
  /// a burst right after that.
  Clock::time_point first_seen{};
  /// Its latest heartbeat of this run carried the state word "fault": it stopped for good.
  bool failed = false;
  std::string failure;  ///< why (that heartbeat's detail, else its first FAULT's)
  /// The participant of `writer` (all zero until the DDS layer knows it).
  ParticipantId participant{};
  /// Status.published of its latest Status of this run (at most kMaxPublished topics).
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
enum class RequestVerb { swap, pause, resume };
struct OperatorRequest {
  unsigned long long seq = 0;
  RequestVerb verb = RequestVerb::swap;
  std::string controller;            ///< SWAP: instance to hand the loop to
  std::string arm;                   ///< empty: the arm running
  unsigned long long at_sample = 0;  ///< 0: the orchestrator chooses
};

/// The Status kinds, as the book reads them.
enum class StatusKind { heartbeat, ready, fault, info, done };

/// One Status sample of a component other than "orchestrator", converted.
struct StatusIn {
  std::string_view component;
  bool valid_data = true;  ///< false: an instance state change (key only)
  bool alive = true;       ///< its instance is alive
  std::uint64_t writer = 0;
  StatusKind kind = StatusKind::heartbeat;
  unsigned long long control_seq = 0;
  std::string_view state, run_id, detail;
  std::vector<PublishedCount> published;
};

/// What the driver does after a Status was booked.
struct StatusEffect {
  /// Writers the book forgot (the driver's liveliness watch forgets them too).
  std::vector<std::uint64_t> forgotten_writers;
  /// The peer's Status writer changed: the driver looks up its participant (set_participant).
  bool new_writer = false;
  /// An event of the run to record: kind ("fault", "info") and detail; empty kind: none.
  std::string event_kind, event_detail;
};

/// What the driver does with an operator's request.
struct RequestEffect {
  enum class Action {
    queued,   ///< new: waits for next_request()
    dropped,  ///< a repeat of one still waiting
    answer,   ///< a repeat of one answered: publish `answer` and `k` again
    refused,  ///< the queue is full: publish FAULT `answer` (nothing remembered)
  } action = Action::queued;
  Reply answer;
  unsigned long long k = 0;
};

class ControlBook {
 public:
  static constexpr std::size_t kMaxPeers = 256;
  static constexpr std::chrono::seconds kPeerForgottenAfter{10};
  static constexpr std::size_t kMaxOtherRuns = 16;
  static constexpr std::size_t kMaxQueuedRequests = 64;
  static constexpr std::size_t kMaxRememberedRequests = 4096;
  static constexpr std::size_t kMaxPublished = 8;  ///< Status.published entries kept (the IDL's)

  explicit ControlBook(std::string run_id) : run_id_(std::move(run_id)) {}

  /// The run's component ids: always kept, whatever other ids flood the partition.
  void set_run_components(const std::vector<std::string>& ids) {
    run_components_ = std::set<std::string, std::less<>>(ids.begin(), ids.end());
  }

  /// A Status of a component (not "orchestrator") taken at `now`.
  StatusEffect observe_status(StatusIn st, Clock::time_point now);
  /// The participant of `component`'s current Status writer (after new_writer).
  void set_participant(std::string_view component, const ParticipantId& participant);
  /// A Status of "orchestrator" of another run (this run's own come back too: ignored).
  void observe_orchestrator(std::string_view run, std::string_view state, Clock::time_point now);
  /// A request for "orchestrator" of this run with `r.seq`.
  RequestEffect observe_request(OperatorRequest r);
  /// The request with `seq` was answered (a repeat gets the same answer).
  void answered(unsigned long long seq, const Reply& answer, unsigned long long k);
  /// The next queued request, oldest first.
  std::optional<OperatorRequest> next_request();

  std::optional<Reply> reply(const std::string& component, unsigned long long seq) const;
  const Peer* peer(std::string_view component) const;
  const std::map<std::string, Peer, std::less<>>& peers() const { return peers_; }
  const std::map<std::string, OtherRun, std::less<>>& other_runs() const { return others_; }
  std::optional<std::string> fault_of(std::string_view component) const;
  bool done(std::string_view component) const { return done_.count(component) > 0; }
  void clear_notices();
  std::size_t queued() const { return requests_.size(); }
  const std::string& run_id() const { return run_id_; }

 private:
  std::string run_id_;
  std::map<std::pair<std::string, unsigned long long>, Reply> replies_;
  std::map<std::string, Peer, std::less<>> peers_;
  std::set<std::string, std::less<>> run_components_;
  std::map<std::string, OtherRun, std::less<>> others_;
  std::map<std::string, std::string, std::less<>> faults_;
  std::set<std::string, std::less<>> done_;
  std::deque<OperatorRequest> requests_;
  std::map<unsigned long long, std::optional<std::pair<Reply, unsigned long long>>> requested_;
};

}  // namespace cdlab::run
