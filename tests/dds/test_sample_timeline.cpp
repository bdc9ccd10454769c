// dds::SampleTimeline, the --timeline recorder of cdlab-plant and cdlab-controller: bounded
// storage (records past the capacity are counted, not stored, and nothing is allocated while
// marking), the order of the marks, the file format read back exactly, and malformed files
// refused with the line and the field named.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "alloc_counter.hpp"
#include "cdlab/dds/sample_timeline.hpp"

namespace cdlab::dds {
namespace {

using E = TimelineEvent;

std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    (void)parse_timeline(in, "t.txt");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return {};
}

TEST(SampleTimeline, EveryEventHasADistinctNameThatMapsBack) {
  for (std::size_t i = 0; i < kTimelineEvents; ++i) {
    const auto e = static_cast<TimelineEvent>(i);
    EXPECT_EQ(event_from_name(event_name(e)), e) << i;
  }
  EXPECT_EQ(event_name(E::profile_write), "profile_write");
  EXPECT_EQ(event_name(E::profile_received), "profile_received");
  EXPECT_FALSE(event_from_name("Profile_write"));
  EXPECT_FALSE(event_from_name(""));
}

TEST(SampleTimeline, KeepsTheFirstCapacityRecordsInOrderAndCountsTheRest) {
  SampleTimeline t("plant", 5);
  EXPECT_EQ(t.capacity(), 5u);
  for (std::uint64_t k = 0; k < 8; ++k) t.mark_at(E::command_taken, k, 1000 + 10 * k);
  ASSERT_EQ(t.records().size(), 5u);
  EXPECT_EQ(t.dropped(), 3u);
  for (std::uint64_t k = 0; k < 5; ++k) {
    EXPECT_EQ(t.records()[k].k, k);
    EXPECT_EQ(t.records()[k].t_ns, static_cast<std::int64_t>(1000 + 10 * k));
    EXPECT_EQ(t.records()[k].event, E::command_taken);
  }
}

TEST(SampleTimeline, MarksReadAMonotonicClockInCallOrder) {
  SampleTimeline t("controller", 100);
  for (int i = 0; i < 50; ++i) t.mark(i % 2 ? E::step_done : E::profile_taken, 7);
  ASSERT_EQ(t.records().size(), 50u);
  for (std::size_t i = 1; i < 50; ++i) EXPECT_GE(t.records()[i].t_ns, t.records()[i - 1].t_ns) << i;
  // CLOCK_MONOTONIC read directly agrees with the marks (same clock, not an epoch of our own).
  const std::int64_t after = SampleTimeline::now();
  EXPECT_GE(after, t.records().back().t_ns);
  EXPECT_LT(after - t.records().front().t_ns, std::int64_t{10'000'000'000});
}

TEST(SampleTimeline, MarkingAllocatesNothingEvenPastTheCapacity) {
  if (!test::allocation_counting_available()) GTEST_SKIP() << "no allocation counter";
  SampleTimeline t("plant", 1000);
  const long before = test::allocation_count();
  for (std::uint64_t k = 0; k < 3000; ++k) t.mark(E::integrated, k);
  EXPECT_EQ(test::allocation_count() - before, 0);
  EXPECT_EQ(t.dropped(), 2000u);
}

TEST(SampleTimeline, RefusesBadNamesAndCapacities) {
  EXPECT_THROW(SampleTimeline("", 10), std::invalid_argument);
  EXPECT_THROW(SampleTimeline("plant node", 10), std::invalid_argument);
  EXPECT_THROW(SampleTimeline("Plant", 10), std::invalid_argument);
  EXPECT_THROW(SampleTimeline("plant", 0), std::invalid_argument);
  EXPECT_THROW(SampleTimeline("plant", SampleTimeline::kMaxCapacity + 1), std::invalid_argument);
  try {
    SampleTimeline("plant", 0);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("got 0"), std::string::npos) << e.what();
  }
}

TEST(SampleTimeline, FileRoundTripIsExact) {
  SampleTimeline t("plant", 4);
  t.mark_at(E::profile_write, 0, -5);  // any int64 survives, also below zero
  t.mark_at(E::profile_written, 0, 9'223'372'036'854'775'807LL);
  t.mark_at(E::integrated, 18'446'744'073'709'551'615ULL, 42);
  t.mark_at(E::applied_written, 3, 0);
  t.mark_at(E::applied_write, 4, 1);  // dropped
  std::stringstream s;
  t.write(s);
  const TimelineFile f = parse_timeline(s, "mem");
  EXPECT_EQ(f.process, "plant");
  EXPECT_EQ(f.dropped, 1u);
  ASSERT_EQ(f.records.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(f.records[i], t.records()[i]) << i;
}

TEST(SampleTimeline, FileFormatIsTheDocumentedText) {
  SampleTimeline t("controller", 2);
  t.mark_at(E::step_done, 12, 345);
  std::ostringstream s;
  t.write(s);
  EXPECT_EQ(s.str(), "cdlab-timeline 1 controller 1 0\n12 step_done 345\n");
}

TEST(SampleTimeline, RecorderCreatesTheFileAtOnceAndWritesItOnFlush) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("cdlab-timeline-test-" + std::to_string(::getpid()) + ".txt");
  {
    TimelineRecorder r(path.string(), "plant", 16);
    EXPECT_TRUE(std::filesystem::exists(path));
    r.timeline().mark_at(E::limits_done, 2, 77);
    r.flush();
  }
  std::ifstream in(path);
  const TimelineFile f = parse_timeline(in, path.string());
  ASSERT_EQ(f.records.size(), 1u);
  EXPECT_EQ(f.records[0], (TimelineRecord{2, 77, E::limits_done}));
  std::filesystem::remove(path);

  try {
    TimelineRecorder r("/nonexistent-dir/x.txt", "plant", 16);
    FAIL() << "an uncreatable file was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--timeline /nonexistent-dir/x.txt"), std::string::npos)
        << e.what();
  }
}

TEST(SampleTimeline, MalformedFilesNameTheLineAndTheField) {
  EXPECT_NE(error_of("").find("empty"), std::string::npos);
  EXPECT_NE(error_of("hello\n").find("line 1: not a cdlab-timeline header"), std::string::npos);
  EXPECT_NE(error_of("cdlab-timeline 2 plant 0 0\n").find("line 1: unknown format version"),
            std::string::npos);
  EXPECT_NE(error_of("cdlab-timeline 1 Plant 0 0\n").find("line 1: process"), std::string::npos);
  EXPECT_NE(error_of("cdlab-timeline 1 plant x 0\n").find("line 1: the record count"),
            std::string::npos);
  EXPECT_NE(error_of("cdlab-timeline 1 plant 1 0\n1 integrated 5 6\n").find("line 2: not"),
            std::string::npos);
  EXPECT_NE(error_of("cdlab-timeline 1 plant 1 0\n-1 integrated 5\n").find("line 2: k"),
            std::string::npos);
  EXPECT_NE(error_of("cdlab-timeline 1 plant 1 0\n1 secret_text 5\n").find("line 2: unknown event"),
            std::string::npos);
  // The offending text itself is never echoed.
  EXPECT_EQ(error_of("cdlab-timeline 1 plant 1 0\n1 secret_text 5\n").find("secret_text"),
            std::string::npos);
  EXPECT_NE(error_of("cdlab-timeline 1 plant 1 0\n1 integrated 99999999999999999999\n")
                .find("line 2: t_ns"),
            std::string::npos);
  EXPECT_NE(error_of("cdlab-timeline 1 plant 2 0\n1 integrated 5\n").find("1 records, the header"),
            std::string::npos);
  EXPECT_NE(error_of("cdlab-timeline 1 plant 1 0\n1 integrated 5\n2 integrated 6\n")
                .find("line 3: more records"),
            std::string::npos);
  EXPECT_NE(error_of("cdlab-timeline 1 plant 1 0\n" + std::string(200, '1') + "\n")
                .find("line 2: longer than 128"),
            std::string::npos);
}

TEST(SampleTimeline, ParseBoundsTheRecordCountBeforeReadingThem) {
  std::istringstream in("cdlab-timeline 1 plant 1000000 0\n");
  try {
    (void)parse_timeline(in, "big", 1000);
    FAIL() << "accepted more records than allowed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("more than the 1000 allowed"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace cdlab::dds
