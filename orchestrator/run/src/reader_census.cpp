#include "reader_census.hpp"

#include <fnmatch.h>

namespace cdlab::orchestrator {

bool partitions_match(std::span<const char* const> reader_partitions,
                      const std::string& partition) {
  if (reader_partitions.empty()) return partition.empty();
  for (const char* name : reader_partitions) {
    const char* p = name != nullptr ? name : "";
    if (partition == p || ::fnmatch(p, partition.c_str(), 0) == 0) return true;
  }
  return false;
}

ReaderCensus::ReaderCensus(const dds::Participant& participant)
    : partition_(participant.partition()),
      self_(dds::participant_guid(participant)),
      readers_(participant) {}

std::uint32_t ReaderCensus::foreign_readers(const std::string& topic,
                                            const std::set<Guid>& own) const {
  return count(topic, &own);
}

std::uint32_t ReaderCensus::count(const std::string& topic, const std::set<Guid>* own) const {
  std::uint32_t count = 0;
  readers_.visit(kMaxReaders, [&](const dds::DiscoveredReader& r) {
    if (topic != r.topic) return;
    if (own != nullptr && (r.participant == self_ || own->count(r.participant) > 0)) return;
    if (partitions_match(r.partitions, partition_)) ++count;
  });
  return count;
}

}  // namespace cdlab::orchestrator
