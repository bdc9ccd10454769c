// dds::from_message on ProcessModel samples whose sizes a 32-bit product gets wrong: found by
// fuzz_model (n = 65537 with u of 131073 values made a 34 GB matrix read past the sequence).

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "cdlab/dds/convert.hpp"
#include "cdlab/dds/sample.hpp"

namespace cdlab::dds {
namespace {

void point(dds_sequence_double& seq, std::vector<double>& data) {
  seq._buffer = data.data();
  seq._length = seq._maximum = static_cast<std::uint32_t>(data.size());
  seq._release = false;
}

cdlab_msg_ProcessModel message() {
  cdlab_msg_ProcessModel msg{};
  msg.structure = cdlab_msg_STRUCTURE_GENERAL;
  msg.tau = 1.0;
  msg.theta = 1.0;
  msg.noise_variance = 0.04;
  return msg;
}

void expect_refused(const cdlab_msg_ProcessModel& msg, const std::string& field) {
  try {
    (void)from_message(msg);
    FAIL() << "accepted; expected a refusal naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(ConvertProcessModel, DirectionsOfAWrappedSquareLengthAreRefused) {
  // 65537^2 = 2^32 + 131073: in 32 bits the expected length of u is 131073.
  std::vector<double> u(131073, 0.0);
  cdlab_msg_ProcessModel msg = message();
  msg.n = 65537;
  point(msg.u, u);
  expect_refused(msg, "ProcessModel.u");
  msg.u = {};
  point(msg.v, u);
  expect_refused(msg, "ProcessModel.v");
}

TEST(ConvertProcessModel, CovarianceOfAWrappedSquareLengthIsRefused) {
  std::vector<double> params(65537, 0.5), cov(131073, 0.0);
  cdlab_msg_ProcessModel msg = message();
  msg.structure = cdlab_msg_STRUCTURE_CIRCULANT;
  msg.n = 5;
  point(msg.parameters, params);
  point(msg.parameter_covariance, cov);
  expect_refused(msg, "ProcessModel.parameter_covariance");
}

TEST(ConvertProcessModel, RowMajorDirectionsAndCovarianceRoundTrip) {
  // A 3x3 general model with distinct entries, so a transposition or an offset would show.
  std::vector<double> params{1.0, 0.5, 0.25}, cov{1, 2, 3, 4, 5, 6, 7, 8, 9};
  std::vector<double> gains{3.0, 2.0, 1.0}, radius{0.1, 0.2, 0.3};
  std::vector<double> u{0, 1, 0, 1, 0, 0, 0, 0, 1}, v{1, 0, 0, 0, 0, 1, 0, 1, 0};
  bool confident[3] = {true, true, false};
  cdlab_msg_ProcessModel msg = message();
  msg.n = 3;
  point(msg.parameters, params);
  point(msg.parameter_covariance, cov);
  point(msg.gains, gains);
  point(msg.gain_radius, radius);
  point(msg.u, u);
  point(msg.v, v);
  msg.confident._buffer = confident;
  msg.confident._length = msg.confident._maximum = 3;
  const core::ProcessModel m = from_message(msg);
  ASSERT_EQ(m.n, 3);
  EXPECT_EQ(m.parameter_covariance(0, 2), 3.0);
  EXPECT_EQ(m.parameter_covariance(2, 0), 7.0);
  EXPECT_EQ(m.u(0, 1), 1.0);
  EXPECT_EQ(m.u(1, 0), 1.0);
  EXPECT_EQ(m.v(1, 2), 1.0);
  EXPECT_EQ(m.v(2, 1), 1.0);
  EXPECT_EQ(m.v(1, 1), 0.0);
  EXPECT_EQ(m.confident, (std::vector<bool>{true, true, false}));
}

}  // namespace
}  // namespace cdlab::dds
