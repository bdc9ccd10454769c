#pragma once
// Typed topic, writer and reader over the Cyclone C API. Each is an RAII entity; QoS comes
// from qos.hpp only.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <optional>

#include "cdlab/dds/entity.hpp"
#include "cdlab/dds/participant.hpp"
#include "cdlab/dds/qos.hpp"
#include "cdlab/dds/sample.hpp"
#include "cdlab/dds/topics.hpp"

namespace cdlab::dds {

/// A dds_get_*_matched_status call (publication: a writer's readers, subscription: a
/// reader's writers) and its name for errors.
template <class Status>
struct MatchedStatus {
  dds_return_t (*get)(dds_entity_t, Status*);
  const char* name;

  /// Endpoints matched with `entity` now.
  std::uint32_t count(dds_entity_t entity) const {
    Status st;
    check(get(entity, &st), name);
    return st.current_count;
  }
  /// Polls every 5 ms until at least `wanted` matched; false when `timeout` passes first.
  bool wait(dds_entity_t entity, std::uint32_t wanted, std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (count(entity) < wanted) {
      if (std::chrono::steady_clock::now() >= deadline) return false;
      dds_sleepfor(DDS_MSECS(5));
    }
    return true;
  }
};

inline constexpr MatchedStatus<dds_publication_matched_status_t> kPublicationMatched{
    dds_get_publication_matched_status, "dds_get_publication_matched_status"};
inline constexpr MatchedStatus<dds_subscription_matched_status_t> kSubscriptionMatched{
    dds_get_subscription_matched_status, "dds_get_subscription_matched_status"};

template <class T>
class Topic {
 public:
  /// The type's topic (TopicTraits<T>::name).
  explicit Topic(const Participant& participant) : Topic(participant, TopicTraits<T>::name) {}
  /// Another topic of the same type (the display topics of topics.hpp).
  Topic(const Participant& participant, const char* name) {
    const Qos q = topic_qos(TopicTraits<T>::kind);
    topic_ = Entity(
        dds_create_topic(participant.get(), TopicTraits<T>::descriptor(), name, q.get(), nullptr),
        "dds_create_topic");
  }
  dds_entity_t get() const { return topic_.get(); }

 private:
  Entity topic_;
};

template <class T>
class Writer {
 public:
  /// A writer on its own handle of the type's topic.
  explicit Writer(const Participant& participant, std::int32_t ownership_strength = 0)
      : own_topic_(std::in_place, participant) {
    create(participant, *own_topic_, ownership_strength);
  }
  Writer(const Participant& participant, const Topic<T>& topic,
         std::int32_t ownership_strength = 0) {
    create(participant, topic, ownership_strength);
  }
  /// A writer with QoS of its own instead of qos.hpp's for the type (the display topics).
  Writer(const Participant& participant, const Topic<T>& topic, const Qos& qos) {
    writer_ = Entity(dds_create_writer(participant.publisher(), topic.get(), qos.get(), nullptr),
                     "dds_create_writer");
  }
  void write(const T& sample) {
    check(dds_write(writer_.get(), &sample), "dds_write");
    ++written_;
  }
  void write(const Sample<T>& sample) { write(*sample); }
  /// Gives up the instance (ownership passes to the next strongest live writer at once).
  void unregister(const T& key_holder) {
    check(dds_unregister_instance(writer_.get(), &key_holder), "dds_unregister_instance");
  }
  /// Samples written since construction (Status.published counts them).
  const std::uint64_t& written() const { return written_; }
  /// Number of matched readers now.
  std::uint32_t matched_readers() const { return kPublicationMatched.count(writer_.get()); }
  /// Waits until at least `count` readers matched; false on timeout.
  bool wait_for_readers(std::uint32_t count, std::chrono::milliseconds timeout) const {
    return kPublicationMatched.wait(writer_.get(), count, timeout);
  }
  dds_entity_t get() const { return writer_.get(); }

 private:
  void create(const Participant& participant, const Topic<T>& topic,
              std::int32_t ownership_strength) {
    const Qos q = writer_qos(TopicTraits<T>::kind, ownership_strength);
    writer_ = Entity(dds_create_writer(participant.publisher(), topic.get(), q.get(), nullptr),
                     "dds_create_writer");
  }
  std::optional<Topic<T>> own_topic_;  // declared first: deleted after the writer
  Entity writer_;
  std::uint64_t written_ = 0;
};

template <class T>
class Reader {
 public:
  /// A reader on its own handle of the type's topic.
  explicit Reader(const Participant& participant) : own_topic_(std::in_place, participant) {
    create(participant, *own_topic_, reader_qos(TopicTraits<T>::kind));
  }
  Reader(const Participant& participant, const Topic<T>& topic) {
    create(participant, topic, reader_qos(TopicTraits<T>::kind));
  }
  /// A reader with QoS of its own instead of qos.hpp's for the type (the display topics).
  Reader(const Participant& participant, const Topic<T>& topic, const Qos& qos) {
    create(participant, topic, qos);
  }
  /// A reader with QoS of its own on its own handle of the topic `topic_name`.
  Reader(const Participant& participant, const char* topic_name, const Qos& qos)
      : own_topic_(std::in_place, participant, topic_name) {
    create(participant, *own_topic_, qos);
  }
  /// Takes one sample into `out` (its buffers are reused, no allocation when the shape
  /// fits). Returns true with valid data; false when nothing was there. Samples without
  /// valid data (instance state changes) are taken and reported through `info` with
  /// valid_data = false and a true return, so callers can see disposals and unregisters.
  bool take(Sample<T>& out, dds_sample_info_t& info) {
    void* buffer = out.get();
    const dds_return_t n = dds_take(reader_.get(), &buffer, &info, 1, 1);
    check(n, "dds_take");
    return n > 0;
  }
  /// Takes until a sample with valid data is found; false when none is left.
  bool take_valid(Sample<T>& out) {
    dds_sample_info_t info;
    while (take(out, info))
      if (info.valid_data) return true;
    return false;
  }
  /// Number of live writers currently matched (liveliness), for commands.
  std::int32_t alive_writers() const {
    dds_liveliness_changed_status_t st;
    check(dds_get_liveliness_changed_status(reader_.get(), &st),
          "dds_get_liveliness_changed_status");
    return static_cast<std::int32_t>(st.alive_count);
  }
  /// Number of matched writers now.
  std::uint32_t matched_writers() const { return kSubscriptionMatched.count(reader_.get()); }
  /// Waits until at least `count` writers matched; false on timeout.
  bool wait_for_writers(std::uint32_t count, std::chrono::milliseconds timeout) const {
    return kSubscriptionMatched.wait(reader_.get(), count, timeout);
  }
  dds_entity_t get() const { return reader_.get(); }
  /// Read condition (any sample state) for a WaitSet.
  dds_entity_t condition() const { return condition_.get(); }

 private:
  void create(const Participant& participant, const Topic<T>& topic, const Qos& q) {
    reader_ = Entity(dds_create_reader(participant.subscriber(), topic.get(), q.get(), nullptr),
                     "dds_create_reader");
    condition_ =
        Entity(dds_create_readcondition(reader_.get(), DDS_ANY_STATE), "dds_create_readcondition");
  }
  std::optional<Topic<T>> own_topic_;  // declared first: deleted after the reader
  Entity reader_;
  Entity condition_;
};

/// A reader of T with its own topic handle and a reusable sample: what a drain loop needs.
/// take() reuses the sample's buffers (no allocation when the shape fits).
template <class T>
class Subscription {
 public:
  explicit Subscription(const Participant& participant) : reader_(participant) {}
  /// On `topic` (which must outlive it) with QoS of its own (the display topics).
  Subscription(const Participant& participant, const Topic<T>& topic, const Qos& qos)
      : reader_(participant, topic, qos) {}
  /// On its own handle of the topic `topic_name`, with QoS of its own (the display topics, a
  /// test's keep-all tap).
  Subscription(const Participant& participant, const char* topic_name, const Qos& qos)
      : reader_(participant, topic_name, qos) {}
  /// Takes the next sample with valid data into sample(); false when none is left.
  bool take() { return reader_.take_valid(sample_); }
  /// Takes the next sample, valid or an instance-state change (info tells which); false when
  /// none is left.
  bool take(dds_sample_info_t& info) { return reader_.take(sample_, info); }
  const T& sample() const { return *sample_; }
  T& sample() { return *sample_; }
  Reader<T>& reader() { return reader_; }
  const Reader<T>& reader() const { return reader_; }
  dds_entity_t condition() const { return reader_.condition(); }

 private:
  Reader<T> reader_;
  Sample<T> sample_;
};

}  // namespace cdlab::dds
