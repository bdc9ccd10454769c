#pragma once
// Which Status writers have lost their liveliness, and for how long (docs/PROTOCOL.md
// "Supervision").
//
// A lapsed lease (kStatusLeaseMs) is a suspicion, not a death: a process that gets no CPU for
// longer than the lease lapses and comes back (measured: 1 in 16 secure compose runs lost a
// controller this way at start-up, and a soak at load 11 lost one). Cyclone reports both edges
// on the reader's liveliness-changed status, naming the writer: a lapse or a deleted writer
// (alive_count_change < 0 or not_alive_count_change > 0) and a regain or a new writer
// (alive_count_change > 0). Whoever supervises asks lapsed_for(writer) and calls a writer lost
// only when that exceeds its grace: a dead process never regains, a starved one does.
//
// The listener runs on a Cyclone thread; the table is guarded by a mutex and bounded
// (kMaxTracked writers: any process on the domain can create Status writers; when it is full
// the oldest lapse, a writer long dead, is dropped).

#include <chrono>
#include <map>
#include <mutex>
#include <optional>

#include "cdlab/dds/endpoint.hpp"

namespace cdlab::dds {

class LivelinessWatch {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::size_t kMaxTracked = 256;

  /// A volatile reader of `topic` whose listener keeps the table. Volatile: Cyclone 0.10 did
  /// not always report the lapse of a transient-local writer to a transient-local reader
  /// (about one kill in four went unnoticed until the participant lease); with a volatile
  /// reader every lapse came within the lease. `keep_last` bounds what it holds when nobody
  /// takes its samples.
  LivelinessWatch(const Participant& participant, const Topic<cdlab_msg_Status>& topic,
                  int keep_last = 16);
  LivelinessWatch(const LivelinessWatch&) = delete;
  LivelinessWatch& operator=(const LivelinessWatch&) = delete;

  /// How long `writer` has been without liveliness (nullopt: alive, or never seen to lapse).
  std::optional<Clock::duration> lapsed_for(dds_instance_handle_t writer,
                                            Clock::time_point now) const;
  /// Whether `writer` lapsed at least `grace` ago and did not come back.
  bool lost(dds_instance_handle_t writer, std::chrono::milliseconds grace,
            Clock::time_point now) const {
    const auto d = lapsed_for(writer, now);
    return d.has_value() && *d >= grace;
  }
  /// Forgets `writer` (a new writer took its place).
  void forget(dds_instance_handle_t writer);

  /// The reader (its samples are the Status samples; take them or let keep_last bound them).
  dds_entity_t reader() const { return reader_.get(); }
  /// Takes one of its Status samples into `out` (valid or an instance state change, as
  /// `info` tells); false when none is there.
  bool take(Sample<cdlab_msg_Status>& out, dds_sample_info_t& info);

 private:
  static void on_change(dds_entity_t reader, dds_liveliness_changed_status_t st, void* self);

  mutable std::mutex mutex_;
  std::map<dds_instance_handle_t, Clock::time_point> lapsed_since_;  // guarded by mutex_
  Entity reader_;  // declared last: deleted (listener gone) before the table
};

}  // namespace cdlab::dds
