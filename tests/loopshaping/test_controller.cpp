// The loop-shaping controller in closed loop with the paper's true plants (exact sampled
// simulation, tau = theta = 1, Ts = 0.1), bumpless start, anti-windup, model changes,
// the design report and the no-allocation guarantee of step().
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <regex>

#include "cdlab/core/disturbance.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/seed.hpp"
#include "cdlab/loopshaping/loopshaping_controller.hpp"

// The paper's models and plants, the lockstep loop, and the ControllerCore checks (misuse,
// no allocation in step(): tests/support's counter sees every heap allocation).
#include "alloc_counter.hpp"
#include "closed_loop.hpp"
#include "controller_checks.hpp"

namespace cdlab::loopshaping {
namespace {

using test::blown_film_c;
using test::circulant_model;
using test::paper_c;
using test::paper_plant;
using test::simulate;
using test::table1_model;
using test::Trace;
using test::window_sigma;

LoopShapingController make(int n, LoopShapingSettings s = {}) {
  return LoopShapingController(s, n, 0.1);
}

// 60 time units (600 samples); sigma_final over the last 10 (100 samples).
constexpr int kSteps = 600;
constexpr int kWindow = 100;

double sigma_final(const Trace& t) { return window_sigma(t.y, kSteps - kWindow, kSteps); }
double sigma_before(const Trace& t) {
  return window_sigma(t.y, kSteps - 2 * kWindow, kSteps - kWindow);
}

TEST(LoopShapingController, BumplessStartHoldsAppliedInput) {
  LoopShapingController c = make(5);
  c.set_model(table1_model());
  test::expect_bumpless_start(c, (Eigen::VectorXd(5) << 0.3, -0.2, 0.5, 0.1, -0.4).finished());
}

TEST(LoopShapingController, PaperPlantTrueModelReducesPeriodicDisturbance) {
  // paper-5x5: periodic AR(1) disturbance, rho = 0.8, sigma_d = 0.12; CS-1 limits.
  core::Rng rng(core::derive_seed(1, "disturbance"));  // the scenario's profile for seed 1
  const Eigen::VectorXd d = core::periodic_ar1(5, 0.8, 0.12, rng);
  const Eigen::VectorXd u0 = Eigen::VectorXd::Zero(5);
  const Eigen::MatrixXd r = core::real_fourier_matrix(5);
  const core::ProcessModel truth = circulant_model(5, paper_c(), 0.01);  // all confident
  const double s0 = test::sigma(d);

  LoopShapingController c = make(5);  // defaults: k = 2 beyond the automatic bandwidth
  c.set_model(truth);
  const Trace t = simulate(c, paper_plant(), d, u0, kSteps, 1.0);
  const double s1 = sigma_final(t);
  // Controlled modes (k = 0, 1) are driven to zero; k = 2 keeps the disturbance's part.
  const Eigen::VectorXd ym = r.transpose() * t.y.col(kSteps - 1);
  const Eigen::VectorXd dm = r.transpose() * d;
  for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(ym(i)), 1e-4 * s0) << i;
  for (int i = 3; i < 5; ++i) EXPECT_NEAR(ym(i), dm(i), 1e-12) << i;
  EXPECT_LT(s1, 0.5 * s0);
  EXPECT_LE(sigma_final(t), sigma_before(t) + 1e-12);

  // Every mode within the bandwidth: k = 2 (|g| = 0.0236) is controlled too. It needs
  // inputs of about |d_2| / 0.0236: fine with the CS-2 limits (+-10); with CS-1 (+-1) the
  // limits bind and the clipped loop ends worse than leaving k = 2 alone, which is why the
  // automatic bandwidth stops below k = 2.
  LoopShapingSettings wide;
  wide.spatial_bandwidth = 0.5;
  LoopShapingController cw = make(5, wide);
  cw.set_model(truth);
  ASSERT_EQ(cw.design().controlled_directions, 5);
  const Trace tw = simulate(cw, paper_plant(), d, u0, kSteps, 10.0);
  const double s2 = sigma_final(tw);
  EXPECT_EQ(tw.first_limited, -1);
  EXPECT_LT(s2, 0.05 * s0);
  EXPECT_LE(sigma_final(tw), sigma_before(tw) + 1e-12);
  LoopShapingController cc = make(5, wide);
  cc.set_model(truth);
  const Trace tc = simulate(cc, paper_plant(), d, u0, kSteps, 1.0);
  const double s3 = sigma_final(tc);
  EXPECT_GT(s3, s1);
  std::printf(
      "paper 5x5, true model: sigma_initial %.4f; sigma_final %.4f (default bandwidth, "
      "CS-1, max |u| %.3f), %.4f (spatial_bandwidth = 0.5, CS-2, max |u| %.3f), %.4f "
      "(spatial_bandwidth = 0.5, CS-1)\n",
      s0, s1, t.u.cwiseAbs().maxCoeff(), s2, tw.u.cwiseAbs().maxCoeff(), s3);
}

TEST(LoopShapingController, WrongSignUnsureModeIsNotDriven) {
  // Table 1 model: the third gain +0.0568 has the wrong sign (true -0.0236) but its interval
  // includes zero. Bandwidth 0.5 so that only the confidence rule can leave it alone.
  LoopShapingSettings s;
  s.spatial_bandwidth = 0.5;
  const Eigen::MatrixXd r = core::real_fourier_matrix(5);
  const Eigen::VectorXd d = 0.01 * (r.col(3) + r.col(4)) + 0.02 * r.col(0) + 0.03 * r.col(1);
  const Eigen::VectorXd u0 = 0.1 * r.col(3) - 0.05 * r.col(4);
  const Eigen::VectorXd m0 = r.transpose() * u0;
  LoopShapingController c = make(5, s);
  c.set_model(table1_model());
  const Trace t = simulate(c, paper_plant(), d, u0, 1500, 1.0);
  EXPECT_EQ(t.first_limited, -1);
  for (int k = 0; k < 1500; k += 10) {
    const Eigen::VectorXd m = r.transpose() * t.u.col(k);
    ASSERT_NEAR(m(3), m0(3), 1e-12) << k;
    ASSERT_NEAR(m(4), m0(4), 1e-12) << k;
  }
  const Eigen::VectorXd ym = r.transpose() * t.y.col(1499);
  for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(ym(i)), 1e-6) << i;
  const double lambda2 = -0.0236;  // true gain of k = 2 (to 4 digits)
  EXPECT_NEAR(ym(3), 0.01 + lambda2 * m0(3), 1e-4);
  std::printf("wrong sign, not confident: |y_k2| at end %.5f (disturbance 0.0141)\n",
              std::hypot(ym(3), ym(4)));

  // Positive control (Theorem 1): the same model claimed confident drives k = 2 with the
  // wrong sign and the input grows until the limits bind.
  core::ProcessModel sure = table1_model();
  sure.gain_radius(2) = 0.005;
  sure.confident = {true, true, true};
  LoopShapingController w = make(5, s);
  w.set_model(sure);
  ASSERT_EQ(w.design().modes[2].status, ModeStatus::controlled);
  const Trace tw = simulate(w, paper_plant(), d, Eigen::VectorXd::Zero(5), 1500, 1.0);
  ASSERT_GE(tw.first_limited, 0);
  const Eigen::VectorXd mw = r.transpose() * tw.u.col(1499);
  EXPECT_GT(std::hypot(mw(3), mw(4)), 1.0);
  std::printf("wrong sign, claimed confident: first limit at t = %.1f\n", 0.1 * tw.first_limited);
}

struct BlownFilm {
  double s0, s1, s_before, max_u;
  int controlled;
};

BlownFilm blown_film_run(const core::ProcessModel& model, std::uint64_t seed) {
  const int n = 45;
  const Eigen::MatrixXd g = core::CirculantStructure(n, 7).matrix(blown_film_c());
  core::Rng rng(core::derive_seed(seed, "disturbance"));  // the scenario's profile
  const Eigen::VectorXd d = core::periodic_ar1(n, 0.95, 0.38, rng);
  LoopShapingController c = make(n);
  c.set_model(model);
  const Trace t = simulate(c, g, d, Eigen::VectorXd::Zero(n), kSteps, 1.0);  // CS-1 limits
  return {test::sigma(d), sigma_final(t), sigma_before(t), t.u.cwiseAbs().maxCoeff(),
          c.design().controlled_directions};
}

TEST(LoopShapingController, BlownFilm45StableAndReducesDisturbance) {
  // True gains with a radius like the scenario's identification (5 bump tests, sigma_v^2 =
  // 0.04): gains below 0.15 are not confident.
  const double radius = 0.15;
  const core::ProcessModel truth = circulant_model(45, blown_film_c(), radius);
  // An identified-like model: every gain off by up to half its radius (seeded).
  core::ProcessModel ident = truth;
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> xi(-1.0, 1.0);
  for (Eigen::Index k = 0; k < ident.gains.size(); ++k) {
    ident.gains(k) += 0.5 * radius * xi(gen);
    ident.confident[static_cast<std::size_t>(k)] = std::abs(ident.gains(k)) > radius;
  }
  for (const auto& [label, model] :
       {std::pair{"true gains", truth}, std::pair{"perturbed", ident}}) {
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      const BlownFilm b = blown_film_run(model, seed);
      std::printf(
          "blown film 45 (%s, seed %lu): sigma_initial %.4f, sigma_final %.4f, "
          "controlled directions %d, max |u| %.3f\n",
          label, static_cast<unsigned long>(seed), b.s0, b.s1, b.controlled, b.max_u);
      EXPECT_LT(b.s1, 0.35 * b.s0) << label << " seed " << seed;
      EXPECT_LE(b.s1, 1.01 * b.s_before) << label << " seed " << seed;  // not growing
    }
  }
}

TEST(LoopShapingController, FlatWebToeplitzThroughPseudoSvdDirections) {
  // A flat web (no wrap-around): Toeplitz c = (1, 0.8, 0.4), n = 20, directions from the
  // signed pseudo-SVD; its symbol 1 + 1.6 cos w + 0.8 cos 2w changes sign near nu = 0.27, so
  // the gains there are tiny or unsure. A flat AR(1) disturbance.
  const int n = 20;
  const Eigen::MatrixXd g = core::ToeplitzStructure(n, 3).matrix(Eigen::Vector3d(1.0, 0.8, 0.4));
  const core::PseudoSvd ps = core::pseudo_svd(g);
  core::ProcessModel m;
  m.structure = core::StructureKind::toeplitz;
  m.n = n;
  m.parameters = Eigen::Vector3d(1.0, 0.8, 0.4);
  m.gains = ps.gains;
  m.gain_radius = Eigen::VectorXd::Constant(n, 0.05);
  for (int i = 0; i < n; ++i) m.confident.push_back(std::abs(ps.gains(i)) > 0.05);
  m.u = ps.u;
  m.v = ps.v;
  core::Rng rng(core::derive_seed(1, "disturbance"));
  const Eigen::VectorXd d = core::flat_ar1(n, 0.8, 0.1, rng);
  LoopShapingController c = make(n);
  c.set_model(m);
  const LoopShapingDesign& des = c.design();
  EXPECT_GT(des.controlled_directions, 0);
  EXPECT_LT(des.controlled_directions, n);
  // The largest gain belongs to the smoothest direction.
  EXPECT_LE(des.modes[0].frequency, 0.5 / n + 1e-12);
  const Trace t = simulate(c, g, d, Eigen::VectorXd::Zero(n), kSteps, 1.0);
  const double s0 = test::sigma(d), s1 = sigma_final(t);
  EXPECT_LT(s1, 0.5 * s0);
  EXPECT_LE(s1, sigma_before(t) + 1e-12);
  std::printf(
      "flat web toeplitz 20: sigma_initial %.4f, sigma_final %.4f, controlled "
      "directions %d, spatial bandwidth %.3f\n",
      s0, s1, des.controlled_directions, des.spatial_bandwidth);
}

TEST(LoopShapingController, AntiWindupFromTheAppliedInput) {
  // A uniform disturbance of -6 needs u = 6 / 4.2 = 1.43 per actuator, beyond the limit 1,
  // for 60 time units; then it goes away.
  const Eigen::VectorXd d_on = Eigen::VectorXd::Constant(5, -6.0);
  const Eigen::VectorXd d_off = Eigen::VectorXd::Zero(5);
  LoopShapingController c = make(5);
  c.set_model(table1_model());
  const Trace t = test::simulate_with(
      c, paper_plant(), [&](int k) -> const Eigen::VectorXd& { return k < kSteps ? d_on : d_off; },
      Eigen::VectorXd::Zero(5), 2 * kSteps, 1.0);
  ASSERT_GE(t.first_limited, 0);
  // Each command is the applied input plus one increment: it never runs away.
  EXPECT_LT(t.u_cmd.leftCols(kSteps).cwiseAbs().maxCoeff(), 1.5);
  EXPECT_NEAR(t.u.col(kSteps - 1).minCoeff(), 1.0, 1e-12);
  // No wound-up integral to unwind: the input leaves the limit as soon as the error changes
  // sign (one delay later) and the output is back near zero well within the second half.
  int left_limit = -1;
  for (int k = kSteps; k < 2 * kSteps && left_limit < 0; ++k)
    if (t.u.col(k).maxCoeff() < 1.0 - 1e-9) left_limit = k - kSteps;
  ASSERT_GE(left_limit, 0);
  EXPECT_LE(left_limit, 12);  // the delay is 10 samples
  EXPECT_LT(t.y.rightCols(kWindow).cwiseAbs().maxCoeff(), 1e-3);
  std::printf(
      "anti-windup: input leaves the limit %d samples after the disturbance goes; "
      "max |y| over the last 10 time units %.2e\n",
      left_limit, t.y.rightCols(kWindow).cwiseAbs().maxCoeff());
}

TEST(LoopShapingController, FourierAndDensePathsAgree) {
  LoopShapingSettings fourier;
  fourier.fourier_min_n = 1;  // FFTW at n = 5
  LoopShapingController fc = make(5, fourier), dc = make(5);
  fc.set_model(table1_model());
  dc.set_model(table1_model());
  const Eigen::VectorXd d = (Eigen::VectorXd(5) << 0.1, -0.2, 0.05, 0.0, 0.3).finished();
  const Trace tf = simulate(fc, paper_plant(), d, Eigen::VectorXd::Zero(5), 200);
  const Trace td = simulate(dc, paper_plant(), d, Eigen::VectorXd::Zero(5), 200);
  EXPECT_LT((tf.u - td.u).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(LoopShapingController, NewModelWhileRunningIsBumpless) {
  LoopShapingController c = make(5);
  c.set_model(table1_model());
  const Eigen::VectorXd d = (Eigen::VectorXd(5) << 0.1, -0.2, 0.05, 0.0, 0.3).finished();
  const Trace t = simulate(c, paper_plant(), d, Eigen::VectorXd::Zero(5), 50);  // running
  ASSERT_TRUE(c.running());
  core::ProcessModel m2 = table1_model();
  m2.version = 2;
  m2.gain_radius(1) = 0.5;  // more uncertain k = 1
  c.set_model(m2);
  ASSERT_TRUE(c.running());
  EXPECT_EQ(c.design().model_version, 2u);
  // Same error as the last sample: only the integral increment moves the input.
  const Eigen::VectorXd u_last = t.u.col(49);
  const Eigen::VectorXd y_last = t.y.col(49);
  Eigen::VectorXd u(5);
  const Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(5, false);
  c.step(y_last, u_last, limited, u);
  const Eigen::MatrixXd r = core::real_fourier_matrix(5);
  const Eigen::VectorXd e_m = r.transpose() * (-y_last);
  const Eigen::VectorXd expected =
      u_last + r * (c.design().ki_ts_column.array() * e_m.array()).matrix();
  EXPECT_LT((u - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(LoopShapingController, DesignReportFacts) {
  LoopShapingController c = make(5);
  c.set_model(table1_model());
  const core::DesignReport r = c.design_report();
  const std::regex name("[a-z0-9_]+");
  for (const core::DesignFact& f : r.facts) EXPECT_TRUE(std::regex_match(f.name, name)) << f.name;
  EXPECT_EQ(r.number("controlled_modes"), 2.0);
  EXPECT_EQ(r.number("controlled_directions"), 3.0);
  EXPECT_DOUBLE_EQ(r.number("lambda_factor"), 1.7);
  EXPECT_DOUBLE_EQ(r.number("lambda"), 1.7);
  ASSERT_NE(r.find("spatial_bandwidth"), nullptr);
  EXPECT_EQ(r.find("spatial_bandwidth")->text, "automatic");
  for (const char* per_mode : {"spatial_frequency", "gain", "gain_radius", "spatial_filter", "kp",
                               "ki", "closed_loop_time_constant", "gain_margin"}) {
    ASSERT_NE(r.find(per_mode), nullptr) << per_mode;
    EXPECT_EQ(r.find(per_mode)->values.size(), 3u) << per_mode;
  }
  EXPECT_EQ(r.find("mode_status")->text, "controlled,controlled,not_confident");
  const std::vector<double>& tc = r.find("closed_loop_time_constant")->values;
  EXPECT_GE(tc[0], 1.7 - 1e-12);
  EXPECT_EQ(tc[2], 0.0);
  for (const core::DesignFact& f : r.facts)
    for (double v : f.values) EXPECT_TRUE(std::isfinite(v)) << f.name;
}

TEST(LoopShapingController, RejectsMisuse) {
  LoopShapingController c = make(5);
  test::expect_refuses_misuse(c, table1_model());
  // A model for another n than the plant's is refused too; the old design stays.
  EXPECT_THROW(c.set_model(circulant_model(6, paper_c(), 0.01)), std::invalid_argument);
  EXPECT_EQ(c.design().controlled_directions, 3);
}

TEST(LoopShapingController, StepDoesNotAllocate) {
  if (!test::allocation_counting_available()) GTEST_SKIP() << "off under AddressSanitizer";
  test::expect_counter_sees_allocations();
  std::vector<core::ProcessModel> models;
  for (const int n : {5, 45, 64, 1000})  // dense R below 64, FFTW from 64 on
    models.push_back(circulant_model(n, Eigen::Vector3d(1.0, 0.5, 0.2), 0.05));
  models.push_back(test::as_general(circulant_model(20, Eigen::Vector3d(1.0, 0.5, 0.2), 0.05)));
  for (const core::ProcessModel& m : models) {
    LoopShapingController c = make(m.n);
    c.set_model(m);
    ASSERT_GT(c.design().controlled_directions, 0);
    EXPECT_EQ(test::step_allocations(c, m.n), 0) << "n = " << m.n;
  }
}

}  // namespace
}  // namespace cdlab::loopshaping
