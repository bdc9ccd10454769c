#include "reader_census.hpp"

#include <fnmatch.h>

#include <vector>

#include "cdlab/dds/error.hpp"

namespace cdlab::orchestrator {

bool partitions_match(const char* const* reader_partitions, std::uint32_t count,
                      const std::string& partition) {
  if (count == 0) return partition.empty();
  for (std::uint32_t i = 0; i < count; ++i) {
    const char* p = reader_partitions[i] != nullptr ? reader_partitions[i] : "";
    if (partition == p || ::fnmatch(p, partition.c_str(), 0) == 0) return true;
  }
  return false;
}

ReaderCensus::ReaderCensus(const dds::Participant& participant)
    : partition_(participant.partition()) {
  dds_guid_t g;
  dds::check(dds_get_guid(participant.get(), &g), "dds_get_guid");
  self_ = guid_of(g);
  reader_ = dds::Entity(
      dds_create_reader(participant.get(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr),
      "dds_create_reader(DCPSSubscription)");
}

std::uint32_t ReaderCensus::foreign_readers(const std::string& topic,
                                            const std::set<Guid>& own) const {
  return count(topic, &own);
}

std::uint32_t ReaderCensus::count(const std::string& topic, const std::set<Guid>* own) const {
  std::vector<void*> samples(kMaxReaders, nullptr);
  std::vector<dds_sample_info_t> infos(kMaxReaders);
  // read, not take: the built-in reader keeps its picture of the network for the next count.
  const dds_return_t n =
      dds_read_mask(reader_.get(), samples.data(), infos.data(), kMaxReaders, kMaxReaders,
                    DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ALIVE_INSTANCE_STATE);
  dds::check(n, "dds_read(DCPSSubscription)");
  std::uint32_t count = 0;
  for (dds_return_t i = 0; i < n; ++i) {
    if (!infos[static_cast<std::size_t>(i)].valid_data) continue;
    const auto* ep =
        static_cast<const dds_builtintopic_endpoint_t*>(samples[static_cast<std::size_t>(i)]);
    if (ep->topic_name == nullptr || topic != ep->topic_name) continue;
    const Guid participant = guid_of(ep->participant_key);
    if (own != nullptr && (participant == self_ || own->count(participant) > 0)) continue;
    std::uint32_t np = 0;
    char** ps = nullptr;
    const bool has = ep->qos != nullptr && dds_qget_partition(ep->qos, &np, &ps);
    const bool match = partitions_match(has ? ps : nullptr, has ? np : 0, partition_);
    for (std::uint32_t j = 0; j < np; ++j) dds_free(ps[j]);
    dds_free(ps);
    if (match) ++count;
  }
  if (n > 0) dds_return_loan(reader_.get(), samples.data(), n);
  return count;
}

}  // namespace cdlab::orchestrator
