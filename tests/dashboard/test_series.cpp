// Binning and the decimating series against answers worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cdlab/dashboard/series.hpp"

using namespace cdlab::dashboard;

TEST(Series, BinMeanKeepsShortVectorsAndAveragesContiguousBins) {
  std::vector<double> out;
  const std::vector<double> v{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  bin_mean(v, 10, out);
  EXPECT_EQ(out, v);
  bin_mean(v, 5, out);
  EXPECT_EQ(out, (std::vector<double>{1.5, 3.5, 5.5, 7.5, 9.5}));
  // 10 over 3 bins: [0,3) [3,6) [6,10)
  bin_mean(v, 3, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_DOUBLE_EQ(out[0], 2.0);
  EXPECT_DOUBLE_EQ(out[1], 5.0);
  EXPECT_DOUBLE_EQ(out[2], 8.5);
  bin_mean({}, 3, out);
  EXPECT_TRUE(out.empty());
  EXPECT_THROW(bin_mean(v, 0, out), std::invalid_argument);
}

TEST(Series, BinExtremeKeepsTheLargestMagnitudeSoALimitViolationShows) {
  std::vector<double> out;
  bin_extreme(std::vector<double>{0.1, -3.0, 2.0, 0.5, 1.0, -1.0}, 3, out);
  EXPECT_EQ(out, (std::vector<double>{-3.0, 2.0, 1.0}));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  bin_extreme(std::vector<double>{1.0, nan, 5.0, 0.0}, 2, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(std::isnan(out[0]));
  EXPECT_EQ(out[1], 5.0);
}

TEST(Series, KeepsEveryMultipleOfAStrideThatDoublesWhenFull) {
  DecimatingSeries<int> s(4);
  for (std::uint64_t k = 0; k < 4; ++k) EXPECT_TRUE(s.push(k, static_cast<int>(k)));
  EXPECT_EQ(s.stride(), 1u);
  // Full: the fifth halves to {0, 2}, stride 2; 4 is a multiple of 2 and is kept.
  EXPECT_TRUE(s.push(4, 4));
  EXPECT_EQ(s.stride(), 2u);
  EXPECT_EQ(s.samples(), (std::vector<std::uint64_t>{0, 2, 4}));
  EXPECT_FALSE(s.push(5, 5));
  EXPECT_TRUE(s.push(6, 6));
  // Pushing 0..99 into capacity 4 leaves the multiples of the smallest power of two 2^j with
  // at most 4 multiples below 100 ... as reached by halving: stride 32 -> {0, 32, 64, 96}.
  DecimatingSeries<int> t(4);
  for (std::uint64_t k = 0; k < 100; ++k) t.push(k, static_cast<int>(k) * 10);
  EXPECT_EQ(t.stride(), 32u);
  EXPECT_EQ(t.samples(), (std::vector<std::uint64_t>{0, 32, 64, 96}));
  EXPECT_EQ(t.values(), (std::vector<int>{0, 320, 640, 960}));
  EXPECT_LE(t.size(), t.capacity());
}

TEST(Series, StaysBoundedWithGapsOldSamplesAndHugeIndices) {
  DecimatingSeries<int> s(2);
  EXPECT_TRUE(s.push(8, 1));
  EXPECT_FALSE(s.push(8, 2));  // not newer
  EXPECT_FALSE(s.push(3, 3));  // older
  EXPECT_TRUE(s.push(16, 4));
  EXPECT_TRUE(s.push(32, 5));  // 8 and 16 share a bucket from stride 32 on: halves until room
  EXPECT_EQ(s.samples(), (std::vector<std::uint64_t>{8, 32}));
  EXPECT_EQ(s.stride(), 32u);
  EXPECT_LE(s.size(), 2u);
  const std::uint64_t big = std::numeric_limits<std::uint64_t>::max() - 1;
  s.push(big / 2 * 2, 6);
  s.push(big, 7);
  EXPECT_LE(s.size(), 2u);
  EXPECT_GE(s.stride(), 1u);
  // 0 and 2^63 lie in distinct buckets of every stride up to 2^63, which cannot double
  // further: only the newest stays, and max shares its bucket.
  DecimatingSeries<int> h(2);
  EXPECT_TRUE(h.push(0, 1));
  EXPECT_TRUE(h.push(std::uint64_t{1} << 63, 2));
  EXPECT_FALSE(h.push(std::numeric_limits<std::uint64_t>::max(), 3));
  EXPECT_EQ(h.samples(), (std::vector<std::uint64_t>{std::uint64_t{1} << 63}));
  s.clear();
  EXPECT_EQ(s.size(), 0u);
  EXPECT_EQ(s.stride(), 1u);
  EXPECT_THROW(DecimatingSeries<int>(1), std::invalid_argument);
}

TEST(Series, ADecimatedStreamKeepsTheFirstSampleOfEachBucket) {
  // About what the display topics give: samples 37 apart, never on a power of two.
  DecimatingSeries<int> s(4);
  std::vector<std::uint64_t> fed;
  for (std::uint64_t k = 5; k < 1000; k += 37) {
    s.push(k, static_cast<int>(k));
    fed.push_back(k);
  }
  ASSERT_EQ(s.size(), 4u);  // a multiples-only rule would have kept almost none of them
  const std::uint64_t st = s.stride();
  EXPECT_EQ(st, 256u);
  // One per bucket of the final stride: the first fed sample in each.
  std::vector<std::uint64_t> expected;
  for (auto k : fed)
    if (expected.empty() || k / st > expected.back() / st) expected.push_back(k);
  EXPECT_EQ(s.samples(), expected);
  EXPECT_EQ(s.samples(), (std::vector<std::uint64_t>{5, 264, 523, 782}));
}

TEST(Series, VectorValuesSurviveHalving) {
  DecimatingSeries<std::vector<double>> s(2);
  for (std::uint64_t k = 0; k < 9; ++k) s.push(k, std::vector<double>(3, static_cast<double>(k)));
  ASSERT_EQ(s.samples(), (std::vector<std::uint64_t>{0, 8}));
  EXPECT_EQ(s.values()[0], (std::vector<double>(3, 0.0)));
  EXPECT_EQ(s.values()[1], (std::vector<double>(3, 8.0)));
}
