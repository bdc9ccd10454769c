// Oracle arms ([[arms]] model = "true"): the key's parsing, and config::true_model against the
// plant matrices built here by hand from the definitions in core/structure.hpp (never through
// the structures or pseudo_svd the function itself uses), for every plant structure.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "cdlab/config/controllers.hpp"
#include "cdlab/config/scenario.hpp"
#include "cdlab/config/true_model.hpp"
#include "cdlab/controllers/builtin.hpp"

using namespace cdlab::config;

namespace {

std::string plant(const std::string& body) {
  return "[scenario]\nname = \"t\"\n[plant]\n" + body + "tau = 1.5\ntheta = 2.0\n";
}

const char* kTwoArms = R"([[arms]]
controller = "qpf"
[[arms]]
name = "qpf-true"
controller = "qpf"
model = "true"
)";

std::vector<double> sorted(const Eigen::VectorXd& v) {
  std::vector<double> out(v.data(), v.data() + v.size());
  std::sort(out.begin(), out.end());
  return out;
}

void expect_orthonormal(const Eigen::MatrixXd& q, const char* what) {
  ASSERT_EQ(q.rows(), q.cols()) << what;
  EXPECT_LT(
      (q.transpose() * q - Eigen::MatrixXd::Identity(q.rows(), q.cols())).cwiseAbs().maxCoeff(),
      1e-12)
      << what;
}

void expect_common(const cdlab::core::ProcessModel& m, const Scenario& s) {
  EXPECT_EQ(m.n, s.plant.n);
  EXPECT_EQ(m.structure, s.plant.structure);
  EXPECT_EQ(m.version, 1u);
  EXPECT_EQ(m.tau, 1.5);
  EXPECT_EQ(m.theta, 2.0);
  EXPECT_EQ(m.noise_variance, s.plant.noise_variance);
  EXPECT_EQ(m.gain_radius, Eigen::VectorXd::Zero(m.gains.size()));
  EXPECT_EQ(m.parameter_covariance.size(), 0);
  EXPECT_NO_THROW(m.validate_for(s.plant.n, s.plant.sample_time));
}

/// Every built-in controller kind designs on the model without complaint.
void expect_designable(const Scenario& s, const cdlab::core::ProcessModel& m) {
  const auto& registry = cdlab::controllers::builtin_controllers();
  for (const auto& kind : registry.kinds()) {
    Scenario t = s;
    ControllerSpec spec;
    spec.name = kind;
    spec.kind = kind;
    t.controllers[kind] = spec;
    auto c = build_controller(registry, t, kind, "CS-1");
    EXPECT_NO_THROW(c->set_model(m)) << kind;
    EXPECT_TRUE(c->has_model()) << kind;
  }
}

}  // namespace

TEST(ConfigOracle, ArmModelKey) {
  const Scenario s = parse_scenario(plant("n = 5\nparameters = [1.0, 0.5]\n") + kTwoArms, "t.toml");
  ASSERT_EQ(s.run.arms.size(), 2u);
  EXPECT_EQ(s.run.arms[0].model, "identified");  // the default: the paper's arms
  EXPECT_EQ(s.run.arms[1].model, "true");
  const Scenario e = parse_scenario(plant("n = 5\nparameters = [1.0, 0.5]\n") +
                                        "[[arms]]\ncontroller = \"qpf\"\nmodel = \"identified\"\n",
                                    "t.toml");
  EXPECT_EQ(e.run.arms[0].model, "identified");

  const auto error_of = [](const std::string& value) {
    try {
      parse_scenario(plant("n = 5\nparameters = [1.0, 0.5]\n") + kTwoArms +
                         "[[arms]]\nname = \"x\"\ncontroller = \"svd\"\nmodel = " + value + "\n",
                     "t.toml");
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.key(), "arms[2].model") << e.what();
      return std::string(e.what());
    }
    ADD_FAILURE() << "model = " << value << " accepted";
    return std::string();
  };
  const std::string wrong = error_of("\"True\"");
  EXPECT_NE(wrong.find("got \"True\""), std::string::npos) << wrong;
  EXPECT_NE(wrong.find("\"identified\" or \"true\""), std::string::npos) << wrong;
  EXPECT_NE(error_of("\"\"").find("got \"\""), std::string::npos);
  EXPECT_NE(error_of("true").find("must be a string"), std::string::npos);  // a TOML boolean
  // A value that would break the message's line is described, not quoted.
  const std::string odd = error_of("\"a\\nb\"");
  EXPECT_EQ(odd.find('\n'), std::string::npos) << odd;
  EXPECT_NE(odd.find("3 bytes"), std::string::npos) << odd;
  const std::string longer = error_of("\"" + std::string(500, 'x') + "\"");
  EXPECT_LT(longer.size(), 200u) << longer;
}

// Circulant: G_ij = c_{min(|i-j|, n-|i-j|)+1}; its eigenvalues are the gains expanded over the
// Fourier pairs, and the model's matrix is G.
TEST(ConfigOracle, TrueModelOfACirculantPlant) {
  const Scenario s =
      parse_scenario(plant("n = 8\nparameters = [1.0, -0.45, 0.12]\n") + kTwoArms, "t.toml");
  const int n = 8;
  const std::vector<double> c{1.0, -0.45, 0.12};
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int d = std::min(std::abs(i - j), n - std::abs(i - j));
      if (d < 3) g(i, j) = c[static_cast<std::size_t>(d)];
    }
  const auto m = true_model(s);
  expect_common(m, s);
  EXPECT_EQ(m.parameters, s.plant.parameters);
  EXPECT_EQ(m.u.size(), 0);  // U = V = R, known a priori
  ASSERT_EQ(m.gains.size(), n / 2 + 1);
  // lambda_k = sum over offsets d = 0..n-1 of c_{min(d, n-d)+1} cos(2 pi k d / n): the
  // eigenvalue of a circulant for the Fourier vector of frequency k.
  for (int k = 0; k <= n / 2; ++k) {
    double lambda = 0;
    for (int d = 0; d < n; ++d) {
      const int dist = std::min(d, n - d);
      if (dist < 3) lambda += c[static_cast<std::size_t>(dist)] * std::cos(2 * M_PI * k * d / n);
    }
    EXPECT_NEAR(m.gains(k), lambda, 1e-14) << "k = " << k;
  }
  EXPECT_LT((m.matrix() - g).cwiseAbs().maxCoeff(), 1e-14);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(g);
  const auto want = sorted(eig.eigenvalues());
  const auto got = sorted(m.direction_gains());
  for (int i = 0; i < n; ++i) EXPECT_NEAR(got[i], want[i], 1e-12);
  EXPECT_TRUE(std::all_of(m.confident.begin(), m.confident.end(), [](bool b) { return b; }));
  expect_designable(s, m);
}

// Toeplitz (no wrap-around): G_ij = c_{|i-j|+1}; symmetric, so U = V = its eigenvectors and the
// gains its signed eigenvalues.
TEST(ConfigOracle, TrueModelOfAToeplitzPlant) {
  const Scenario s = parse_scenario(
      plant("n = 7\nstructure = \"toeplitz\"\nparameters = [1.0, 0.6, -0.2]\n") + kTwoArms,
      "t.toml");
  const int n = 7;
  const std::vector<double> c{1.0, 0.6, -0.2};
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (std::abs(i - j) < 3) g(i, j) = c[static_cast<std::size_t>(std::abs(i - j))];
  const auto m = true_model(s);
  expect_common(m, s);
  EXPECT_EQ(m.parameters, s.plant.parameters);
  ASSERT_EQ(m.gains.size(), n);
  expect_orthonormal(m.u, "u");
  expect_orthonormal(m.v, "v");
  EXPECT_LT((m.u - m.v).cwiseAbs().maxCoeff(), 1e-15);  // symmetric: signed, U = V
  EXPECT_LT((m.matrix() - g).cwiseAbs().maxCoeff(), 1e-12);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(g);
  const auto want = sorted(eig.eigenvalues());
  const auto got = sorted(m.gains);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(got[i], want[i], 1e-12);
  EXPECT_LT(want.front(), 0.0);  // this plant has a negative gain: the sign must be kept
  expect_designable(s, m);
}

// General (nonsymmetric): the ordinary SVD, gains = the singular values; parameters row by row,
// as least squares estimates them.
TEST(ConfigOracle, TrueModelOfAGeneralPlant) {
  const Scenario s = parse_scenario(plant(R"(n = 4
structure = "general"
matrix = [[1.0, 0.3, 0.0, 0.1],
          [0.2, 0.9, 0.4, 0.0],
          [0.0, 0.1, 1.1, 0.5],
          [0.3, 0.0, 0.2, 0.8]]
)") + "[identification]\ntests = 4\nactuators_per_test = [[0], [1], [2], [3]]\n" +
                                        kTwoArms,
                                    "t.toml");
  Eigen::MatrixXd g(4, 4);
  g << 1.0, 0.3, 0.0, 0.1, 0.2, 0.9, 0.4, 0.0, 0.0, 0.1, 1.1, 0.5, 0.3, 0.0, 0.2, 0.8;
  const auto m = true_model(s);
  expect_common(m, s);
  ASSERT_EQ(m.parameters.size(), 16);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) EXPECT_EQ(m.parameters(4 * i + j), g(i, j));
  expect_orthonormal(m.u, "u");
  expect_orthonormal(m.v, "v");
  EXPECT_LT((m.matrix() - g).cwiseAbs().maxCoeff(), 1e-12);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(g);
  const auto want = sorted(svd.singularValues());
  const auto got = sorted(m.gains.cwiseAbs());
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(got[i], want[i], 1e-12);
  expect_designable(s, m);
}

// A plant with a direction it cannot move: n = 3, c = [1, 1] is the all-ones matrix (gains 3
// and a double 0, which the gain map computes as 1 + 2 cos(2 pi / 3), zero up to rounding). No
// model knows the sign of a zero gain, so the truth does not claim to.
TEST(ConfigOracle, ZeroTrueGainHasNoKnownSign) {
  const Scenario s = parse_scenario(plant("n = 3\nparameters = [1.0, 1.0]\n") + kTwoArms, "t.toml");
  const auto m = true_model(s);
  ASSERT_EQ(m.gains.size(), 2);
  EXPECT_NEAR(m.gains(0), 3.0, 1e-15);
  EXPECT_LT(std::abs(m.gains(1)), 1e-14);
  EXPECT_TRUE(m.confident[0]);
  EXPECT_FALSE(m.confident[1]);
  expect_designable(s, m);
  // The same for a Toeplitz plant of rank 1 (the all-ones 3 x 3 as a band of width 3).
  const Scenario t = parse_scenario(
      plant("n = 3\nstructure = \"toeplitz\"\nparameters = [1.0, 1.0, 1.0]\n") + kTwoArms,
      "t.toml");
  const auto mt = true_model(t);
  EXPECT_EQ(std::count(mt.confident.begin(), mt.confident.end(), true), 1);
  expect_designable(t, mt);
}

// The shipped paper-5x5's truth: c = [1, 0.9, 0.7] and the paper's true gains 4.2, 0.4236,
// -0.0236 (the last one negative: the sign the identification gets wrong).
TEST(ConfigOracle, TrueModelOfPaper5x5) {
  const Scenario s = load_scenario("paper-5x5");
  const auto m = true_model(s);
  EXPECT_EQ(m.parameters, (Eigen::VectorXd(3) << 1.0, 0.9, 0.7).finished());
  ASSERT_EQ(m.gains.size(), 3);
  EXPECT_NEAR(m.gains(0), 4.2, 1e-12);
  EXPECT_NEAR(m.gains(1), 0.4236, 1e-4);
  EXPECT_NEAR(m.gains(2), -0.0236, 1e-4);
  EXPECT_TRUE(std::all_of(m.confident.begin(), m.confident.end(), [](bool b) { return b; }));
  EXPECT_EQ(m.tau, s.plant.tau);
  EXPECT_EQ(m.theta, s.plant.theta);
}
