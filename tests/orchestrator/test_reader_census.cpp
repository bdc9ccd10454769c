// Who else reads the run (orchestrator/run/src/reader_census.hpp) and the discovery calls of
// the DDS layer under it (idl/include/cdlab/dds/discovery.hpp): the partition rule on its own,
// then readers on loopback DDS on a domain of their own: a foreign reader on the run's partition
// counts, the run's own participants and another partition do not; matched endpoints name their
// participants.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <functional>
#include <set>
#include <string>
#include <thread>

#include "cdlab/dds/discovery.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/participant.hpp"
#include "reader_census.hpp"

using cdlab::orchestrator::partitions_match;
using cdlab::orchestrator::ReaderCensus;
namespace dds = cdlab::dds;
using namespace std::chrono_literals;

namespace {

constexpr int kDomain = CDLAB_TEST_DOMAIN;
constexpr const char* kProfile = dds::TopicTraits<cdlab_msg_Profile>::name;

/// Polls `done` every 10 ms for up to 10 s.
bool eventually(const std::function<bool()>& done) {
  for (int i = 0; i < 1000; ++i) {
    if (done()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return done();
}

}  // namespace

TEST(ReaderCensus, PartitionsMatchExactlyOrAsPatternAndNoneIsTheDefaultPartition) {
  const std::array<const char*, 2> exact{"other", "run-7"};
  EXPECT_TRUE(partitions_match(exact, "run-7"));
  EXPECT_FALSE(partitions_match(exact, "run-8"));
  const std::array<const char*, 1> pattern{"run-*"};
  EXPECT_TRUE(partitions_match(pattern, "run-8"));
  EXPECT_FALSE(partitions_match(pattern, "walk-8"));
  EXPECT_TRUE(partitions_match({}, ""));
  EXPECT_FALSE(partitions_match({}, "run-7"));
}

TEST(ReaderCensus, CountsForeignReadersOnThePartitionOnly) {
  const std::string partition = "census-" + std::to_string(::getpid());
  dds::Participant orchestrator(kDomain, partition, {});
  dds::Participant observer(kDomain, partition, {});
  dds::Participant elsewhere(kDomain, partition + "-other", {});
  ReaderCensus census(orchestrator);
  EXPECT_EQ(census.self(), dds::participant_guid(orchestrator));
  EXPECT_NE(census.self(), dds::participant_guid(observer));

  dds::Reader<cdlab_msg_Profile> own(orchestrator);
  dds::Reader<cdlab_msg_Profile> watching(observer);
  dds::Reader<cdlab_msg_Profile> apart(elsewhere);
  // Discovery of the other participants' readers takes a moment. Three readers exist: the
  // orchestrator's own, the observer's and the one elsewhere (another partition), so every
  // reader on the partition is two, and one of them is foreign.
  ASSERT_TRUE(eventually([&] { return census.all_readers(kProfile) == 2; }))
      << census.all_readers(kProfile);
  EXPECT_EQ(census.foreign_readers(kProfile, {}), 1u);
  // A participant of the run (one that wrote a component's Status) is the run's own.
  EXPECT_EQ(census.foreign_readers(kProfile, {dds::participant_guid(observer)}), 0u);
  EXPECT_EQ(census.foreign_readers(dds::TopicTraits<cdlab_msg_AppliedInput>::name, {}), 0u);
}

TEST(Discovery, MatchedEndpointsNameTheirParticipants) {
  const std::string partition = "matched-" + std::to_string(::getpid());
  dds::Participant a(kDomain, partition, {});
  dds::Participant b(kDomain, partition, {});
  dds::Writer<cdlab_msg_Status> writer(a);
  dds::Reader<cdlab_msg_Status> reader(b);
  ASSERT_TRUE(writer.wait_for_readers(1, 10s));
  ASSERT_TRUE(reader.wait_for_writers(1, 10s));
  EXPECT_EQ(dds::matched_reader_participants(writer.get(), 16),
            std::set<dds::Guid>{dds::participant_guid(b)});
  EXPECT_TRUE(dds::matched_reader_participants(writer.get(), 0).empty());

  // The writer's publication handle, from a sample it wrote.
  dds::Sample<cdlab_msg_Status> st;
  dds::assign_string(st->component_id, "a");
  writer.write(st);
  dds::Sample<cdlab_msg_Status> got;
  dds_sample_info_t info{};
  ASSERT_TRUE(eventually([&] { return reader.take(got, info) && info.valid_data; }));
  EXPECT_EQ(dds::matched_writer_participant(reader.get(), info.publication_handle),
            dds::participant_guid(a));
  EXPECT_EQ(dds::matched_writer_participant(reader.get(), info.publication_handle + 12345),
            std::nullopt);
}
