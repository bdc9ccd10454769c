#pragma once
// What a participant has discovered about others: participant GUIDs, the participants behind
// matched endpoints, and every reader on the domain (Cyclone's built-in DCPSSubscription
// topic, which lists readers of any DDS implementation). Every call is checked and every
// loan and built-in sample is given back here, so callers see plain values.

#include <dds/dds.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <span>
#include <string_view>

#include "cdlab/dds/entity.hpp"
#include "cdlab/dds/participant.hpp"

namespace cdlab::dds {

/// A participant's GUID, comparable and free of Cyclone types.
using Guid = std::array<std::uint8_t, 16>;

Guid guid_of(const dds_guid_t& g);

/// The GUID of `participant`.
Guid participant_guid(const Participant& participant);

/// The participants of the readers matched to `writer` now; at most `max_matched` readers are
/// looked at (anyone may add readers; one beyond them is seen at a later look).
std::set<Guid> matched_reader_participants(dds_entity_t writer, std::size_t max_matched);

/// The participant of the writer `publication` matched to `reader`; nullopt when it is no
/// longer matched.
std::optional<Guid> matched_writer_participant(dds_entity_t reader,
                                               dds_instance_handle_t publication);

/// One reader the participant discovered. The views are valid during the visit only.
struct DiscoveredReader {
  std::string_view topic;
  Guid participant{};
  /// Its partition names (may be fnmatch patterns); empty: the default partition "".
  std::span<const char* const> partitions;
};

/// The built-in reader of DCPSSubscription on a participant.
class DiscoveredReaders {
 public:
  explicit DiscoveredReaders(const Participant& participant);

  /// Calls `visit` for each alive reader discovered, at most `max_readers` of them. Reads,
  /// not takes: the built-in reader keeps its picture of the network for the next visit.
  void visit(std::uint32_t max_readers,
             const std::function<void(const DiscoveredReader&)>& visit) const;

 private:
  Entity reader_;
};

}  // namespace cdlab::dds
