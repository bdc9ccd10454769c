#include "cdlab/dds/discovery.hpp"

#include <algorithm>
#include <memory>
#include <vector>

#include "cdlab/dds/error.hpp"

namespace cdlab::dds {

namespace {

/// A built-in endpoint sample returned by dds_get_matched_*_data, freed on scope exit.
struct EndpointFree {
  void operator()(dds_builtintopic_endpoint_t* e) const { dds_builtintopic_free_endpoint(e); }
};
using EndpointData = std::unique_ptr<dds_builtintopic_endpoint_t, EndpointFree>;

/// The partition names of a QoS, freed on scope exit (dds_qget_partition allocates them).
class Partitions {
 public:
  explicit Partitions(const dds_qos_t* qos) {
    if (qos != nullptr && !dds_qget_partition(qos, &count_, &names_)) {
      count_ = 0;
      names_ = nullptr;
    }
  }
  ~Partitions() {
    for (std::uint32_t i = 0; i < count_; ++i) dds_free(names_[i]);
    dds_free(names_);
  }
  Partitions(const Partitions&) = delete;
  Partitions& operator=(const Partitions&) = delete;
  std::span<const char* const> names() const {
    return {const_cast<const char* const*>(names_), names_ != nullptr ? count_ : 0u};
  }

 private:
  std::uint32_t count_ = 0;
  char** names_ = nullptr;
};

}  // namespace

Guid guid_of(const dds_guid_t& g) {
  Guid out{};
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = g.v[i];
  return out;
}

Guid participant_guid(const Participant& participant) {
  dds_guid_t g;
  check(dds_get_guid(participant.get(), &g), "dds_get_guid");
  return guid_of(g);
}

std::set<Guid> matched_reader_participants(dds_entity_t writer, std::size_t max_matched) {
  std::vector<dds_instance_handle_t> handles(max_matched);
  const dds_return_t n =
      check(dds_get_matched_subscriptions(writer, handles.data(), handles.size()),
            "dds_get_matched_subscriptions");
  std::set<Guid> readers;
  for (std::size_t i = 0; i < std::min<std::size_t>(static_cast<std::size_t>(n), max_matched);
       ++i) {
    const EndpointData e(dds_get_matched_subscription_data(writer, handles[i]));
    if (e != nullptr) readers.insert(guid_of(e->participant_key));  // null: unmatched since
  }
  return readers;
}

std::optional<Guid> matched_writer_participant(dds_entity_t reader,
                                               dds_instance_handle_t publication) {
  const EndpointData e(dds_get_matched_publication_data(reader, publication));
  if (e == nullptr) return std::nullopt;
  return guid_of(e->participant_key);
}

DiscoveredReaders::DiscoveredReaders(const Participant& participant)
    : reader_(dds_create_reader(participant.get(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr,
                                nullptr),
              "dds_create_reader(DCPSSubscription)") {}

void DiscoveredReaders::visit(std::uint32_t max_readers,
                              const std::function<void(const DiscoveredReader&)>& visit) const {
  std::vector<void*> samples(max_readers, nullptr);
  std::vector<dds_sample_info_t> infos(max_readers);
  const dds_return_t n =
      check(dds_read_mask(reader_.get(), samples.data(), infos.data(), max_readers, max_readers,
                          DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ALIVE_INSTANCE_STATE),
            "dds_read(DCPSSubscription)");
  if (n <= 0) return;
  // The loan goes back however the visit ends. A failing return in a destructor cannot be
  // reported by throwing; the samples go with the reader either way.
  struct Loan {
    dds_entity_t reader;
    std::vector<void*>& samples;
    dds_return_t n;
    ~Loan() { (void)dds_return_loan(reader, samples.data(), n); }
  } loan{reader_.get(), samples, n};
  for (dds_return_t i = 0; i < n; ++i) {
    if (!infos[static_cast<std::size_t>(i)].valid_data) continue;
    const auto* ep =
        static_cast<const dds_builtintopic_endpoint_t*>(samples[static_cast<std::size_t>(i)]);
    if (ep->topic_name == nullptr) continue;
    const Partitions partitions(ep->qos);
    visit({ep->topic_name, guid_of(ep->participant_key), partitions.names()});
  }
}

}  // namespace cdlab::dds
