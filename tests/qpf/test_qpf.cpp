// QPF controller (docs/DESIGN.md §6) against closed forms, an exact discrete plant and exact
// solutions of the same constrained least-squares problem.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <Eigen/SparseLU>

#include "cdlab/core/disturbance.hpp"
#include "cdlab/qpf/cholesky.hpp"
#include "cdlab/qpf/sparse_ldlt.hpp"
#include "qpf_test_support.hpp"

namespace cdlab::qpf::test {
namespace {

constexpr double kTs = 0.1;
constexpr std::uint64_t kSeed = 19970101;

const Eigen::VectorXd kTrue5 = vec({1.0, 0.9, 0.7});
const Eigen::VectorXd kTable1 = vec({1.0900, 0.9013, 0.6878});

Eigen::VectorXd disturbance(int n, double rho, double sigma_d, std::uint64_t seed = kSeed) {
  core::Rng rng(seed);
  return core::periodic_ar1(n, rho, sigma_d, rng);
}

// ---------------------------------------------------------------------------------------------
// The allocation-free Cholesky against Eigen's LLT, across the panel/tile boundaries.

TEST(QpfCholesky, MatchesEigenLltAndSolves) {
  core::Rng rng(7);
  for (int n : {1, 5, 63, 64, 65, 200, 333}) {
    Eigen::MatrixXd x(n, n);
    core::gaussian_noise(rng, 1.0, x.reshaped());
    const Eigen::MatrixXd h = x * x.transpose() + 1e-3 * Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd f = h;
    ASSERT_TRUE(cholesky_in_place(f)) << n;
    const Eigen::MatrixXd l = f.triangularView<Eigen::Lower>();
    const Eigen::MatrixXd ref = h.llt().matrixL();
    EXPECT_LT((l - ref).norm(), 1e-10 * ref.norm()) << n;
    Eigen::VectorXd b(n);
    core::gaussian_noise(rng, 1.0, b);
    Eigen::VectorXd sol = b;
    cholesky_solve_in_place(f, sol);
    EXPECT_LT((h * sol - b).norm(), 1e-8 * b.norm() * h.norm()) << n;
  }
  Eigen::MatrixXd indefinite = Eigen::MatrixXd::Identity(70, 70);
  indefinite(66, 66) = -1.0;
  EXPECT_FALSE(cholesky_in_place(indefinite));
}

// The sparse LDL^T against Eigen's dense LLT on periodic banded matrices (the QPF's circulant
// Hessians: a band with wrap-around corners), with only part of the pattern nonzero (the
// inactive rows' slots are explicit zeros), refactored on the same pattern with new values.
TEST(QpfSparseLdlt, MatchesDenseSolveOnPeriodicBandAndRefactors) {
  core::Rng rng(11);
  for (int n : {1, 7, 60, 500}) {
    const int w = std::min(4, n - 1);
    Eigen::SparseMatrix<double> pattern(n, n);
    std::vector<Eigen::Triplet<double>> t;
    for (int i = 0; i < n; ++i) {
      for (int d = 0; d <= w; ++d) t.emplace_back(i, (i + d) % n, 1.0);
    }
    pattern.setFromTriplets(t.begin(), t.end());
    SparseLdlt ldlt;
    ldlt.analyze(pattern);
    EXPECT_LE(ldlt.factor_nonzeros(), static_cast<Eigen::Index>(n) * 2 * w + 1) << n;
    for (int round = 0; round < 2; ++round) {
      // A periodic band: x x^T restricted to the band plus a dominant diagonal is SPD;
      // the second round leaves every other off-diagonal slot zero.
      Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
      Eigen::VectorXd r(n);
      core::gaussian_noise(rng, 1.0, r);
      std::fill(ldlt.values(), ldlt.values() + ldlt.value_count(), 0.0);
      for (int i = 0; i < n; ++i) {
        for (int d = 1; d <= w; ++d) {
          const int j = (i + d) % n;
          if (j == i || (round == 1 && d % 2 == 0)) continue;
          const double v = 0.5 * r(i) * r(j) / w;
          h(i, j) += v;
          h(j, i) += v;
          ldlt.values()[ldlt.slot(i, j)] += v;
        }
      }
      for (int i = 0; i < n; ++i) {
        const double diag = 1.0 + h.row(i).cwiseAbs().sum() + r(i) * r(i);
        h(i, i) = diag;
        ldlt.values()[ldlt.slot(i, i)] = diag;
      }
      ASSERT_TRUE(ldlt.factorize()) << n;
      Eigen::VectorXd b(n);
      core::gaussian_noise(rng, 1.0, b);
      Eigen::VectorXd x = b;
      ldlt.solve_in_place(x);
      const Eigen::VectorXd ref = h.llt().solve(b);
      EXPECT_LT((x - ref).norm(), 1e-12 * (1.0 + ref.norm())) << n << " round " << round;
    }
  }
  // Not definite: a negative pivot is reported, as by the dense Cholesky.
  Eigen::SparseMatrix<double> eye(30, 30);
  eye.setIdentity();
  SparseLdlt ldlt;
  ldlt.analyze(eye);
  for (int i = 0; i < 30; ++i) ldlt.values()[ldlt.slot(i, i)] = i == 17 ? -1.0 : 1.0;
  EXPECT_FALSE(ldlt.factorize());
  EXPECT_THROW(ldlt.slot(0, 1), std::logic_error);  // not in the pattern
}

// Which factorisation runs: sparse where the Hessian's factor is a small part of the dense
// triangle (circulant with few parameters, large n), dense for small n and dense models.
TEST(QpfController, SparseHessianForBandedModelsOnly) {
  QpfController ctrl;
  ctrl.set_model(circulant_model(240, blown_film_c()));
  EXPECT_TRUE(ctrl.sparse_hessian());
  EXPECT_LT(ctrl.factor_nonzeros(), 240 * 239 / 4);
  ctrl.set_constraints(core::ConstraintSet::cs2(/*periodic=*/false));  // pattern re-analysed
  EXPECT_TRUE(ctrl.sparse_hessian());
  ctrl.set_model(circulant_model(45, blown_film_c()));
  EXPECT_FALSE(ctrl.sparse_hessian());
  // A Toeplitz model (flat web) as the identifier sends it, U diag(Lambda) V^T from an SVD:
  // rounding outside the band is dropped, the band kept as it came.
  const int kFlat = 120;
  const Eigen::VectorXd c = blown_film_c();
  const Eigen::MatrixXd toeplitz = core::ToeplitzStructure(kFlat, 7).matrix(c);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(toeplitz, Eigen::ComputeFullU | Eigen::ComputeFullV);
  core::ProcessModel flat;
  flat.structure = core::StructureKind::toeplitz;
  flat.n = kFlat;
  flat.parameters = c;
  flat.u = svd.matrixU();
  flat.v = svd.matrixV();
  flat.gains = svd.singularValues();
  flat.gain_radius = Eigen::VectorXd::Zero(kFlat);
  flat.confident.assign(kFlat, true);
  const Eigen::MatrixXd product = flat.matrix();
  ASSERT_GT((product - toeplitz).cwiseAbs().maxCoeff(), 0.0);  // there is rounding to drop
  ctrl.set_constraints(core::ConstraintSet::cs1(/*periodic=*/false));
  ctrl.set_model(flat);
  EXPECT_TRUE(ctrl.sparse_hessian());
  for (int j = 0; j < kFlat; ++j) {
    for (int i = 0; i < kFlat; ++i) {
      ASSERT_EQ(ctrl.model_matrix()(i, j), std::abs(i - j) < 7 ? product(i, j) : 0.0) << i << j;
    }
  }
  // Out-of-band entries beyond rounding are the model's: kept, and the Hessian is dense.
  flat.parameters = c.head(3);
  ctrl.set_model(flat);
  EXPECT_FALSE(ctrl.sparse_hessian());
  EXPECT_EQ(ctrl.model_matrix(), product);
  // A general model with no zero entry: dense.
  ctrl.set_model(dense_general_model(240, 3));
  EXPECT_FALSE(ctrl.sparse_hessian());
  EXPECT_EQ(ctrl.factor_nonzeros(), 240 * 239 / 2);
}

// ---------------------------------------------------------------------------------------------
// Settings and interface behaviour.

TEST(QpfSettings, DefaultsAreDesignValues) {
  const QpfSettings s;
  EXPECT_EQ(s.beta, 1e-6);
  EXPECT_EQ(s.initial_weight, 1.0);
  EXPECT_EQ(s.violation_tolerance, 1e-4);
  EXPECT_EQ(s.weight_growth, 10.0);
  EXPECT_EQ(s.weight_cap, 1e8);
  EXPECT_EQ(s.max_resolves, 12);
  EXPECT_FALSE(s.alpha.has_value());
  EXPECT_NO_THROW(s.validate());
}

TEST(QpfSettings, ValidateNamesFieldAndValue) {
  // core::SettingError: key() is the field name, what() reads "key: rule, got value".
  auto message = [](QpfSettings s) {
    try {
      s.validate();
    } catch (const core::SettingError& e) {
      return e.key() + "|" + e.what();
    }
    return std::string();
  };
  QpfSettings s;
  s.beta = -1.0;
  EXPECT_EQ(message(s), "beta|beta: must be > 0, got -1");
  s = {};
  s.weight_growth = 1.0;
  EXPECT_EQ(message(s).rfind("weight_growth|", 0), 0u) << message(s);
  s = {};
  s.max_resolves = -2;
  EXPECT_EQ(message(s), "max_resolves|max_resolves: must be >= 0, got -2");
  s = {};
  s.alpha = 1.5;
  EXPECT_EQ(message(s), "alpha|alpha: must be in (0, 1], got 1.5");
  s = {};
  s.weight_cap = 0.5;
  EXPECT_EQ(message(s).rfind("weight_cap|", 0), 0u) << message(s);
  EXPECT_THROW(QpfController{s}, std::invalid_argument);
}

TEST(QpfController, AlphaDefaultMatchesSvdSpeed) {
  QpfController ctrl;
  ctrl.set_model(circulant_model(5, kTrue5, /*tau=*/1.0, /*theta=*/1.0));
  // 1 - exp(-Ts / (1.7 theta + tau)) with Ts = 0.1, tau = theta = 1.
  EXPECT_NEAR(ctrl.alpha(), 1.0 - std::exp(-0.1 / 2.7), 1e-15);
  QpfSettings s;
  s.alpha = 0.25;
  QpfController fixed(s);
  fixed.set_model(circulant_model(5, kTrue5));
  EXPECT_EQ(fixed.alpha(), 0.25);
}

TEST(QpfController, NotReadyAndBadInputHoldTheInput) {
  QpfController ctrl;
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(5, 0.2);
  Eigen::VectorXd out = Eigen::VectorXd::Zero(5);
  const Eigen::VectorX<bool> lim = Eigen::VectorX<bool>::Constant(5, false);
  ctrl.step(Eigen::VectorXd::Ones(5), u, lim, out);
  EXPECT_EQ(ctrl.last_scan().status, ScanStatus::not_ready);
  EXPECT_EQ(out, u);
  ctrl.set_model(circulant_model(5, kTrue5));
  ctrl.start(u);
  Eigen::VectorXd bad = Eigen::VectorXd::Ones(5);
  bad(2) = std::numeric_limits<double>::quiet_NaN();
  out.setZero();
  ctrl.step(bad, u, lim, out);
  EXPECT_EQ(ctrl.last_scan().status, ScanStatus::bad_input);
  EXPECT_EQ(out, u);
  ctrl.step(Eigen::VectorXd::Ones(4), u, lim, out);
  EXPECT_EQ(ctrl.last_scan().status, ScanStatus::bad_input);
}

TEST(QpfController, BadModelKeepsPreviousDesign) {
  QpfController ctrl;
  ctrl.set_model(circulant_model(5, kTrue5));
  core::ProcessModel bad = circulant_model(5, kTrue5);
  bad.tau = -1.0;
  EXPECT_THROW(ctrl.set_model(bad), std::invalid_argument);
  EXPECT_TRUE(ctrl.has_model());
  EXPECT_NEAR(ctrl.model_matrix()(0, 0), 1.0, 0.0);
}

// Unconstrained (loose limits), one solve: u* = u_k - (G^T G + beta I)^-1 G^T y, a closed form.
TEST(QpfController, UnconstrainedSolveIsRegularisedLeastSquares) {
  core::ConstraintSet loose{"loose", -100.0, 100.0, 100.0, true};
  QpfController ctrl(QpfSettings{}, loose);
  const core::ProcessModel model = circulant_model(5, kTrue5);
  ctrl.set_model(model);
  const Eigen::VectorXd uk = vec({0.1, -0.2, 0.05, 0.0, 0.3});
  ctrl.start(uk);
  const Eigen::VectorXd y = disturbance(5, 0.8, 0.12);
  const ScanInfo& info = ctrl.solve(y, uk);
  const Eigen::MatrixXd g = model.matrix();
  const Eigen::MatrixXd h = g.transpose() * g + 1e-6 * Eigen::MatrixXd::Identity(5, 5);
  const Eigen::VectorXd expect = uk - h.ldlt().solve(g.transpose() * y);
  EXPECT_EQ(info.status, ScanStatus::ok);
  EXPECT_EQ(info.active_rows, 0);
  EXPECT_EQ(info.newton_iterations, 1);  // no row active: the first Newton step is exact
  EXPECT_LT((ctrl.u_star() - expect).norm(), 1e-9 * expect.norm());
}

// The factor of the Hessian is reused while the active rows and weights stay (here: none
// active, H = G^T G + beta I), and only then: each scan still equals the closed form for its
// own y, and new rows (set_constraints) force a new factorisation.
TEST(QpfController, SameActiveSetReusesTheFactorAndStaysExact) {
  core::ConstraintSet loose{"loose", -100.0, 100.0, 100.0, true};
  QpfController ctrl(QpfSettings{}, loose);
  const core::ProcessModel model = circulant_model(5, kTrue5);
  ctrl.set_model(model);
  const Eigen::MatrixXd g = model.matrix();
  const Eigen::MatrixXd h = g.transpose() * g + 1e-6 * Eigen::MatrixXd::Identity(5, 5);
  const Eigen::VectorXd uk = vec({0.1, -0.2, 0.05, 0.0, 0.3});
  ctrl.start(uk);
  for (int k = 0; k < 3; ++k) {
    const Eigen::VectorXd y = disturbance(5, 0.8 - 0.2 * k, 0.12 - 0.02 * k);
    const ScanInfo& info = ctrl.solve(y, uk);
    const Eigen::VectorXd expect = uk - h.ldlt().solve(g.transpose() * y);
    EXPECT_EQ(info.status, ScanStatus::ok);
    EXPECT_EQ(info.newton_iterations, 1);
    EXPECT_EQ(info.factorizations, k == 0 ? 1 : 0) << k;
    EXPECT_LT((ctrl.u_star() - expect).norm(), 1e-9 * expect.norm()) << k;
  }
  ctrl.set_constraints(loose);
  EXPECT_EQ(ctrl.solve(disturbance(5, 0.8, 0.12), uk).factorizations, 1);
}

// ---------------------------------------------------------------------------------------------
// Closed loop on the exact discrete FOPDT plant.

// Exact model, loose limits: the steady state of u_{k+1} = u_k + alpha (u* - u_k) has u* = u_k,
// i.e. (G^T G + beta I) 0 = -G^T y, so y = 0 for invertible G: zero offset.
TEST(QpfClosedLoop, ExactModelLooseLimitsHasZeroOffset) {
  core::ConstraintSet loose{"loose", -100.0, 100.0, 100.0, true};
  QpfController ctrl(QpfSettings{}, loose);
  const core::ProcessModel model = circulant_model(5, kTrue5);
  ctrl.set_model(model);
  const Eigen::VectorXd d = disturbance(5, 0.8, 0.12);
  FopdtPlant plant(model.matrix(), d, 1.0, 1.0, kTs);
  ASSERT_EQ(plant.delay(), 10);
  const LoopRecord rec = run_loop(ctrl, plant, 5, 601);
  const double s0 = sigma(d);
  const double s600 = sigma(rec.y[600]);
  std::printf(
      "[qpf] exact model, loose limits: sigma_initial = %.6g, sigma(y_600) = %.3g "
      "(ratio %.3g)\n",
      s0, s600, s600 / s0);
  RecordProperty("sigma_ratio_600", std::to_string(s600 / s0));
  EXPECT_LT(s600, 1e-4 * s0);  // tolerance: 1e-4 of the initial sigma
  for (const ScanInfo& i : rec.info) {
    ASSERT_EQ(i.status, ScanStatus::ok);
    ASSERT_EQ(i.active_rows, 0);
  }
  EXPECT_EQ(rec.info.back().largest_weight, 1.0);  // no row ever violated, no weight grew
}

struct TightRun {
  LoopRecord rec;
  core::ConstraintRows rows;
};

TightRun run_tight(const QpfSettings& settings, int samples) {
  const core::ConstraintSet cs = core::ConstraintSet::cs1();
  QpfController ctrl(settings, cs);
  const core::ProcessModel model = circulant_model(5, kTrue5);
  ctrl.set_model(model);
  // Three times the paper's disturbance: the low-gain directions then need moves far beyond
  // CS-1, so min-max and bending rows bind.
  const Eigen::VectorXd d = disturbance(5, 0.8, 3 * 0.12);
  FopdtPlant plant(model.matrix(), d, 1.0, 1.0, kTs);
  TightRun out{run_loop(ctrl, plant, 5, samples, /*track_weights=*/true), ctrl.rows()};
  return out;
}

TEST(QpfClosedLoop, TightLimitsCommandsSatisfyEveryRow) {
  const TightRun run = run_tight(QpfSettings{}, 600);
  const core::ConstraintSet cs = core::ConstraintSet::cs1();
  double worst = 0.0;
  for (size_t k = 0; k < run.rec.u.size(); ++k) {
    const core::ConstraintCheck c = core::check_constraints(run.rec.u[k], cs, 1e-4);
    worst = std::max({worst, c.worst_minmax, c.worst_bending});
    ASSERT_TRUE(c.satisfied()) << "command k = " << k << " minmax " << c.worst_minmax << " bending "
                               << c.worst_bending;
    ASSERT_NE(run.rec.info[k].status, ScanStatus::factorization_failed);
    ASSERT_LE(run.rec.info[k].violation_u_star, 1e-4) << k;
  }
  const Eigen::VectorXd& u_final = run.rec.u.back();
  const double binding = max_row_slack(run.rows, u_final);
  const double grown = run.rec.info.back().largest_weight;
  std::printf(
      "[qpf] tight CS-1: worst command violation %.3g, final max(a u - b) = %.3g, "
      "largest weight %.3g\n",
      worst, binding, grown);
  EXPECT_GT(binding, -1e-3);  // the limits do bind at the end
  EXPECT_GT(grown, 1.0);      // and the weight schedule was needed
}

// With no re-solves, every scan is one solve followed by one growth step, so the rows whose
// weight grew must be exactly the rows the scan's u* violated by more than the tolerance.
TEST(QpfClosedLoop, WeightsGrowOnlyOnViolatedRows) {
  QpfSettings s;
  s.max_resolves = 0;
  const TightRun run = run_tight(s, 300);
  int growth_events = 0;
  for (size_t k = 0; k < run.rec.u.size(); ++k) {
    const Eigen::VectorXd slack = run.rows.a * run.rec.u_star[k] - run.rows.b;
    for (Eigen::Index j = 0; j < slack.size(); ++j) {
      const double before = run.rec.rho_before[k](j);
      const double after = run.rec.rho_after[k](j);
      if (slack(j) > 1e-4 && before < 1e8) {
        ASSERT_DOUBLE_EQ(after, std::min(10.0 * before, 1e8)) << "scan " << k << " row " << j;
        ++growth_events;
      } else {
        ASSERT_EQ(after, before) << "scan " << k << " row " << j << " slack " << slack(j);
      }
    }
  }
  EXPECT_GT(growth_events, 0);
}

// Default schedule: weights only ever change by factors of the growth (or to the cap), never
// fall, and the count matches ScanInfo::rows_grown.
TEST(QpfClosedLoop, DefaultScheduleGrowsByFactorsOfTen) {
  const TightRun run = run_tight(QpfSettings{}, 300);
  for (size_t k = 0; k < run.rec.u.size(); ++k) {
    int grown = 0;
    for (Eigen::Index j = 0; j < run.rows.b.size(); ++j) {
      const double before = run.rec.rho_before[k](j);
      const double after = run.rec.rho_after[k](j);
      ASSERT_GE(after, before);
      if (after == before) continue;
      const double steps = std::log10(after / before);
      if (after < 1e8) {
        ASSERT_NEAR(steps, std::round(steps), 1e-9);
        grown += static_cast<int>(std::lround(steps));
      } else {
        grown += static_cast<int>(std::ceil(steps - 1e-9));
      }
      ASSERT_LE(std::lround(std::ceil(steps - 1e-9)), run.rec.info[k].resolves + 1);
    }
    ASSERT_EQ(grown, run.rec.info[k].rows_grown) << "scan " << k;
  }
}

TEST(QpfClosedLoop, SwitchingConstraintSetsRebuildsRowsAndResetsWeights) {
  QpfController ctrl;
  ctrl.set_model(circulant_model(5, kTrue5));
  ctrl.start(Eigen::VectorXd::Zero(5));
  const Eigen::VectorXd d = disturbance(5, 0.8, 0.36);
  for (int k = 0; k < 20; ++k) ctrl.solve(d, Eigen::VectorXd::Zero(5));
  ASSERT_GT(ctrl.weights().maxCoeff(), 1.0);
  ctrl.set_constraints(core::ConstraintSet::cs2());
  EXPECT_EQ(ctrl.constraints().name, "CS-2");
  EXPECT_EQ(ctrl.weights().maxCoeff(), 1.0);
  EXPECT_EQ(ctrl.rows().b(0), 10.0);
  EXPECT_EQ(ctrl.rows().b.size(), 2 * 5 + 2 * 5);  // periodic: n bending rows
  ctrl.set_constraints(core::ConstraintSet::cs1(/*periodic=*/false));
  EXPECT_EQ(ctrl.rows().b.size(), 2 * 5 + 2 * 3);
  core::ConstraintSet bad = core::ConstraintSet::cs1();
  bad.u_min = 2.0;
  EXPECT_THROW(ctrl.set_constraints(bad), std::invalid_argument);
  EXPECT_FALSE(ctrl.constraints().periodic);  // old set kept
}

// A paper-like draw: the first seed from kSeed on whose disturbance has sigma within 0.01 of
// the paper's initial 0.1161 (for n = 5 a single draw's sigma varies several-fold, and how
// much of it sits in the well-identified low frequencies decides whether QPF at CS-1 beats no
// control at all). Deterministic: the same seed on every run.
Eigen::VectorXd paper_like_disturbance(std::uint64_t* seed_used) {
  for (std::uint64_t seed = kSeed;; ++seed) {
    const Eigen::VectorXd d = disturbance(5, 0.8, 0.12, seed);
    if (std::abs(sigma(d) - 0.1161) < 0.01) {
      *seed_used = seed;
      return d;
    }
  }
}

// paper-5x5-table1: the model's third gain (+0.0568) has the wrong sign (true -0.0236), so the
// QPF's move in that direction is positive feedback and grows until a limit stops it; the
// weaker CS-2 lets it grow further, and the profile ends worse (paper Table 2, Figs 8-10).
TEST(QpfClosedLoop, MisidentifiedGainDrivesThirdDirectionToLimits) {
  const core::ProcessModel model = circulant_model(5, kTable1);
  ASSERT_GT(model.gains(2), 0.0);
  const core::ProcessModel truth = circulant_model(5, kTrue5);
  ASSERT_LT(truth.gains(2), 0.0);
  const Eigen::MatrixXd r = core::real_fourier_matrix(5);
  const Eigen::MatrixXd dir3 = r.middleCols(3, 2);
  std::uint64_t seed = 0;
  const Eigen::VectorXd d = paper_like_disturbance(&seed);
  // What the model asks for in direction 3 to cancel d there: |R_3^T d| / lambda_m,3. A
  // correct-sign loop would settle near |R_3^T d| / |lambda_t,3| instead.
  const double d_dir3 = (dir3.transpose() * d).norm();
  const double model_ask = d_dir3 / model.gains(2);

  struct Arm {
    std::vector<double> dir3;  // |R_3^T u_k| every 100 samples
    double final_dir3 = 0, sigma_final = 0, binding = 0, y_dir3 = 0;
  };
  auto run = [&](const core::ConstraintSet& cs) {
    QpfController ctrl(QpfSettings{}, cs);
    ctrl.set_model(model);
    FopdtPlant plant(truth.matrix(), d, 1.0, 1.0, kTs);
    const LoopRecord rec = run_loop(ctrl, plant, 5, 600);
    Arm a;
    for (size_t k = 0; k < rec.u.size(); k += 100)
      a.dir3.push_back((dir3.transpose() * rec.u[k]).norm());
    a.final_dir3 = (dir3.transpose() * rec.u.back()).norm();
    a.y_dir3 = (dir3.transpose() * rec.y.back()).norm();
    a.sigma_final = final_sigma(rec, 100);  // last 10 time units
    a.binding = max_row_slack(ctrl.rows(), rec.u.back());
    for (size_t k = 0; k < rec.u.size(); ++k) {
      EXPECT_TRUE(core::check_constraints(rec.u[k], cs, 1e-4).satisfied()) << cs.name << k;
    }
    return a;
  };
  const Arm cs1 = run(core::ConstraintSet::cs1());
  const Arm cs2 = run(core::ConstraintSet::cs2());
  auto show = [](const Arm& a) {
    std::string out;
    for (double v : a.dir3) out += std::to_string(v).substr(0, 6) + " ";
    return out;
  };
  std::printf(
      "[qpf] table1 model on true plant (seed %llu): sigma_initial = %.4f, model's ask "
      "in direction 3 = %.4f\n  CS-1: |R_3^T u| every 10 time units: %s-> %.4f, "
      "sigma_final %.4f, max(a u - b) %.2g, |R_3^T y| %.4f\n  CS-2: |R_3^T u| every 10 time units: "
      "%s"
      "-> %.4f, sigma_final %.4f, max(a u - b) %.2g, |R_3^T y| %.4f\n  |R_3^T d| = %.4f (paper "
      "Table 2: 0.1161, QPF "
      "CS-1 0.0338, CS-2 0.1038)\n",
      static_cast<unsigned long long>(seed), sigma(d), model_ask, show(cs1).c_str(), cs1.final_dir3,
      cs1.sigma_final, cs1.binding, cs1.y_dir3, show(cs2).c_str(), cs2.final_dir3, cs2.sigma_final,
      cs2.binding, cs2.y_dir3, d_dir3);
  for (const Arm* a : {&cs1, &cs2}) {
    // Grows (never settles back) from t = 10 on, beyond what the model itself asked for...
    for (size_t i = 2; i < a->dir3.size(); ++i) EXPECT_GE(a->dir3[i], 0.99 * a->dir3[i - 1]);
    EXPECT_GT(a->final_dir3, a->dir3[1]);
    EXPECT_GT(a->final_dir3, 1.5 * model_ask);
    // ...until a constraint row binds...
    EXPECT_GT(a->binding, -1e-3);
    // ...and it pushes the output's direction-3 component the wrong way: worse than no
    // control there, not merely uncorrected.
    EXPECT_GT(a->y_dir3, 1.5 * d_dir3);
  }
  EXPECT_GT(cs2.final_dir3, cs1.final_dir3);
  EXPECT_GT(cs2.sigma_final, cs1.sigma_final);
  EXPECT_LT(cs1.sigma_final, sigma(d));  // QPF at CS-1 still beats no control (Table 2)
}

// ---------------------------------------------------------------------------------------------
// Against exact solutions of   min ||y + G du||^2 + beta ||du||^2  s.t.  A (u_k + du) <= b,
// written as   min 1/2 du^T H du + f^T du + y^T y,  H = 2 (G^T G + beta I), f = 2 G^T y,
// A du <= c = b - A u_k.

struct Qp {
  Eigen::MatrixXd h, a;
  Eigen::VectorXd f, c;
  double y2 = 0.0;
  double cost(const Eigen::VectorXd& du) const { return 0.5 * du.dot(h * du) + f.dot(du) + y2; }
};

Qp make_qp(const Eigen::MatrixXd& g, const core::ConstraintRows& rows, const Eigen::VectorXd& y,
           const Eigen::VectorXd& uk) {
  Qp qp;
  const Eigen::Index n = g.cols();
  qp.h = 2.0 * (g.transpose() * g + 1e-6 * Eigen::MatrixXd::Identity(n, n));
  qp.f = 2.0 * g.transpose() * y;
  qp.a = Eigen::MatrixXd(rows.a);
  qp.c = rows.b - qp.a * uk;
  qp.y2 = y.squaredNorm();
  return qp;
}

struct QpSolution {
  Eigen::VectorXd du;
  double cost = std::numeric_limits<double>::infinity();
  int active = 0;
};

// KKT of the equality-constrained problem on the rows `set`; false when singular.
// With independent_rows the caller guarantees independence (the active-set method keeps it)
// and a partial-pivoting LU suffices.
bool solve_kkt(const Qp& qp, const std::vector<int>& set, Eigen::VectorXd& du,
               Eigen::VectorXd& lambda, bool independent_rows = false) {
  const Eigen::Index n = qp.h.rows();
  const Eigen::Index m = static_cast<Eigen::Index>(set.size());
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(n + m, n + m);
  Eigen::VectorXd rhs(n + m);
  k.topLeftCorner(n, n) = qp.h;
  rhs.head(n) = -qp.f;
  for (Eigen::Index i = 0; i < m; ++i) {
    k.block(n + i, 0, 1, n) = qp.a.row(set[static_cast<size_t>(i)]);
    k.block(0, n + i, n, 1) = qp.a.row(set[static_cast<size_t>(i)]).transpose();
    rhs(n + i) = qp.c(set[static_cast<size_t>(i)]);
  }
  Eigen::VectorXd z;
  if (independent_rows) {
    z = Eigen::PartialPivLU<Eigen::MatrixXd>(k).solve(rhs);
  } else {
    Eigen::FullPivLU<Eigen::MatrixXd> lu(k);
    if (lu.rank() < n + m) return false;
    z = lu.solve(rhs);
  }
  du = z.head(n);
  lambda = z.tail(m);
  return true;
}

// Brute force: every set of at most n linearly independent rows; a KKT point that is feasible
// with nonnegative multipliers is THE optimum of the strictly convex QP (some optimal active
// set is independent and has at most n rows). The best over all such points is returned.
QpSolution enumerate_qp(const Qp& qp) {
  const int n = static_cast<int>(qp.h.rows());
  const int m = static_cast<int>(qp.a.rows());
  QpSolution best;
  std::vector<int> set;
  Eigen::VectorXd du, lambda;
  // Depth-first over increasing row indices.
  auto visit = [&](auto&& self, int next) -> void {
    if (solve_kkt(qp, set, du, lambda)) {
      const bool feasible = ((qp.a * du - qp.c).array() <= 1e-9).all();
      const bool dual = lambda.size() == 0 || lambda.minCoeff() >= -1e-9;
      if (feasible && dual && qp.cost(du) < best.cost) {
        best.du = du;
        best.cost = qp.cost(du);
        best.active = static_cast<int>(set.size());
      }
    } else {
      return;  // dependent rows: no superset is independent either
    }
    if (static_cast<int>(set.size()) == n) return;
    for (int j = next; j < m; ++j) {
      set.push_back(j);
      self(self, j + 1);
      set.pop_back();
    }
  };
  visit(visit, 0);
  return best;
}

// Primal active-set method for strictly convex QPs (Nocedal and Wright, Algorithm 16.3) from
// the feasible point du = 0, with a KKT certificate checked at the end: primal feasibility,
// nonnegative multipliers, stationarity. The certificate, not the algorithm, is what makes the
// reference trustworthy.
QpSolution active_set_qp(const Qp& qp, double* kkt_residual) {
  const Eigen::Index n = qp.h.rows();
  const Eigen::Index m = qp.a.rows();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  EXPECT_LE((qp.a * x - qp.c).maxCoeff(), 0.0) << "start must be feasible";
  std::vector<int> work;
  Eigen::VectorXd p, lambda;
  Qp eq = qp;
  eq.c.setZero();
  int iterations = 0;  // reported via the EXPECT below
  for (int iter = 0; iter < 20000; ++iter, ++iterations) {
    // min 1/2 p^T H p + (H x + f)^T p  s.t. A_W p = 0.
    eq.f = qp.h * x + qp.f;
    const bool ok = solve_kkt(eq, work, p, lambda, /*independent_rows=*/true);
    EXPECT_TRUE(ok);
    if (!ok) break;
    if (p.norm() <= 1e-9 * (1.0 + x.norm())) {  // p = 0 up to rounding of the KKT solve
      if (lambda.size() == 0 || lambda.minCoeff() >= -1e-12) break;
      Eigen::Index worst = 0;
      lambda.minCoeff(&worst);
      work.erase(work.begin() + worst);
      continue;
    }
    double step = 1.0;
    int blocking = -1;
    for (Eigen::Index j = 0; j < m; ++j) {
      if (std::find(work.begin(), work.end(), static_cast<int>(j)) != work.end()) continue;
      const double ap = qp.a.row(j).dot(p);
      if (ap <= 1e-15) continue;
      const double t = (qp.c(j) - qp.a.row(j).dot(x)) / ap;
      if (t < step) {
        step = t;
        blocking = static_cast<int>(j);
      }
    }
    x += std::max(step, 0.0) * p;
    if (blocking >= 0) work.push_back(blocking);
  }
  EXPECT_LT(iterations, 20000) << "active-set reference did not terminate";
  // Certificate.
  Eigen::VectorXd grad = qp.h * x + qp.f;
  for (size_t i = 0; i < work.size(); ++i)
    grad += lambda(static_cast<Eigen::Index>(i)) * qp.a.row(work[i]).transpose();
  const double primal = std::max(0.0, (qp.a * x - qp.c).maxCoeff());
  const double dual = lambda.size() ? std::max(0.0, -lambda.minCoeff()) : 0.0;
  *kkt_residual = std::max({primal, dual, grad.norm() / (1.0 + qp.f.norm())});
  QpSolution out;
  out.du = x;
  out.cost = qp.cost(x);
  out.active = static_cast<int>(work.size());
  return out;
}

struct GapResult {
  double gap_first = 0.0;  // after one scan's schedule
  int newton_first = 0;    // Newton steps of the first scan
  double gap_converged = 0.0;
  double violation = 0.0;
  double u_distance = 0.0;
  int scans = 0;
};

// Runs QPF solves on (y, u_k) until no weight grows any more ("at convergence").
GapResult qpf_gap(QpfController& ctrl, const Qp& qp, const Eigen::VectorXd& y,
                  const Eigen::VectorXd& uk, const QpSolution& opt) {
  GapResult r;
  ctrl.start(uk);
  for (r.scans = 1; r.scans <= 30; ++r.scans) {
    const ScanInfo& info = ctrl.solve(y, uk);
    EXPECT_NE(info.status, ScanStatus::factorization_failed);
    EXPECT_NE(info.status, ScanStatus::newton_limit);
    const double cost = qp.cost(ctrl.u_star() - uk);
    if (r.scans == 1) {
      r.gap_first = (cost - opt.cost) / opt.cost;
      r.newton_first = info.newton_iterations;
    }
    r.gap_converged = (cost - opt.cost) / opt.cost;
    r.violation = info.violation_u_star;
    if (info.rows_grown == 0) break;
  }
  r.u_distance = (ctrl.u_star() - uk - opt.du).norm();
  return r;
}

// The Newton solve is exact for the weights it used: the gradient of the penalised objective
// vanishes at u* (to rounding) once the weights have stopped growing.
void expect_stationary(const QpfController& ctrl, const Qp& qp, const Eigen::VectorXd& uk) {
  const Eigen::VectorXd du = ctrl.u_star() - uk;
  Eigen::VectorXd grad = qp.h * du + qp.f;
  const Eigen::VectorXd s = qp.a * du - qp.c;
  for (Eigen::Index j = 0; j < s.size(); ++j) {
    if (s(j) > 0.0) grad += 2.0 * ctrl.weights()(j) * s(j) * qp.a.row(j).transpose();
  }
  EXPECT_LT(grad.norm(), 1e-8 * (1.0 + qp.f.norm() + ctrl.weights().maxCoeff() * 1e-6))
      << grad.transpose();
}

TEST(QpfExact, FiveByFiveMatchesEnumeration) {
  const core::ProcessModel model = circulant_model(5, kTrue5);
  const core::ConstraintSet cs = core::ConstraintSet::cs1();
  QpfController ctrl(QpfSettings{}, cs);
  ctrl.set_model(model);
  const std::vector<Eigen::VectorXd> starts = {Eigen::VectorXd::Zero(5),
                                               vec({0.3, -0.2, 0.1, 0.5, -0.1})};
  int case_no = 0;
  for (std::uint64_t seed : {kSeed, kSeed + 1, kSeed + 2}) {
    for (const Eigen::VectorXd& uk : starts) {
      ASSERT_TRUE(core::check_constraints(uk, cs).satisfied());
      const Eigen::VectorXd y = disturbance(5, 0.8, 0.36, seed);
      const Qp qp = make_qp(model.matrix(), ctrl.rows(), y, uk);
      const QpSolution opt = enumerate_qp(qp);
      ASSERT_TRUE(std::isfinite(opt.cost));
      double kkt = 0.0;
      const QpSolution ref = active_set_qp(qp, &kkt);
      EXPECT_NEAR(ref.cost, opt.cost, 1e-10 * (1.0 + opt.cost));  // the two references agree
      const GapResult r = qpf_gap(ctrl, qp, y, uk, opt);
      expect_stationary(ctrl, qp, uk);
      std::printf(
          "[qpf] 5x5 case %d: optimal cost %.6g (%d active rows), QPF gap first scan "
          "%+.3e, converged %+.3e after %d scans, violation %.2e, |du - du_opt| %.2e\n",
          case_no++, opt.cost, opt.active, r.gap_first, r.gap_converged, r.scans, r.violation,
          r.u_distance);
      EXPECT_GT(opt.active, 0);  // the case is a constrained one
      EXPECT_LT(std::abs(r.gap_converged), 0.01);
      EXPECT_LE(r.violation, 1e-4);
    }
  }
}

TEST(QpfExact, BlownFilm45MatchesActiveSetReference) {
  const int n = 45;
  const core::ProcessModel model = circulant_model(n, blown_film_c());
  const core::ConstraintSet cs = core::ConstraintSet::cs1();
  QpfController ctrl(QpfSettings{}, cs);
  ctrl.set_model(model);
  Eigen::VectorXd u_mid(n);
  for (int i = 0; i < n; ++i) u_mid(i) = 0.5 * std::sin(2.0 * 3.14159265358979 * i / n);
  int case_no = 0;
  for (std::uint64_t seed : {kSeed, kSeed + 7}) {
    for (const Eigen::VectorXd& uk : {Eigen::VectorXd(Eigen::VectorXd::Zero(n)), u_mid}) {
      const Eigen::VectorXd y = disturbance(n, 0.95, 0.38, seed);
      const Qp qp = make_qp(model.matrix(), ctrl.rows(), y, uk);
      double kkt = 0.0;
      const QpSolution opt = active_set_qp(qp, &kkt);
      ASSERT_LT(kkt, 1e-9) << "reference KKT certificate";
      const GapResult r = qpf_gap(ctrl, qp, y, uk, opt);
      expect_stationary(ctrl, qp, uk);
      std::printf(
          "[qpf] 45 case %d: optimal cost %.6g (%d active rows, KKT residual %.1e), QPF "
          "gap first scan %+.3e, converged %+.3e after %d scans, violation %.2e, "
          "|du - du_opt| %.2e\n",
          case_no++, opt.cost, opt.active, kkt, r.gap_first, r.gap_converged, r.scans, r.violation,
          r.u_distance);
      EXPECT_GT(opt.active, 0);
      EXPECT_LT(std::abs(r.gap_converged), 0.01);
      EXPECT_LE(r.violation, 1e-4);
    }
  }
}

// Reference for large n: a primal-dual interior-point method (path following, centring 0.1,
// fraction to the boundary 0.99) on
//     min 1/2 du^T H du + f^T du  s.t.  A du + s = c, s >= 0,
// each Newton step one sparse solve of H + A^T diag(lambda / s) A by SparseLU (not the code
// under test). What makes it a reference is the certificate, not the algorithm: with
// lambda >= 0, primal feasibility and stationarity, weak duality bounds the cost above the true
// optimum by lambda^T (c - A du) (plus the stationarity residual), which must be ~1e-10.
QpSolution interior_point_qp(const Qp& qp, double* certificate, int* iterations) {
  const Eigen::Index n = qp.h.rows();
  const Eigen::Index m = qp.a.rows();
  const Eigen::SparseMatrix<double> h = qp.h.sparseView(1.0, 0.0);
  const Eigen::SparseMatrix<double> a = qp.a.sparseView(1.0, 0.0);
  const Eigen::SparseMatrix<double> at = a.transpose();
  const double scale = 1.0 + qp.f.norm();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd sl = qp.c.cwiseMax(1.0);
  Eigen::VectorXd lambda = Eigen::VectorXd::Ones(m);
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  for (*iterations = 0; *iterations < 200; ++*iterations) {
    const Eigen::VectorXd rd = h * x + qp.f + at * lambda;
    const Eigen::VectorXd rp = a * x + sl - qp.c;
    const double mu = sl.dot(lambda) / static_cast<double>(m);
    if (mu < 1e-13 && rd.norm() < 1e-12 * scale && rp.lpNorm<Eigen::Infinity>() < 1e-12) break;
    const Eigen::VectorXd rc = (sl.array() * lambda.array() - 0.1 * mu).matrix();
    const Eigen::VectorXd d = lambda.cwiseQuotient(sl);
    const Eigen::SparseMatrix<double> k = h + at * d.asDiagonal() * a;
    if (*iterations == 0) lu.analyzePattern(k);
    lu.factorize(k);
    EXPECT_EQ(lu.info(), Eigen::Success);
    const Eigen::VectorXd w = (lambda.cwiseProduct(rp) - rc).cwiseQuotient(sl);
    const Eigen::VectorXd dx = lu.solve(-rd - at * w);
    const Eigen::VectorXd ds = -rp - a * dx;
    const Eigen::VectorXd dl = (-rc - lambda.cwiseProduct(ds)).cwiseQuotient(sl);
    double step = 1.0;
    for (Eigen::Index j = 0; j < m; ++j) {
      if (ds(j) < 0.0) step = std::min(step, -0.99 * sl(j) / ds(j));
      if (dl(j) < 0.0) step = std::min(step, -0.99 * lambda(j) / dl(j));
    }
    x += step * dx;
    sl += step * ds;
    lambda += step * dl;
  }
  EXPECT_LT(*iterations, 200) << "interior point did not converge";
  const Eigen::VectorXd slack = qp.c - a * x;  // >= 0 when feasible
  const double primal = std::max(0.0, -slack.minCoeff());
  const double stationarity = (h * x + qp.f + at * lambda).norm() / scale;
  QpSolution out;
  out.du = x;
  out.cost = qp.cost(x);
  const double gap = std::abs(lambda.dot(slack)) / (1.0 + out.cost);
  *certificate = std::max({primal, stationarity, gap, std::max(0.0, -lambda.minCoeff())});
  out.active = static_cast<int>((lambda.array() > slack.array()).count());
  return out;
}

// n = 1000 (the sparse LDL^T path) against the certified reference, under CS-1 and CS-2 on the
// circular die and CS-1 on a flat web (rows switched on the running controller: the pattern is
// re-analysed).
TEST(QpfExact, N1000MatchesInteriorPointReference) {
  const int n = 1000;
  const core::ProcessModel model = circulant_model(n, blown_film_c());
  Eigen::VectorXd u_mid(n);
  for (int i = 0; i < n; ++i) u_mid(i) = 0.5 * std::sin(2.0 * 3.14159265358979 * i / n);
  struct Case {
    core::ConstraintSet cs;
    std::uint64_t seed;
    const Eigen::VectorXd* uk;
  };
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  const std::vector<Case> cases = {{core::ConstraintSet::cs1(), kSeed, &zero},
                                   {core::ConstraintSet::cs2(), kSeed + 7, &u_mid},
                                   {core::ConstraintSet::cs1(false), kSeed + 7, &u_mid}};
  // From a cold start (du = 0) hundreds of rows become active; the exact line search stops at
  // the first kink where J turns up, so a solve needs more active-set steps than the default
  // 50 (with the default the scan ends at newton_limit and the next scan finishes).
  QpfSettings settings;
  settings.max_newton_iterations = 400;
  QpfController ctrl(settings, cases.front().cs);
  ctrl.set_model(model);
  int case_no = 0;
  for (const Case& c : cases) {
    ctrl.set_constraints(c.cs);
    ASSERT_TRUE(ctrl.sparse_hessian());
    const Eigen::VectorXd& uk = *c.uk;
    ASSERT_TRUE(core::check_constraints(uk, c.cs).satisfied());
    // blown-film-45's disturbance: CS-2's loose rows bind as well (the high spatial
    // frequencies have tiny gains).
    const Eigen::VectorXd y = disturbance(n, 0.95, 0.38, c.seed);
    const Qp qp = make_qp(model.matrix(), ctrl.rows(), y, uk);
    double kkt = 0.0;
    int iterations = 0;
    const QpSolution opt = interior_point_qp(qp, &kkt, &iterations);
    ASSERT_LT(kkt, 1e-9) << "reference certificate";
    const GapResult r = qpf_gap(ctrl, qp, y, uk, opt);
    expect_stationary(ctrl, qp, uk);
    std::printf(
        "[qpf] 1000 case %d (%s%s): optimal cost %.6g (%d active rows, %d interior-point "
        "iterations, certificate %.1e), QPF gap first scan %+.3e (%d Newton steps), converged "
        "%+.3e after %d scans, violation %.2e, |du - du_opt| %.2e\n",
        case_no++, c.cs.name.c_str(), c.cs.periodic ? "" : " flat", opt.cost, opt.active,
        iterations, kkt, r.gap_first, r.newton_first, r.gap_converged, r.scans, r.violation,
        r.u_distance);
    EXPECT_GT(opt.active, 0);
    EXPECT_LT(std::abs(r.gap_converged), 0.01);
    EXPECT_LE(r.violation, 1e-4);
  }
}

}  // namespace
}  // namespace cdlab::qpf::test
