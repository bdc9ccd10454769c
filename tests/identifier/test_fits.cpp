// Least-squares and dynamics fits on data from an exact FOPDT plant (exact_fopdt.hpp).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cdlab/core/disturbance.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/structure.hpp"
#include "cdlab/identifier/identify.hpp"
#include "exact_fopdt.hpp"

namespace cdlab::ident {
namespace {

Eigen::VectorXd paper_c() { return (Eigen::VectorXd(3) << 1.0, 0.9, 0.7).finished(); }

Eigen::VectorXd blown_film_c() {
  Eigen::VectorXd c(7);
  for (int j = 0; j < 7; ++j) c(j) = std::exp(-(j * j) / 8.0);
  return c;
}

// Drives the runner against the exact plant, y = x + N(0, sigma^2) noise.
BumpData run(const BumpPlan& plan, const Eigen::MatrixXd& g, double tau, double theta, double sigma,
             std::uint64_t seed) {
  test::ExactFopdt plant(g, tau, theta, plan.sample_time);
  BumpTestRunner runner(plan);
  core::Rng rng(seed);
  Eigen::VectorXd v(plan.n);
  while (!runner.done()) {
    core::gaussian_noise(rng, sigma, v);
    const Eigen::VectorXd y = plant.x() + v;
    plant.step(runner.on_sample(plant.k(), plant.time(), y));
  }
  return runner.data();
}

struct Case {
  const char* name;
  BumpPlan plan;
  Eigen::VectorXd c;
};

TEST(IdentifierFit, NoiseFreeParametersExact) {
  for (const Case& cs : {Case{"paper-5x5", BumpPlan::paper_5x5(), paper_c()},
                         Case{"blown-film-45", BumpPlan::blown_film_45(), blown_film_c()}}) {
    BumpPlan plan = cs.plan;
    plan.settle_taus = 40.0;  // transient e^-40 ~ 4e-18 at the scan: steady state to 1e-12
    const core::CirculantStructure s(plan.n, static_cast<int>(cs.c.size()));
    const BumpData data = run(plan, s.matrix(cs.c), 1.0, 1.0, 0.0, 1);
    ASSERT_EQ(data.scans.size(), 5u);
    for (const auto& scan : data.scans) {
      EXPECT_LT((scan.y - s.matrix(cs.c) * scan.u).cwiseAbs().maxCoeff(), 1e-12) << cs.name;
    }
    const ParameterFit fit = fit_parameters(s, data, LeastSquaresSettings{});
    ASSERT_EQ(fit.status, FitStatus::ok) << fit.message;
    EXPECT_LT((fit.c - cs.c).cwiseAbs().maxCoeff(), 1e-9) << cs.name;
    EXPECT_LT(fit.rss, 1e-20) << cs.name;
  }
}

TEST(IdentifierFit, NoiseFreeDynamicsWithinOnePercent) {
  for (double theta : {1.0, 0.37}) {
    for (const Case& cs : {Case{"paper-5x5", BumpPlan::paper_5x5(), paper_c()},
                           Case{"blown-film-45", BumpPlan::blown_film_45(), blown_film_c()}}) {
      const core::CirculantStructure s(cs.plan.n, static_cast<int>(cs.c.size()));
      // Default wait (theta_prior + 8 tau_prior = 9): the scan is 1 - e^-8 (or -8.63) settled.
      const BumpData data = run(cs.plan, s.matrix(cs.c), 1.0, theta, 0.0, 1);
      const ParameterFit fit = fit_parameters(s, data, LeastSquaresSettings{});
      const DynamicsFit dyn = fit_dynamics(data.responses, s, fit.c, DynamicsFitSettings{});
      ASSERT_EQ(dyn.status, DynamicsStatus::ok) << dyn.message;
      EXPECT_NEAR(dyn.tau, 1.0, 0.01) << cs.name << " theta " << theta;
      EXPECT_NEAR(dyn.theta, theta, 0.01 * theta) << cs.name << " theta " << theta;
      // The fitted model (superposed FOPDT steps, common gain factor) is exact for these data,
      // so the noise-free fit is in fact exact up to rounding.
      EXPECT_NEAR(dyn.tau, 1.0, 1e-8) << cs.name << " theta " << theta;
      EXPECT_NEAR(dyn.theta, theta, 1e-8) << cs.name << " theta " << theta;
      EXPECT_NEAR(dyn.gain_factor, 1.0, 1e-3) << cs.name;  // 1 / (1 - e^-8) at most
    }
  }
}

// sigma_v = 0.2 on every sample. One identification run determines theta only to ~0.033
// (paper-5x5) or ~0.018 (blown-film-45) time units, so a 10% bound on theta = 0.37 is below
// the information in the data and cannot hold run by run. What must hold: the estimates are
// unbiased, their spread matches the standard errors the fit reports, and 10% holds on every
// run where 10% is at least 3 of those standard errors (blown-film-45 at theta = 1).
TEST(IdentifierFit, NoisyDynamicsUnbiasedWithHonestErrors) {
  const int seeds = 60;
  for (double theta : {1.0, 0.37}) {
    for (const Case& cs : {Case{"paper-5x5", BumpPlan::paper_5x5(), paper_c()},
                           Case{"blown-film-45", BumpPlan::blown_film_45(), blown_film_c()}}) {
      const core::CirculantStructure s(cs.plan.n, static_cast<int>(cs.c.size()));
      Eigen::ArrayXd e_tau(seeds), e_theta(seeds), sd_tau(seeds), sd_theta(seeds);
      for (int seed = 0; seed < seeds; ++seed) {
        const BumpData data = run(cs.plan, s.matrix(cs.c), 1.0, theta, 0.2, 100 + seed);
        const ParameterFit fit = fit_parameters(s, data, LeastSquaresSettings{});
        const DynamicsFit dyn = fit_dynamics(data.responses, s, fit.c, DynamicsFitSettings{});
        ASSERT_EQ(dyn.status, DynamicsStatus::ok) << dyn.message;
        e_tau(seed) = dyn.tau - 1.0;
        e_theta(seed) = dyn.theta - theta;
        sd_tau(seed) = dyn.tau_sd;
        sd_theta(seed) = dyn.theta_sd;
      }
      const auto spread = [](const Eigen::ArrayXd& e) {
        return std::sqrt((e - e.mean()).square().sum() / (e.size() - 1));
      };
      const double s_tau = spread(e_tau), s_theta = spread(e_theta);
      const int within = ((e_tau.abs() <= 0.1) && (e_theta.abs() <= 0.1 * theta)).count();
      std::printf(
          "%s theta %.2f: tau bias %+.4f sd %.4f (reported %.4f), theta bias %+.4f sd %.4f "
          "(reported %.4f), both within 10%%: %d/%d\n",
          cs.name, theta, e_tau.mean(), s_tau, sd_tau.mean(), e_theta.mean(), s_theta,
          sd_theta.mean(), within, seeds);
      // Unbiased: mean error within 4 standard errors of the mean.
      EXPECT_LT(std::abs(e_tau.mean()), 4.0 * s_tau / std::sqrt(seeds)) << cs.name << theta;
      EXPECT_LT(std::abs(e_theta.mean()), 4.0 * s_theta / std::sqrt(seeds)) << cs.name << theta;
      // Reported standard errors match the spread (sd of a 60-sample sd is ~9%).
      EXPECT_NEAR(sd_tau.mean() / s_tau, 1.0, 0.3) << cs.name << theta;
      EXPECT_NEAR(sd_theta.mean() / s_theta, 1.0, 0.3) << cs.name << theta;
      if (0.1 >= 3.0 * s_tau && 0.1 * theta >= 3.0 * s_theta) {
        EXPECT_EQ(within, seeds) << cs.name << " theta " << theta;
      }
    }
  }
}

TEST(IdentifierFit, IdentifyProducesAValidProcessModel) {
  const BumpPlan plan = BumpPlan::paper_5x5();
  const core::CirculantStructure s(5, 3);
  const BumpData data = run(plan, s.matrix(paper_c()), 1.0, 1.0, 0.2, 7);
  IdentifierSettings settings;
  const IdentificationResult res = identify(data, 5, settings, paper_c(), 3);
  ASSERT_EQ(res.status, IdentifyStatus::ok) << res.message;
  const core::ProcessModel& m = res.model;
  EXPECT_NO_THROW(m.validate());
  EXPECT_EQ(m.version, 3u);
  EXPECT_EQ(m.gains.size(), 3);
  EXPECT_TRUE(m.u.size() == 0 && m.v.size() == 0);
  EXPECT_NEAR(m.tau, 1.0, 0.1);
  EXPECT_NEAR(m.theta, 1.0, 0.1);
  // Radii of the 5-test design (Figure 6): 1.96 * 0.2, 1.96 * sqrt(0.02).
  EXPECT_NEAR(m.gain_radius(0), 0.3920, 5e-5);
  EXPECT_NEAR(m.gain_radius(1), 0.2772, 5e-5);
  EXPECT_NEAR(m.gain_radius(2), 0.2772, 5e-5);
  // G_m from the model equals G(c_hat).
  EXPECT_LT((m.matrix() - s.matrix(res.fit.c)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(res.report.truth(0), 4.2, 1e-12);
  EXPECT_NEAR(res.report.truth(1), 0.4236, 1e-4);
  EXPECT_NEAR(res.report.truth(2), -0.0236, 1e-4);
  int unsure = 0;
  for (bool c : m.confident) unsure += c ? 0 : 1;
  EXPECT_EQ(res.report.unsure, unsure);
}

TEST(IdentifierFit, ToeplitzGainsAndFirstOrderJacobian) {
  const BumpPlan plan = BumpPlan::paper_5x5();
  const core::ToeplitzStructure s(5, 3);
  const Eigen::VectorXd c = paper_c();
  BumpPlan long_plan = plan;
  long_plan.settle_taus = 40.0;
  const BumpData data = run(long_plan, s.matrix(c), 1.0, 1.0, 0.0, 1);
  const ParameterFit fit = fit_parameters(s, data, LeastSquaresSettings{});
  ASSERT_EQ(fit.status, FitStatus::ok);
  EXPECT_LT((fit.c - c).cwiseAbs().maxCoeff(), 1e-9);
  const GainEstimate est = estimate_gains(s, fit);
  const core::PseudoSvd truth = core::pseudo_svd(s.matrix(c));
  EXPECT_LT((est.gains - truth.gains).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((true_gains(s, est, c) - truth.gains).cwiseAbs().maxCoeff(), 1e-9);
  // d lambda = J dc: central differences agree to O(h^2).
  const Eigen::MatrixXd j = direction_gain_jacobian(s, est.u, est.v);
  const double h = 1e-5;
  for (int p = 0; p < 3; ++p) {
    Eigen::VectorXd cp = c, cm = c;
    cp(p) += h;
    cm(p) -= h;
    const Eigen::VectorXd fd =
        (core::pseudo_svd(s.matrix(cp)).gains - core::pseudo_svd(s.matrix(cm)).gains) / (2 * h);
    EXPECT_LT((fd - j.col(p)).cwiseAbs().maxCoeff(), 1e-6) << "parameter " << p;
  }
  // Covariance is the propagated one.
  EXPECT_LT((est.covariance - j * fit.covariance * j.transpose()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(IdentifierFit, IdentifyToeplitzModelCarriesDirections) {
  BumpPlan plan = BumpPlan::paper_5x5();
  const core::ToeplitzStructure s(5, 3);
  const BumpData data = run(plan, s.matrix(paper_c()), 1.0, 1.0, 0.2, 11);
  IdentifierSettings settings;
  settings.structure = core::StructureKind::toeplitz;
  const IdentificationResult res = identify(data, 5, settings, paper_c());
  ASSERT_EQ(res.status, IdentifyStatus::ok) << res.message;
  EXPECT_NO_THROW(res.model.validate());
  EXPECT_EQ(res.model.gains.size(), 5);
  EXPECT_EQ(res.model.u.rows(), 5);
  EXPECT_EQ(res.model.u.cols(), 5);
  EXPECT_LT((res.model.matrix() - s.matrix(res.fit.c)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(res.report.truth.size(), 5);
}

TEST(IdentifierFit, GeneralStructureFromOneActuatorIsRankDeficient) {
  const BumpPlan plan = BumpPlan::paper_5x5();
  const core::CirculantStructure s(5, 3);
  const BumpData data = run(plan, s.matrix(paper_c()), 1.0, 1.0, 0.2, 3);
  IdentifierSettings settings;
  settings.structure = core::StructureKind::general;
  const IdentificationResult res = identify(data, 5, settings);
  EXPECT_EQ(res.status, IdentifyStatus::fit_failed);
  EXPECT_EQ(res.fit.status, FitStatus::rank_deficient);
  EXPECT_NE(res.message.find("5 of the 25"), std::string::npos) << res.message;
}

}  // namespace
}  // namespace cdlab::ident
