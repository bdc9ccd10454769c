// ProcessModel: the paper-5x5-table1 model (circulant) and a flat-web model (U, V explicit).
#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>

#include "cdlab/core/process_model.hpp"
#include "cdlab/core/pseudo_svd.hpp"

namespace cdlab::core {
namespace {

ProcessModel table1_model() {
  ProcessModel m;
  m.structure = StructureKind::circulant;
  m.n = 5;
  m.parameters = Eigen::Vector3d(1.09, 0.9013, 0.6878);
  m.parameter_covariance = Eigen::Matrix3d::Identity() * 0.01;
  m.gains = circulant_gain_map(5, 3) * m.parameters;
  m.gain_radius = Eigen::Vector3d(0.3920, 0.2772, 0.2772);
  m.confident = {true, true, false};
  return m;
}

TEST(CoreProcessModel, CirculantTable1) {
  const ProcessModel m = table1_model();
  ASSERT_NO_THROW(m.validate());
  const Eigen::MatrixXd g = m.matrix();
  const Eigen::MatrixXd r = real_fourier_matrix(5);
  // G_m = R diag(Lambda) R^T with the expanded gains.
  EXPECT_LT((r * m.direction_gains().asDiagonal() * r.transpose() - g).cwiseAbs().maxCoeff(),
            1e-12);
  EXPECT_DOUBLE_EQ(g(0, 2), 0.6878);
  EXPECT_DOUBLE_EQ(g(0, 4), 0.9013);
  const Eigen::VectorXd dg = m.direction_gains();
  ASSERT_EQ(dg.size(), 5);
  EXPECT_NEAR(dg(0), 4.2682, 1e-4);
  EXPECT_NEAR(dg(1), 0.5342, 1e-4);
  EXPECT_NEAR(dg(2), 0.5342, 1e-4);
  EXPECT_NEAR(dg(3), 0.0567, 1e-4);
  EXPECT_NEAR(dg(4), 0.0567, 1e-4);
  const Eigen::VectorXd dr = m.direction_radius();
  EXPECT_DOUBLE_EQ(dr(4), 0.2772);
  const std::vector<bool> expected_conf = {true, true, true, false, false};
  EXPECT_EQ(m.direction_confident(), expected_conf);
}

TEST(CoreProcessModel, ValidateRejectsInconsistentModels) {
  auto expect_invalid = [](ProcessModel m, const char* field) {
    try {
      m.validate();
      ADD_FAILURE() << "accepted invalid " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  ProcessModel m = table1_model();
  m.tau = 0.0;
  expect_invalid(m, "tau");
  m = table1_model();
  m.theta = -0.1;
  expect_invalid(m, "theta");
  m = table1_model();
  m.gains = Eigen::VectorXd::Ones(5);  // circulant wants the 3 distinct gains
  expect_invalid(m, "gains");
  m = table1_model();
  m.gain_radius(1) = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(m, "gain_radius");
  m = table1_model();
  m.confident.pop_back();
  expect_invalid(m, "confident");
  m = table1_model();
  m.parameter_covariance = Eigen::Matrix2d::Identity();
  expect_invalid(m, "parameter_covariance");
  m = table1_model();
  m.parameters = Eigen::VectorXd::Ones(4);  // m > n/2 + 1
  m.parameter_covariance.resize(0, 0);
  expect_invalid(m, "parameters");
  m = table1_model();
  m.noise_variance = -1.0;
  expect_invalid(m, "noise_variance");
}

TEST(CoreProcessModel, NonCirculantUsesDirections) {
  Eigen::MatrixXd g(4, 4);
  g << 1.0, 0.6, 0.1, 0.0,  //
      0.6, 1.0, 0.6, 0.1,   //
      0.1, 0.6, 1.0, 0.6,   //
      0.0, 0.1, 0.6, 0.9;
  const PseudoSvd p = pseudo_svd(g);
  ProcessModel m;
  m.structure = StructureKind::toeplitz;
  m.n = 4;
  m.parameters = Eigen::Vector3d(1.0, 0.6, 0.1);
  m.gains = p.gains;
  m.gain_radius = Eigen::VectorXd::Constant(4, 0.1);
  m.confident = {true, true, true, false};
  m.u = p.u;
  m.v = p.v;
  ASSERT_NO_THROW(m.validate());
  EXPECT_LT((m.matrix() - g).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(m.direction_gains(), p.gains);
  EXPECT_EQ(m.direction_confident(), m.confident);
  m.v.resize(3, 4);
  EXPECT_THROW(m.validate(), std::invalid_argument);
}

// A model from the network is also bounded against the plant it is for: the n of the plant,
// theta and tau in samples, magnitudes a controller can invert (findings of fuzz_model).
TEST(CoreProcessModel, ValidateForBoundsAModelAgainstThePlant) {
  const ProcessModel ok = table1_model();
  EXPECT_NO_THROW(ok.validate_for(5, 0.1));
  EXPECT_NO_THROW(ok.validate_for(0, 0.0));  // nothing known: validate() only
  const auto refused = [](ProcessModel m, int n, const char* field) {
    try {
      m.validate_for(n, 0.1);
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      return;
    }
    ADD_FAILURE() << field << " accepted";
  };
  refused(ok, 6, "n = 5 but the plant has n = 6");
  ProcessModel m = ok;
  m.theta = 0.1 * 1e5 * 1.01;  // just over 1e5 samples
  refused(m, 5, "theta");
  m = ok;
  m.theta = 1e150;
  refused(m, 5, "theta");
  m = ok;
  m.tau = std::numeric_limits<double>::max();
  refused(m, 5, "tau");
  m = ok;
  m.tau = 6e-322;  // subnormal: Ts / tau is infinite
  refused(m, 5, "tau");
  m = ok;
  m.gains(0) = 1e300;
  refused(m, 5, "gains");
  m = ok;
  m.gains(1) = 5e-324;
  m.gain_radius(1) = 0.0;
  m.confident[1] = true;
  refused(m, 5, "gains[1]");
  m.confident[1] = false;  // an unsure tiny gain is not inverted: fine
  EXPECT_NO_THROW(m.validate_for(5, 0.1));

  ProcessModel g;  // a general model: directions must look like orthonormal columns
  g.structure = StructureKind::general;
  g.n = 2;
  g.parameters = Eigen::VectorXd::Zero(4);
  g.gains = Eigen::Vector2d(1.0, 0.5);
  g.gain_radius = Eigen::Vector2d(0.1, 0.1);
  g.confident = {true, true};
  g.u = Eigen::Matrix2d::Identity();
  g.v = Eigen::Matrix2d::Identity();
  EXPECT_NO_THROW(g.validate_for(2, 0.1));
  g.v *= 1e150;
  refused(g, 2, "u/v");
}

}  // namespace
}  // namespace cdlab::core
