// The shipped industrial-size scenarios (paper-machine-240, wide-1000): their plants are the
// documented flat sheets, and their parameters are the Gorinevsky-Heaven response the files'
// comments name, recomputed here from the formula.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "cdlab/config/scenario.hpp"

using namespace cdlab;

namespace {

// b(x) = (g/2) [exp(-a (x + beta xi)^2 / xi^2) cos(pi (x + beta xi) / xi)
//             + exp(-a (x - beta xi)^2 / xi^2) cos(pi (x - beta xi) / xi)]
double gorinevsky_heaven(double x, double g, double xi, double a, double beta) {
  const auto lobe = [&](double u) {
    return std::exp(-a * u * u / (xi * xi)) * std::cos(std::numbers::pi * u / xi);
  };
  return g / 2 * (lobe(x + beta * xi) + lobe(x - beta * xi));
}

// The values the scenario files document: g = 1, xi = 3 spacings, a = 2, beta = 0.1.
double shape(double x) { return gorinevsky_heaven(x, 1.0, 3.0, 2.0, 0.1); }

void expect_industrial_sheet(const std::string& name, int n) {
  SCOPED_TRACE(name);
  const config::Scenario s = config::load_scenario(name);
  const auto& p = s.plant;
  EXPECT_EQ(s.name, name);
  ASSERT_EQ(p.n, n);
  EXPECT_EQ(p.structure, core::StructureKind::toeplitz);

  // c_j = b(j - 1), truncated where |b| < 1% of the peak: b(4) is 2.1% of it, b(5) 0.16%.
  constexpr int m = 5;
  ASSERT_EQ(p.parameters.size(), m);
  const double peak = shape(0);
  for (int j = 0; j < m; ++j)
    EXPECT_NEAR(p.parameters(j), shape(j), 1e-15) << "c_" << j + 1;  // printed with 17 digits
  EXPECT_GE(std::abs(shape(m - 1)), 0.01 * peak);
  EXPECT_LT(std::abs(shape(m)), 0.01 * peak);

  // A negative side lobe of 10-25% of the peak, the slice-lip / dilution shape.
  const double lobe = p.parameters.minCoeff();
  EXPECT_LT(lobe, 0.0);
  EXPECT_GT(-lobe / p.parameters(0), 0.10);
  EXPECT_LT(-lobe / p.parameters(0), 0.25);
  EXPECT_DOUBLE_EQ(p.parameters.maxCoeff(), p.parameters(0));

  // Banded symmetric Toeplitz, truncated at the edges: G_ij = c_{|i-j|+1} for |i-j| < m.
  const Eigen::MatrixXd g = p.true_matrix();
  ASSERT_EQ(g.rows(), n);
  ASSERT_EQ(g.cols(), n);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k) {
      const int d = std::abs(i - k);
      ASSERT_EQ(g(i, k), d < m ? p.parameters(d) : 0.0) << "G(" << i << ", " << k << ")";
    }
  // The edge effect: an edge actuator lacks the neighbours beyond the sheet, so its row sums
  // to less than the interior's c_1 + 2 (c_2 + ... + c_m).
  const double interior = p.parameters(0) + 2 * p.parameters.tail(m - 1).sum();
  EXPECT_NEAR(g.row(n / 2).sum(), interior, 1e-14);
  EXPECT_GT(interior - g.row(0).sum(), 0.05);  // c_2 + ... + c_m = 0.08

  // A symmetric Toeplitz matrix's eigenvalues lie within the range of its symbol
  // f(nu) = c_1 + 2 sum_j c_j cos(2 pi nu (j - 1)): the comments' 0.018 .. 1.81.
  double f_min = 1e300, f_max = -1e300;
  for (int k = 0; k <= 2000; ++k) {
    const double nu = 0.5 * k / 2000;
    double f = p.parameters(0);
    for (int j = 1; j < m; ++j) f += 2 * p.parameters(j) * std::cos(2 * std::numbers::pi * nu * j);
    f_min = std::min(f_min, f);
    f_max = std::max(f_max, f);
  }
  EXPECT_NEAR(f_min, 0.0181, 5e-4);
  EXPECT_NEAR(f_max, 1.8065, 5e-4);
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(g).eigenvalues();
  EXPECT_GE(ev.minCoeff(), f_min - 1e-9);
  EXPECT_LE(ev.maxCoeff(), f_max + 1e-9);

  // A flat sheet: no wrap-around in the constraints, a flat disturbance.
  for (const char* cs : {"CS-1", "CS-2"}) EXPECT_FALSE(s.constraint_set(cs).periodic) << cs;
  EXPECT_DOUBLE_EQ(s.constraint_set("CS-1").u_max, 1.0);
  EXPECT_DOUBLE_EQ(s.constraint_set("CS-2").u_max, 10.0);
  EXPECT_EQ(s.disturbance.kind, "flat-ar1");

  // Bump tests: the stepped actuators' responses (m - 1 either side) neither overlap nor
  // reach an edge, so each test sees every response whole.
  const auto& act = s.identification.actuators;
  ASSERT_GE(act.size(), 2u);
  EXPECT_TRUE(std::is_sorted(act.begin(), act.end()));
  EXPECT_GE(act.front(), m - 1);
  EXPECT_LE(act.back(), n - m);
  for (std::size_t i = 1; i < act.size(); ++i) EXPECT_GT(act[i] - act[i - 1], 2 * (m - 1));

  ASSERT_EQ(s.run.arms.size(), 4u);
  const char* arms[] = {"svd", "qpf-cs1", "qpf-cs2", "loopshaping"};
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(s.run.arms[i].name, arms[i]);
}

}  // namespace

TEST(ConfigIndustrialScenarios, PaperMachine240IsTheDocumentedFlatSheet) {
  expect_industrial_sheet("paper-machine-240", 240);
  EXPECT_EQ(config::load_scenario("paper-machine-240").identification.actuators,
            (std::vector<int>{20, 60, 100, 140, 180, 220}));
}

TEST(ConfigIndustrialScenarios, Wide1000IsTheSameSheetAt1000Actuators) {
  expect_industrial_sheet("wide-1000", 1000);
  const auto s = config::load_scenario("wide-1000");
  EXPECT_EQ(s.identification.actuators.size(), 25u);
  // Same shape, constraint sets, disturbance and run rule as paper-machine-240.
  const auto p = config::load_scenario("paper-machine-240");
  EXPECT_EQ(s.plant.parameters, p.plant.parameters);
  EXPECT_DOUBLE_EQ(s.disturbance.rho, p.disturbance.rho);
  EXPECT_DOUBLE_EQ(s.disturbance.sigma, p.disturbance.sigma);
  EXPECT_DOUBLE_EQ(s.run.max_duration, p.run.max_duration);
  EXPECT_DOUBLE_EQ(s.run.settle_window, p.run.settle_window);
}
