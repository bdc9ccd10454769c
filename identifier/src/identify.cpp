#include "cdlab/identifier/identify.hpp"

#include <cmath>
#include <stdexcept>

#include "cdlab/core/text_format.hpp"

namespace cdlab::ident {
void IdentifierSettings::validate() const {
  if (structure != core::StructureKind::general && parameters < 1) {
    throw std::invalid_argument("identifier.parameters = " + std::to_string(parameters) +
                                " must be >= 1");
  }
  if (!(std::isfinite(prior_tau) && prior_tau > 0.0)) {
    throw std::invalid_argument("identifier.prior_tau = " + core::format_number(prior_tau) +
                                " must be > 0");
  }
  if (!(std::isfinite(prior_theta) && prior_theta >= 0.0)) {
    throw std::invalid_argument("identifier.prior_theta = " + core::format_number(prior_theta) +
                                " must be >= 0");
  }
  least_squares.validate();
  dynamics.validate();
}

const char* to_string(IdentifyStatus status) {
  switch (status) {
    case IdentifyStatus::ok:
      return "ok";
    case IdentifyStatus::fit_failed:
      return "fit_failed";
    case IdentifyStatus::dynamics_failed:
      return "dynamics_failed";
  }
  return "unknown";
}

IdentificationReport make_report(const GainEstimate& estimate,
                                 const std::optional<Eigen::VectorXd>& truth) {
  IdentificationReport rep;
  rep.estimate = estimate.gains;
  rep.radius = estimate.radius;
  rep.confident = estimate.confident;
  for (bool c : rep.confident) rep.unsure += c ? 0 : 1;
  if (truth) {
    if (truth->size() != estimate.gains.size()) {
      throw std::invalid_argument("make_report: " + std::to_string(truth->size()) +
                                  " true gains for " + std::to_string(estimate.gains.size()) +
                                  " estimates");
    }
    rep.truth = *truth;
    rep.misidentified = 0;
    rep.misidentified_unsure = 0;
    for (Eigen::Index i = 0; i < rep.truth.size(); ++i) {
      // A zero estimate has no sign; it counts as wrong unless the truth is zero too.
      const bool wrong = (rep.estimate(i) > 0.0) != (rep.truth(i) > 0.0) ||
                         (rep.estimate(i) < 0.0) != (rep.truth(i) < 0.0);
      if (wrong) {
        ++rep.misidentified;
        if (!rep.confident[static_cast<std::size_t>(i)]) ++rep.misidentified_unsure;
      }
    }
  }
  return rep;
}

IdentificationResult identify(const BumpData& data, int n, const IdentifierSettings& settings,
                              const std::optional<Eigen::VectorXd>& c_true, std::uint32_t version) {
  settings.validate();
  const auto structure = core::make_structure(
      settings.structure, n,
      settings.structure == core::StructureKind::general ? 0 : settings.parameters);

  IdentificationResult res;
  res.fit = fit_parameters(*structure, data, settings.least_squares);
  if (res.fit.status != FitStatus::ok) {
    res.status = IdentifyStatus::fit_failed;
    res.message =
        std::string("parameter fit ") + to_string(res.fit.status) + ": " + res.fit.message;
    return res;
  }
  const GainEstimate gains = estimate_gains(*structure, res.fit);
  std::optional<Eigen::VectorXd> truth;
  if (c_true) truth = true_gains(*structure, gains, *c_true);
  res.report = make_report(gains, truth);

  core::ProcessModel& m = res.model;
  m.structure = settings.structure;
  m.n = n;
  m.version = version;
  m.parameters = res.fit.c;
  m.parameter_covariance = res.fit.covariance;
  m.gains = gains.gains;
  m.gain_radius = gains.radius;
  m.confident = gains.confident;
  m.u = gains.u;
  m.v = gains.v;
  m.noise_variance = res.fit.noise_variance;
  m.tau = settings.prior_tau;
  m.theta = settings.prior_theta;

  if (settings.fit_dynamics) {
    res.dynamics = fit_dynamics(data.responses, *structure, res.fit.c, settings.dynamics);
    if (res.dynamics.status == DynamicsStatus::ok && res.dynamics.tau > 0.0 &&
        std::isfinite(res.dynamics.tau) && std::isfinite(res.dynamics.theta)) {
      m.tau = res.dynamics.tau;
      m.theta = res.dynamics.theta;
    } else {
      res.status = IdentifyStatus::dynamics_failed;
      res.message = std::string("dynamics fit ") + to_string(res.dynamics.status) + ": " +
                    res.dynamics.message + "; keeping prior tau = " + core::format_number(m.tau) +
                    ", theta = " + core::format_number(m.theta);
    }
  }
  m.validate();
  return res;
}

}  // namespace cdlab::ident
