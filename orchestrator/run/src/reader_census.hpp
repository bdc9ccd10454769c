#pragma once
// Who else reads the run: the readers of a topic on the run's partition that belong to no
// participant of the run (`cdlab run --wait-readers`, docs/INTEROP.md "An observer joins a run").
// It reads Cyclone's built-in DCPSSubscription topic, which lists every reader this participant has
// discovered, from any DDS implementation.
//
// A reader is the run's own when its participant is the orchestrator's or one that wrote the
// Status of a component of the run (ControlChannel learns those participants from the Status
// samples' writers). Every other reader whose partitions match the run's partition (exactly or
// as a wildcard pattern, as DDS matches them) counts: a Fast DDS observer, a `cdlab` observer,
// a dashboard. Anyone may publish readers, so the count only opens a start gate; it is not
// trusted with anything else.

#include <cstdint>
#include <set>
#include <span>
#include <string>

#include "cdlab/dds/discovery.hpp"
#include "cdlab/dds/participant.hpp"

namespace cdlab::orchestrator {

using dds::Guid;

/// Whether a reader with these partitions matches a writer in `partition` (an empty list is
/// the default partition ""; the reader's names may be fnmatch patterns).
bool partitions_match(std::span<const char* const> reader_partitions, const std::string& partition);

class ReaderCensus {
 public:
  /// At most this many discovered readers are looked at per count (the rest are not counted).
  static constexpr std::uint32_t kMaxReaders = 1024;

  explicit ReaderCensus(const dds::Participant& participant);

  /// Readers of `topic` on the partition that belong to none of `own` (participant GUIDs).
  std::uint32_t foreign_readers(const std::string& topic, const std::set<Guid>& own) const;
  /// Every reader of `topic` on the partition this participant knows of, its own included.
  std::uint32_t all_readers(const std::string& topic) const { return count(topic, nullptr); }

  /// The orchestrator's own participant.
  const Guid& self() const { return self_; }

 private:
  /// Readers of `topic` on the partition, less those of `own` and self_ (when `own` is given).
  std::uint32_t count(const std::string& topic, const std::set<Guid>* own) const;

  std::string partition_;
  Guid self_{};
  dds::DiscoveredReaders readers_;
};

}  // namespace cdlab::orchestrator
