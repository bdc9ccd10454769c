// The one number formatter of messages (text_format.hpp): shortest round-trip text, and the
// messages that used their own copies now show the value given (constraints used
// std::to_string: "0.500000", "0.000000" for 1e-7).

#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

#include "cdlab/core/constraints.hpp"
#include "cdlab/core/text_format.hpp"

namespace cdlab::core {
namespace {

TEST(TextFormat, FormatNumberIsShortestRoundTrip) {
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(3.0), "3");
  EXPECT_EQ(format_number(1e-6), "1e-06");
  EXPECT_EQ(format_number(1e-7), "1e-07");
  EXPECT_EQ(format_number(-2.5), "-2.5");
  EXPECT_EQ(format_number(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(format_number(std::numeric_limits<double>::quiet_NaN()), "nan");
  // ostream's 6 digits would say 0.333333 and lose the value.
  const double third = 1.0 / 3.0;
  EXPECT_EQ(std::strtod(format_number(third).c_str(), nullptr), third);
  EXPECT_EQ(format_number(0.1 + 0.2), "0.30000000000000004");
  // fixed and general keep their own contracts.
  EXPECT_EQ(fixed(0.5), "0.5000");
  EXPECT_EQ(general(1.0 / 3.0), "0.3333");
}

TEST(TextFormat, ConstraintMessagesShowTheGivenValue) {
  ConstraintSet cs = ConstraintSet::cs1();
  cs.u_min = 0.5;
  cs.u_max = 1e-7;
  try {
    cs.validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "constraints.CS-1.u_min = 0.5 exceeds u_max = 1e-07");
  }
}

}  // namespace
}  // namespace cdlab::core
