// Per-direction closed-loop diagnosis (experiment/include/cdlab/experiment/diagnosis.hpp):
// closed forms, a second independent gain-margin computation, the paper's claims, and the
// simulated growth rate of an unconstrained run with the real plant and controller cores.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <map>
#include <numbers>
#include <thread>

#include "cdlab/config/controllers.hpp"
#include "cdlab/config/scenario.hpp"
#include "cdlab/config/true_model.hpp"
#include "cdlab/controllers/builtin.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/structure.hpp"
#include "cdlab/experiment/diagnosis.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "cdlab/identifier/scenario_setup.hpp"
#include "cdlab/loopshaping/design.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "cdlab/svd/svd_controller.hpp"

using namespace cdlab;
using experiment::ArmDiagnosis;
using experiment::DirectionDiagnosis;

namespace {

const ArmDiagnosis& arm_named(const std::vector<ArmDiagnosis>& arms, const std::string& name) {
  for (const auto& a : arms)
    if (a.arm == name) return a;
  throw std::runtime_error("no arm " + name);
}

}  // namespace

// The exact ZOH sample of e^{-theta s}/(tau s + 1): a = e^{-Ts/tau}, and a fractional delay
// splits the input weight 1 - a between two samples.
TEST(Diagnosis, SampledFopdtSplitsFractionalDelay) {
  const auto whole = experiment::sample_fopdt(1.0, 1.0, 0.1);
  EXPECT_EQ(whole.delay, 10);
  EXPECT_NEAR(whole.a, std::exp(-0.1), 1e-15);
  EXPECT_NEAR(whole.b0, 1.0 - std::exp(-0.1), 1e-15);
  EXPECT_EQ(whole.b1, 0.0);
  const auto half = experiment::sample_fopdt(1.0, 1.05, 0.1);
  EXPECT_EQ(half.delay, 10);
  // The later half of the interval sees u_k-D: weight 1 - e^{-0.05}; the first half u_k-D-1.
  EXPECT_NEAR(half.b0, 1.0 - std::exp(-0.05), 1e-15);
  EXPECT_NEAR(half.b1, std::exp(-0.05) - std::exp(-0.1), 1e-15);
  EXPECT_THROW(experiment::sample_fopdt(0.0, 1.0, 0.1), std::invalid_argument);
  EXPECT_THROW(experiment::sample_fopdt(1.0, 1e6, 0.1), std::invalid_argument);
}

// Without delay the QPF loop is second order: x_k+1 = a x_k + g (1 - a) m_k, m_k = m_k-1 -
// alpha kappa x_k, characteristic polynomial z^2 - (1 + a - q) z + a with q = alpha kappa g (1 -
// a). Its roots by the quadratic formula against the eigenvalues of the state-space loop.
TEST(Diagnosis, UndelayedQpfLoopMatchesQuadraticFormula) {
  const auto p = experiment::sample_fopdt(1.0, 0.0, 0.1);
  for (double ratio : {-0.5, 0.3, 1.0, 25.0, 60.0}) {
    const double alpha = 0.5, kappa = 1.0 / 2.0, g = 2.0 * ratio;
    const double q = alpha * kappa * g * (1.0 - p.a);
    const std::complex<double> b = 1.0 + p.a - q;
    const std::complex<double> disc = std::sqrt(b * b - 4.0 * p.a);
    const double expected = std::max(std::abs((b + disc) / 2.0), std::abs((b - disc) / 2.0));
    const auto poles = experiment::closed_loop_poles(experiment::qpf_law(alpha, kappa), p, g);
    EXPECT_NEAR(poles.spectral_radius, expected, 1e-12) << "ratio " << ratio;
  }
  // Stability ends where a root reaches z = -1: 1 + (1 + a - q) + a = 0, q = 2 (1 + a).
  const double r_c = experiment::critical_gain_ratio(experiment::qpf_law(0.5, 0.5), p, 2.0);
  EXPECT_NEAR(r_c, 2.0 * (1.0 + p.a) / (0.5 * 0.5 * 2.0 * (1.0 - p.a)), 1e-9 * r_c);
}

// The critical gain ratio (frequency response, no eigenvalues) against the loop-shaping
// library's own gain margin (phase unwrapping, written independently) for its PI at h = 1, and
// against the eigenvalues: stable just below it, unstable just above.
TEST(Diagnosis, CriticalRatioAgreesWithLoopShapingGainMarginAndEigenvalues) {
  for (double theta : {0.0, 0.35, 1.0, 1.05, 2.5}) {
    const double tau = 1.0, ts = 0.1, lambda = std::max(1.7 * theta, ts), g = 0.7;
    const auto p = experiment::sample_fopdt(tau, theta, ts);
    const double kp = tau / (g * (lambda + theta));
    const auto law = experiment::loopshaping_law(kp, kp * ts / tau);
    const double r_c = experiment::critical_gain_ratio(law, p, g);
    EXPECT_NEAR(r_c, loopshaping::nominal_gain_margin(tau, theta, lambda, ts), 1e-6 * r_c)
        << "theta " << theta;
    EXPECT_LT(experiment::closed_loop_poles(law, p, 0.999 * r_c * g).spectral_radius, 1.0);
    EXPECT_GT(experiment::closed_loop_poles(law, p, 1.001 * r_c * g).spectral_radius, 1.0);
    // Theorem 1: any negative ratio is unstable under integral action.
    EXPECT_GT(experiment::closed_loop_poles(law, p, -0.01 * g).spectral_radius, 1.0);
  }
}

// Paper Table 1's model has the third gain (spatial frequency 2) of the wrong sign: the QPF,
// which uses every direction, has an unstable loop there, caused by the sign. Its first-order
// growth is the integrator's pole 1 - alpha r with r = -0.0236 / 0.0567 (delay ignored), so
// the radius lies between 1 and that. The SVD controller leaves that direction alone.
TEST(Diagnosis, Paper5x5Table1QpfThirdDirectionIsUnstableByWrongSign) {
  const auto s = config::load_scenario("paper-5x5-table1");
  const auto model = experiment::identify_in_process(s, 1);
  const auto arms = experiment::diagnose_arms(s, model);
  const double alpha = 1.0 - std::exp(-0.1 / 2.7);
  for (const std::string name : {"qpf-cs1", "qpf-cs2"}) {
    const ArmDiagnosis& qpf = arm_named(arms, name);
    ASSERT_TRUE(qpf.diagnosed) << qpf.note;
    ASSERT_EQ(qpf.directions.size(), 3u);
    const DirectionDiagnosis& third = qpf.directions[2];
    EXPECT_EQ(third.frequency, 2);
    EXPECT_EQ(third.multiplicity, 2);
    EXPECT_LT(third.true_gain, 0.0);
    EXPECT_GT(third.model_gain, 0.0);
    EXPECT_TRUE(third.controlled);
    EXPECT_FALSE(third.stable);
    EXPECT_EQ(third.cause, "wrong sign");
    EXPECT_GT(third.spectral_radius, 1.0);
    EXPECT_LT(third.spectral_radius, 1.0 + alpha * 0.0236 / 0.0567 + 1e-9);
    for (int i = 0; i < 2; ++i) {
      EXPECT_TRUE(qpf.directions[static_cast<std::size_t>(i)].stable) << name << " " << i;
      EXPECT_EQ(qpf.directions[static_cast<std::size_t>(i)].cause, "stable");
    }
    std::printf("%s: spectral radii", name.c_str());
    for (const auto& d : qpf.directions)
      std::printf(" %.6f (%s, e-fold %.2f, r_c %.3f)", d.spectral_radius, d.cause.c_str(),
                  d.efold_time, d.critical_gain_ratio);
    std::printf("\n");
  }
  const ArmDiagnosis& svd = arm_named(arms, "svd");
  ASSERT_TRUE(svd.diagnosed) << svd.note;
  EXPECT_FALSE(svd.directions[2].controlled);
  EXPECT_EQ(svd.directions[2].cause, "not controlled");
  EXPECT_TRUE(svd.directions[0].stable);
  EXPECT_TRUE(svd.directions[1].stable);
}

// The paper's robustness claim, checked on the sampled loop: an SVD-controlled direction whose
// design has sup mu < 1 is stable for every true gain inside the 95% interval. Over 200 seeds of
// blown-film-45 (identification only; the diagnosis needs no closed-loop run), every controlled
// direction with the true gain inside its interval must be stable. How often the true gain lies
// outside, and what the diagnosis says then, is printed (a 95% interval misses about 5%).
TEST(Diagnosis, BlownFilmSvdStableWhenTrueGainInsideInterval) {
  const auto s = config::load_scenario("blown-film-45");
  const auto plant = experiment::true_plant(s);
  const auto& registry = controllers::builtin_controllers();
  struct Tally {
    int controlled = 0, inside = 0, inside_unstable = 0, outside = 0, outside_unstable = 0;
    int mu_not_below_one = 0;
    int outside_near_zero = 0;  // |true gain| <= radius: a sign no interval of that width knows
    double worst_inside_radius = 0.0;
    std::map<std::string, int> outside_causes;
    std::vector<std::string> outside_cases;
  };
  constexpr int kSeeds = 200;
  constexpr int kJobs = 2;
  std::vector<Tally> tallies(kJobs);
  std::vector<std::thread> workers;
  for (int j = 0; j < kJobs; ++j) {
    workers.emplace_back([&, j] {
      Tally& t = tallies[static_cast<std::size_t>(j)];
      for (int seed = 1 + j; seed <= kSeeds; seed += kJobs) {
        const auto model = experiment::identify_in_process(s, static_cast<std::uint64_t>(seed));
        auto core = config::build_controller(registry, s, "svd", "CS-1");
        core->set_model(model);
        const auto& design = dynamic_cast<const svd::SvdController&>(*core).design();
        const auto diag = experiment::diagnose_controller(*core, model, plant);
        for (const auto& d : diag.directions) {
          if (!d.controlled) continue;
          ++t.controlled;
          const double mu = design.directions[static_cast<std::size_t>(d.column)].mu_peak;
          if (!(mu < 1.0)) ++t.mu_not_below_one;
          if (std::abs(d.true_gain - d.model_gain) <= d.model_radius) {
            ++t.inside;
            t.inside_unstable += !d.stable;
            t.worst_inside_radius = std::max(t.worst_inside_radius, d.spectral_radius);
          } else {
            ++t.outside;
            t.outside_unstable += !d.stable;
            t.outside_near_zero += std::abs(d.true_gain) <= d.model_radius;
            ++t.outside_causes[d.cause];
            char line[256];
            std::snprintf(line, sizeof line,
                          "seed %d k=%d true %.4f model %.4f radius %.4f ratio %.3f r_c %.2f "
                          "rho %.5f %s",
                          seed, d.frequency, d.true_gain, d.model_gain, d.model_radius,
                          d.gain_ratio, d.critical_gain_ratio, d.spectral_radius, d.cause.c_str());
            t.outside_cases.emplace_back(line);
          }
        }
      }
    });
  }
  for (auto& w : workers) w.join();
  Tally all;
  for (const auto& t : tallies) {
    all.controlled += t.controlled;
    all.inside += t.inside;
    all.inside_unstable += t.inside_unstable;
    all.outside += t.outside;
    all.outside_unstable += t.outside_unstable;
    all.mu_not_below_one += t.mu_not_below_one;
    all.outside_near_zero += t.outside_near_zero;
    all.worst_inside_radius = std::max(all.worst_inside_radius, t.worst_inside_radius);
    for (const auto& [c, n] : t.outside_causes) all.outside_causes[c] += n;
    all.outside_cases.insert(all.outside_cases.end(), t.outside_cases.begin(),
                             t.outside_cases.end());
  }
  std::printf(
      "blown-film-45, %d seeds: %d SVD-controlled distinct directions; true gain inside its 95%% "
      "interval in %d (unstable: %d, largest spectral radius %.5f), outside in %d (%.1f%%; "
      "unstable: %d)\n",
      kSeeds, all.controlled, all.inside, all.inside_unstable, all.worst_inside_radius, all.outside,
      100.0 * all.outside / std::max(1, all.controlled), all.outside_unstable);
  // A direction is controlled only when its interval excludes zero, so a true gain within one
  // radius of zero is outside whenever it is controlled: a selection effect, not a coverage
  // failure of the interval.
  std::printf(
      "  of those outside, %d have |true gain| <= radius (controlled only because the "
      "estimate came out far from zero)\n",
      all.outside_near_zero);
  for (const auto& [c, n] : all.outside_causes)
    std::printf("  outside the interval, diagnosis '%s': %d\n", c.c_str(), n);
  for (const auto& line : all.outside_cases) std::printf("  %s\n", line.c_str());
  ASSERT_GT(all.controlled, 0);
  EXPECT_EQ(all.mu_not_below_one, 0);
  EXPECT_EQ(all.inside_unstable, 0);
}

namespace {

/// Least-squares slope of log(values) against times.
double log_slope(const std::vector<double>& t, const std::vector<double>& v) {
  double st = 0, sy = 0, stt = 0, sty = 0;
  const double n = static_cast<double>(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double y = std::log(v[i]);
    st += t[i];
    sy += y;
    stt += t[i] * t[i];
    sty += t[i] * y;
  }
  return (n * sty - st * sy) / (n * stt - st * st);
}

/// Decay (or growth) rate and period of a damped oscillation from samples spaced h apart, by
/// Prony's linear prediction: a pair of poles z, conj(z) makes every component satisfy
/// p_{k+1} = c1 p_k + c2 p_{k-1} with c1 = 2 Re(z^h), c2 = -|z|^{2h} (here h steps of the
/// series). Least squares over all rows of all components. Returns {ln|z| per step, period in
/// steps}.
std::pair<double, double> prony_rate(const std::vector<std::vector<double>>& series, int h) {
  std::vector<Eigen::Vector2d> rows;
  std::vector<double> rhs;
  for (const auto& p : series)
    for (std::size_t k = static_cast<std::size_t>(h); k + static_cast<std::size_t>(h) < p.size();
         ++k) {
      rows.emplace_back(p[k], p[k - static_cast<std::size_t>(h)]);
      rhs.push_back(p[k + static_cast<std::size_t>(h)]);
    }
  Eigen::MatrixXd a(static_cast<Eigen::Index>(rows.size()), 2);
  Eigen::VectorXd b(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    a.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
    b(static_cast<Eigen::Index>(i)) = rhs[i];
  }
  const Eigen::Vector2d c = a.colPivHouseholderQr().solve(b);
  const double rho_h = std::sqrt(-c(1));  // |z|^h
  const double phi_h = std::acos(c(0) / (2.0 * rho_h));
  return {std::log(rho_h) / h, 2.0 * std::numbers::pi * h / phi_h};
}

}  // namespace

// The diagnosis against a simulation: paper-5x5-table1, the real QPF core and the CVODE plant
// with a constraint set so wide it never binds and no noise. The noise-free profile is projected
// on the columns of R of a direction, and its growth (or decay) rate is fitted over a window
// where the direction's dominant pole dominates; it must agree with ln(spectral radius) / Ts
// within 5%. The unstable direction: spatial frequency 2 (wrong sign, a real dominant pole: a
// log-linear fit of the projection's norm). The stable one: frequency 1, whose dominant pole is
// a complex pair (a damped oscillation: Prony's linear prediction, which also gives the period).
TEST(Diagnosis, AgreesWithSimulatedGrowthRateOfUnconstrainedQpf) {
  auto s = config::load_scenario("paper-5x5-table1");
  core::ConstraintSet wide;
  wide.name = "wide";
  wide.u_min = -1e30;
  wide.u_max = 1e30;
  wide.bend_limit = 1e30;
  s.constraint_sets["wide"] = wide;
  const auto model = experiment::identify_in_process(s, 1);
  const auto& registry = controllers::builtin_controllers();
  auto qpf = config::build_controller(registry, s, "qpf", "wide");
  qpf->set_model(model);
  const auto diag = experiment::diagnose_controller(*qpf, model, experiment::true_plant(s));
  ASSERT_TRUE(diag.diagnosed);
  const DirectionDiagnosis& unstable = diag.directions[2];
  const DirectionDiagnosis& stable = diag.directions[1];
  ASSERT_FALSE(unstable.stable);
  ASSERT_TRUE(stable.stable);
  ASSERT_EQ(unstable.period, 0.0);  // real dominant pole
  ASSERT_GT(stable.period, 0.0);    // complex dominant pair

  plant::ArmSetup setup;
  setup.arm = "qpf-cs1";
  setup.constraint_set = "wide";
  setup.disturbance_on = true;
  setup.noise_on = false;
  plant::PlantSimulator plant(plant::scenario_plant_settings(s, "wide"));
  plant::reset_for_arm(plant, s, 1, setup);
  const Eigen::MatrixXd r = core::real_fourier_matrix(s.plant.n);
  const double ts = s.plant.sample_time;
  // Windows (time units), where the dominant pole has outrun the next one of its loop by more
  // than 10^-6 (paper-5x5-table1: |z2/z1| = 0.62 at frequency 1, 0.86 at frequency 2): the
  // stable direction over t = 10..35, before the growing direction, 10^6 times larger by then,
  // makes CVODE's relative tolerance (1e-10 of the positions) felt; the unstable one over
  // t = 40..100.
  std::vector<double> t_u, v_u;
  std::vector<std::vector<double>> p_s(2);
  Eigen::VectorXd command(s.plant.n);
  Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Zero(s.plant.n);
  qpf->start(plant.applied_input());
  const long samples = std::lround(100.0 / ts);
  for (long k = 0; k <= samples; ++k) {
    const double t = plant.time();
    const Eigen::VectorXd modal = r.transpose() * plant.noise_free_output();
    if (t >= 10.0 - 1e-9 && t <= 35.0 + 1e-9) {
      p_s[0].push_back(modal(1));  // frequency 1: columns 1, 2
      p_s[1].push_back(modal(2));
    }
    if (t >= 40.0 - 1e-9) {
      t_u.push_back(t);
      v_u.push_back(std::hypot(modal(3), modal(4)));  // frequency 2: columns 3, 4
    }
    qpf->step(plant.measure(), plant.applied_input(), limited, command);
    const auto& lim = plant.apply(command);
    ASSERT_FALSE(lim.info.limited.any()) << "a limit bound at k = " << k;
    plant.advance();
  }
  const double predicted_u = std::log(unstable.spectral_radius) / ts;
  const double predicted_s = std::log(stable.spectral_radius) / ts;
  const double fitted_u = log_slope(t_u, v_u);
  const auto [rate_step, period_steps] = prony_rate(p_s, 10);
  const double fitted_s = rate_step / ts;
  std::printf("growth rate, frequency 2: diagnosis %.6f, simulation %.6f per time unit\n",
              predicted_u, fitted_u);
  std::printf(
      "decay rate, frequency 1: diagnosis %.6f, simulation %.6f per time unit; period "
      "%.4f, simulation %.4f\n",
      predicted_s, fitted_s, stable.period, period_steps * ts);
  EXPECT_GT(fitted_u, 0.0);
  EXPECT_LT(fitted_s, 0.0);
  EXPECT_NEAR(fitted_u, predicted_u, 0.05 * std::abs(predicted_u));
  EXPECT_NEAR(fitted_s, predicted_s, 0.05 * std::abs(predicted_s));
  EXPECT_NEAR(period_steps * ts, stable.period, 0.05 * stable.period);
}

// An external controller's law is not known in-process: no directions, a note saying so.
TEST(Diagnosis, ExternalControllerIsNotDiagnosed) {
  auto s = config::load_scenario("paper-5x5-table1");
  config::ControllerSpec pi;
  pi.name = "pi";
  pi.kind = "pi";
  pi.command = "my-pi-controller";
  s.controllers["pi"] = pi;
  s.run.arms[0].controller = "pi";
  const auto arms = experiment::diagnose_arms(s, experiment::identify_in_process(s, 1));
  ASSERT_EQ(arms.size(), s.run.arms.size());
  EXPECT_FALSE(arms[0].diagnosed);
  EXPECT_TRUE(arms[0].directions.empty());
  EXPECT_NE(arms[0].note.find("external controller 'pi'"), std::string::npos) << arms[0].note;
  EXPECT_TRUE(arms[1].diagnosed);
}

// A flat web (Toeplitz) is not diagonal in Fourier directions: the diagnosis uses the model's
// pseudo-SVD directions. For the true model they are the plant's own eigenvectors, so the true
// gain in each equals the model gain and nothing is neglected (coupling at rounding level); the
// loops are then the nominal ones, stable for QPF and SVD alike. A model whose directions are
// those of a different matrix shows its coupling.
TEST(Diagnosis, ToeplitzUsesPseudoSvdDirections) {
  auto s = config::load_scenario("paper-5x5");
  s.plant.structure = core::StructureKind::toeplitz;
  const auto truth = config::true_model(s);
  const auto plant = experiment::true_plant(s);
  const auto& registry = controllers::builtin_controllers();
  for (const std::string name : {"qpf", "svd"}) {
    auto core = config::build_controller(registry, s, name, "CS-1");
    core->set_model(truth);
    const auto d = experiment::diagnose_controller(*core, truth, plant);
    ASSERT_TRUE(d.diagnosed) << d.note;
    ASSERT_EQ(d.directions.size(), 5u);
    for (const auto& x : d.directions) {
      EXPECT_EQ(x.frequency, -1);
      EXPECT_NEAR(x.gain_ratio, 1.0, 1e-9) << name << " " << x.direction;
      EXPECT_LT(x.coupling, 1e-9) << name << " " << x.direction;
      if (x.controlled) {
        EXPECT_TRUE(x.stable) << name << " " << x.direction;
      }
    }
  }
  // The circulant matrix's eigenvectors are not the Toeplitz plant's.
  core::ProcessModel other = truth;
  const auto circ = core::pseudo_svd(
      core::make_structure(core::StructureKind::circulant, 5, 3)->matrix(s.plant.parameters));
  other.u = circ.u;
  other.v = circ.v;
  other.gains = circ.gains;
  auto qpf = config::build_controller(registry, s, "qpf", "CS-1");
  qpf->set_model(other);
  const auto d = experiment::diagnose_controller(*qpf, other, plant);
  double largest = 0.0;
  for (const auto& x : d.directions) largest = std::max(largest, x.coupling);
  EXPECT_GT(largest, 1e-3);
}
