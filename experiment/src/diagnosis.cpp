#include "cdlab/experiment/diagnosis.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "cdlab/config/controllers.hpp"
#include "cdlab/config/true_model.hpp"
#include "cdlab/controllers/builtin.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/text_format.hpp"
#include "cdlab/loopshaping/design.hpp"
#include "cdlab/loopshaping/loopshaping_controller.hpp"
#include "cdlab/qpf/qpf_controller.hpp"
#include "cdlab/svd/svd_controller.hpp"

namespace cdlab::experiment {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// L_1(e^{jw}) of the header: the law times the sampled plant with the model gain.
std::complex<double> nominal_loop(const ModalLaw& law, const SampledFopdt& p, double model_gain,
                                  double w) {
  const std::complex<double> zi = std::polar(1.0, -w);  // z^-1
  const std::complex<double> plant =
      model_gain * std::pow(zi, p.delay + 1) * (p.b0 + p.b1 * zi) / (1.0 - p.a * zi);
  return law_response(law, w) * plant;
}

/// One direction to diagnose: where it is and its gains.
struct DirectionSite {
  int column = 0;
  int frequency = -1;
  int multiplicity = 1;
  double spatial_frequency = 0.0;
  double model_gain = 0.0;
  double model_radius = 0.0;
  double true_gain = 0.0;
  double coupling = 0.0;
};

std::vector<DirectionSite> direction_sites(const core::ProcessModel& model, const TruePlant& plant,
                                           Eigen::MatrixXd* u_out, Eigen::MatrixXd* v_out) {
  const int n = model.n;
  if (plant.g.rows() != n || plant.g.cols() != n) {
    throw std::invalid_argument("diagnosis: the model has n = " + std::to_string(n) +
                                ", the plant n = " + std::to_string(plant.g.rows()));
  }
  const bool circulant_model = model.structure == core::StructureKind::circulant;
  Eigen::MatrixXd u, v;
  if (circulant_model) {
    u = core::real_fourier_matrix(n);
    v = u;
  } else {
    u = model.u;
    v = model.v;
    if (u.rows() != n || u.cols() != n || v.rows() != n || v.cols() != n)
      throw std::invalid_argument("diagnosis: the model's directions u, v are not n x n");
  }
  std::vector<DirectionSite> sites;
  if (circulant_model && plant.structure == core::StructureKind::circulant) {
    // R diagonalises model and plant alike: one exactly decoupled loop per spatial frequency.
    const int distinct = core::distinct_gain_count(n);
    if (model.gains.size() != distinct || plant.distinct_gains.size() != distinct)
      throw std::invalid_argument("diagnosis: circulant gains do not have n/2 + 1 entries");
    for (int k = 0; k < distinct; ++k) {
      DirectionSite d;
      d.column = k == 0 ? 0 : 2 * k - 1;
      d.frequency = k;
      d.multiplicity = core::multiplicity_of_frequency(n, k);
      d.spatial_frequency = static_cast<double>(k) / n;
      d.model_gain = model.gains(k);
      d.model_radius = k < model.gain_radius.size() ? model.gain_radius(k) : 0.0;
      d.true_gain = plant.distinct_gains(k);
      sites.push_back(d);
    }
  } else {
    const Eigen::MatrixXd m = u.transpose() * plant.g * v;
    const Eigen::VectorXd gains = model.direction_gains();
    const Eigen::VectorXd radius = model.direction_radius();
    for (int i = 0; i < n; ++i) {
      DirectionSite d;
      d.column = i;
      d.frequency = circulant_model ? core::frequency_of_column(n, i) : -1;
      d.spatial_frequency = circulant_model ? static_cast<double>(d.frequency) / n
                                            : loopshaping::direction_frequency(v.col(i));
      d.model_gain = gains(i);
      d.model_radius = radius(i);
      d.true_gain = m(i, i);
      const double row = std::sqrt(std::max(0.0, m.row(i).squaredNorm() - m(i, i) * m(i, i)));
      const double col = std::sqrt(std::max(0.0, m.col(i).squaredNorm() - m(i, i) * m(i, i)));
      d.coupling = std::abs(m(i, i)) > 0.0 ? std::max(row, col) / std::abs(m(i, i)) : kInf;
      sites.push_back(d);
    }
  }
  if (u_out) *u_out = std::move(u);
  if (v_out) *v_out = std::move(v);
  return sites;
}

/// Fills the loop figures of one direction from its law (nullptr: not controlled).
DirectionDiagnosis evaluate(int index, const DirectionSite& site, const ModalLaw* law,
                            const SampledFopdt& plant) {
  DirectionDiagnosis d;
  d.direction = index + 1;
  d.column = site.column;
  d.frequency = site.frequency;
  d.multiplicity = site.multiplicity;
  d.spatial_frequency = site.spatial_frequency;
  d.true_gain = site.true_gain;
  d.model_gain = site.model_gain;
  d.model_radius = site.model_radius;
  d.gain_ratio = site.model_gain != 0.0 ? site.true_gain / site.model_gain : 0.0;
  d.coupling = site.coupling;
  d.controlled = law != nullptr;
  std::complex<double> dominant;
  if (law == nullptr) {
    // Input held: the open loop, whose only non-zero pole is the lag's.
    d.spectral_radius = plant.a;
    dominant = plant.a;
  } else {
    const LoopPoles poles = closed_loop_poles(*law, plant, site.true_gain);
    d.spectral_radius = poles.spectral_radius;
    dominant = poles.dominant;
    d.critical_gain_ratio = critical_gain_ratio(*law, plant, site.model_gain);
  }
  d.stable = d.spectral_radius < 1.0;
  const double log_rho = std::log(d.spectral_radius);
  d.efold_time = d.spectral_radius == 0.0 ? 0.0
                 : log_rho == 0.0         ? kInf
                                          : plant.sample_time / std::abs(log_rho);
  const bool real_positive =
      dominant.real() > 0.0 && std::abs(dominant.imag()) <= 1e-9 * std::abs(dominant);
  d.period = (real_positive || d.spectral_radius == 0.0)
                 ? 0.0
                 : 2.0 * std::numbers::pi * plant.sample_time / std::abs(std::arg(dominant));
  if (!d.controlled)
    d.cause = "not controlled";
  else if (d.stable)
    d.cause = "stable";
  else if (!(d.gain_ratio > 0.0))
    d.cause = "wrong sign";
  else if (d.critical_gain_ratio <= 1.0)
    d.cause = "too fast for delay";
  else
    d.cause = "over-inversion";
  return d;
}

}  // namespace

SampledFopdt sample_fopdt(double tau, double theta, double ts) {
  if (!(std::isfinite(tau) && tau > 0.0) || !(std::isfinite(theta) && theta >= 0.0) ||
      !(std::isfinite(ts) && ts > 0.0)) {
    throw std::invalid_argument(
        "diagnosis: needs tau > 0, theta >= 0 and Ts > 0, got tau = " + core::format_number(tau) +
        ", theta = " + core::format_number(theta) + ", Ts = " + core::format_number(ts));
  }
  const double q = theta / ts;
  if (!(q <= kMaxDiagnosisDelay)) {
    throw std::invalid_argument("diagnosis: the delay theta / Ts = " + core::format_number(q) +
                                " samples is beyond " + std::to_string(kMaxDiagnosisDelay));
  }
  SampledFopdt p;
  p.sample_time = ts;
  p.delay = static_cast<int>(std::floor(q + 1e-9));
  double f = q - p.delay;
  if (f < 1e-9) f = 0.0;
  p.a = std::exp(-ts / tau);
  const double a_rest = std::pow(p.a, 1.0 - f);  // e^{-(1-f) Ts / tau}
  p.b0 = 1.0 - a_rest;
  p.b1 = a_rest - p.a;
  return p;
}

ModalLaw qpf_law(double alpha, double kappa) {
  ModalLaw l;
  l.a = Eigen::MatrixXd::Ones(1, 1);  // xi_k = m_k-1
  l.b = Eigen::VectorXd::Constant(1, alpha * kappa);
  l.c = Eigen::VectorXd::Ones(1);
  l.d = alpha * kappa;
  return l;
}

ModalLaw svd_law(double a_i, double pole, double b_f, double direct) {
  // xi_k = [x_I,k-1, x_F,k-1, e_k-1]:
  //   m_k     = x_I,k-1 + p x_F,k-1 + (a_I + b_F) e_k-1 + (a_I + b_F + D) e_k
  //   x_I,k   = x_I,k-1 + a_I e_k-1 + a_I e_k,   x_F,k = p x_F,k-1 + b_F e_k-1 + b_F e_k
  ModalLaw l;
  if (b_f == 0.0) {
    l.a.resize(2, 2);
    l.a << 1.0, a_i, 0.0, 0.0;
    l.b.resize(2);
    l.b << a_i, 1.0;
    l.c.resize(2);
    l.c << 1.0, a_i;
    l.d = a_i + direct;
    return l;
  }
  l.a.resize(3, 3);
  l.a << 1.0, 0.0, a_i, 0.0, pole, b_f, 0.0, 0.0, 0.0;
  l.b.resize(3);
  l.b << a_i, b_f, 1.0;
  l.c.resize(3);
  l.c << 1.0, pole, a_i + b_f;
  l.d = a_i + b_f + direct;
  return l;
}

ModalLaw loopshaping_law(double kp, double ki_ts) {
  // xi_k = [m_k-1, e_k-1]: m_k = m_k-1 - kp e_k-1 + (kp + ki Ts) e_k.
  ModalLaw l;
  l.a.resize(2, 2);
  l.a << 1.0, -kp, 0.0, 0.0;
  l.b.resize(2);
  l.b << kp + ki_ts, 1.0;
  l.c.resize(2);
  l.c << 1.0, -kp;
  l.d = kp + ki_ts;
  return l;
}

std::complex<double> law_response(const ModalLaw& law, double w) {
  const Eigen::Index q = law.a.rows();
  const std::complex<double> z = std::polar(1.0, w);
  Eigen::MatrixXcd m = -law.a.cast<std::complex<double>>();
  m.diagonal().array() += z;
  const Eigen::VectorXcd x = m.partialPivLu().solve(law.b.cast<std::complex<double>>());
  std::complex<double> out = law.d;
  for (Eigen::Index i = 0; i < q; ++i) out += law.c(i) * x(i);
  return out;
}

Eigen::MatrixXd closed_loop_matrix(const ModalLaw& law, const SampledFopdt& p, double true_gain) {
  const int dl = p.delay;
  const Eigen::Index q = law.a.rows();
  const Eigen::Index dim = 1 + (dl + 1) + q;
  const Eigen::Index reg = 1;          // m_k-1-j at reg + j, j = 0..D
  const Eigen::Index xi = 1 + dl + 1;  // law states
  // The row giving m_k = c . xi_k + d e_k with e_k = -x_k.
  Eigen::RowVectorXd m_row = Eigen::RowVectorXd::Zero(dim);
  m_row(0) = -law.d;
  m_row.segment(xi, q) = law.c.transpose();

  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(dim, dim);
  // x_k+1 = a x_k + g (b0 m_k-D + b1 m_k-D-1)
  a(0, 0) = p.a;
  if (dl == 0)
    a.row(0) += true_gain * p.b0 * m_row;
  else
    a(0, reg + dl - 1) += true_gain * p.b0;
  a(0, reg + dl) += true_gain * p.b1;
  // register: m_k enters, the others shift
  a.row(reg) = m_row;
  for (int j = 1; j <= dl; ++j) a(reg + j, reg + j - 1) = 1.0;
  // law: xi_k+1 = A xi_k - b x_k
  a.block(xi, xi, q, q) = law.a;
  a.block(xi, 0, q, 1) = -law.b;
  return a;
}

LoopPoles closed_loop_poles(const ModalLaw& law, const SampledFopdt& plant, double true_gain) {
  const Eigen::MatrixXd a = closed_loop_matrix(law, plant, true_gain);
  Eigen::EigenSolver<Eigen::MatrixXd> es(a, false);
  if (es.info() != Eigen::Success)
    throw std::runtime_error("diagnosis: eigenvalues of the closed loop did not converge");
  LoopPoles out;
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
    const std::complex<double> z = es.eigenvalues()(i);
    const double r = std::abs(z);
    if (r > out.spectral_radius || (r == out.spectral_radius && z.imag() > out.dominant.imag())) {
      out.spectral_radius = r;
      out.dominant = z;
    }
  }
  if (out.dominant.imag() < 0.0) out.dominant = std::conj(out.dominant);
  return out;
}

double critical_gain_ratio(const ModalLaw& law, const SampledFopdt& plant, double model_gain) {
  if (model_gain == 0.0) throw std::invalid_argument("critical_gain_ratio: model gain is 0");
  constexpr double pi = std::numbers::pi;
  const int points = std::max(4096, 64 * (plant.delay + 2));
  double best = kInf;
  auto consider = [&](double w) {
    const std::complex<double> l = nominal_loop(law, plant, model_gain, w);
    if (l.real() < 0.0 && std::abs(l) > 0.0) best = std::min(best, 1.0 / std::abs(l));
  };
  double w_prev = pi / points;
  double im_prev = nominal_loop(law, plant, model_gain, w_prev).imag();
  for (int i = 2; i <= points; ++i) {
    const double w = pi * i / points;
    const double im = i == points ? 0.0 : nominal_loop(law, plant, model_gain, w).imag();
    if (i == points) {
      consider(pi);  // z = -1: L_1 is real there
    } else if ((im_prev < 0.0) != (im < 0.0) || im == 0.0) {
      double lo = w_prev, hi = w;
      for (int it = 0; it < 100 && hi - lo > 1e-15 * hi; ++it) {
        const double mid = 0.5 * (lo + hi);
        const double im_mid = nominal_loop(law, plant, model_gain, mid).imag();
        ((im_mid < 0.0) == (im_prev < 0.0) ? lo : hi) = mid;
      }
      consider(0.5 * (lo + hi));
    }
    w_prev = w;
    im_prev = im;
  }
  // The crossing argument assumes the loop is stable as r -> 0+; if it is not (a law with an
  // unstable pole of its own), no positive ratio is safe.
  const double small = std::min(best, 1.0) * 1e-3;
  if (closed_loop_poles(law, plant, small * model_gain).spectral_radius >= 1.0) return 0.0;
  return best;
}

TruePlant true_plant(const config::Scenario& s) {
  TruePlant p;
  p.structure = s.plant.structure;
  p.g = s.plant.true_matrix();
  if (p.structure == core::StructureKind::circulant) p.distinct_gains = config::true_gains(s);
  p.dynamics = sample_fopdt(s.plant.tau, s.plant.theta, s.plant.sample_time);
  return p;
}

ArmDiagnosis diagnose_controller(const core::ControllerCore& designed,
                                 const core::ProcessModel& model, const TruePlant& plant) {
  ArmDiagnosis out;
  out.kind = designed.name();
  Eigen::MatrixXd u, v;
  const std::vector<DirectionSite> sites = direction_sites(model, plant, &u, &v);
  const SampledFopdt& dyn = plant.dynamics;
  std::vector<std::optional<ModalLaw>> laws(sites.size());

  if (const auto* qpf = dynamic_cast<const qpf::QpfController*>(&designed)) {
    // K = (G^T G + beta I)^-1 G^T with the controller's own G_m, beta and alpha.
    const Eigen::MatrixXd& g = qpf->model_matrix();
    if (g.rows() != model.n) throw std::invalid_argument("diagnosis: the QPF has no model");
    Eigen::MatrixXd h = g.transpose() * g;
    h.diagonal().array() += qpf->settings().beta;
    const Eigen::MatrixXd k = h.llt().solve(g.transpose());
    for (std::size_t i = 0; i < sites.size(); ++i) {
      const int c = sites[i].column;
      const double kappa = v.col(c).dot(k * u.col(c));
      if (kappa != 0.0 && sites[i].model_gain != 0.0) laws[i] = qpf_law(qpf->alpha(), kappa);
    }
  } else if (const auto* svd = dynamic_cast<const svd::SvdController*>(&designed)) {
    const svd::SvdDesign& d = svd->design();
    for (std::size_t i = 0; i < sites.size(); ++i) {
      const svd::DirectionDesign& dir = d.directions.at(static_cast<std::size_t>(sites[i].column));
      if (dir.status != svd::DirectionStatus::controlled) continue;
      laws[i] = svd_law(dir.discrete.a_i, dir.discrete.pole, dir.discrete.b_f, dir.discrete.direct);
    }
  } else if (const auto* ls = dynamic_cast<const loopshaping::LoopShapingController*>(&designed)) {
    const loopshaping::LoopShapingDesign& d = ls->design();
    for (std::size_t i = 0; i < sites.size(); ++i) {
      const int c = sites[i].column;
      const double kp = d.kp_column(c), ki_ts = d.ki_ts_column(c);
      if (kp != 0.0 || ki_ts != 0.0) laws[i] = loopshaping_law(kp, ki_ts);
    }
  } else {
    out.note = "no linear law known for controller kind '" + out.kind + "': not diagnosed";
    return out;
  }
  for (std::size_t i = 0; i < sites.size(); ++i)
    out.directions.push_back(
        evaluate(static_cast<int>(i), sites[i], laws[i] ? &*laws[i] : nullptr, dyn));
  out.diagnosed = true;
  return out;
}

namespace {

ArmDiagnosis diagnose_arm_with(const config::Scenario& s, const config::ArmSpec& arm,
                               const core::ProcessModel& identified, const TruePlant& plant) {
  ArmDiagnosis out;
  out.arm = arm.name;
  out.controller = arm.controller;
  out.model = arm.model;
  try {
    const config::ControllerSpec& spec = s.controller(arm.controller);
    out.kind = spec.kind;
    const auto& registry = controllers::builtin_controllers();
    if (!registry.has(spec.kind)) {
      out.note = "external controller '" + arm.controller +
                 "': its law is not known in-process, not diagnosed";
      return out;
    }
    const core::ProcessModel model = arm.model == "true" ? config::true_model(s) : identified;
    auto core = config::build_controller(registry, s, arm.controller, arm.constraint_set);
    core->set_model(model);
    ArmDiagnosis d = diagnose_controller(*core, model, plant);
    d.arm = out.arm;
    d.controller = out.controller;
    d.kind = out.kind;
    d.model = out.model;
    return d;
  } catch (const std::exception& e) {
    out.diagnosed = false;
    out.directions.clear();
    out.note = std::string("not diagnosed: ") + e.what();
    return out;
  }
}

}  // namespace

std::vector<ArmDiagnosis> diagnose_arms(const config::Scenario& s,
                                        const core::ProcessModel& identified) {
  std::vector<ArmDiagnosis> out;
  std::optional<TruePlant> plant;
  std::string plant_error;
  try {
    plant = true_plant(s);
  } catch (const std::exception& e) {
    plant_error = e.what();
  }
  for (const auto& arm : s.run.arms) {
    if (!plant) {
      ArmDiagnosis d;
      d.arm = arm.name;
      d.controller = arm.controller;
      d.model = arm.model;
      d.note = "not diagnosed: " + plant_error;
      out.push_back(std::move(d));
      continue;
    }
    out.push_back(diagnose_arm_with(s, arm, identified, *plant));
  }
  return out;
}

}  // namespace cdlab::experiment
