#include "cdlab/identifier/least_squares.hpp"

#include <cmath>
#include <stdexcept>

#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/statistics.hpp"
#include "cdlab/core/text_format.hpp"

namespace cdlab::ident {
void LeastSquaresSettings::validate() const {
  if (!estimate_variance && !(std::isfinite(noise_variance) && noise_variance > 0.0)) {
    throw std::invalid_argument(
        "least_squares.noise_variance = " + core::format_number(noise_variance) +
        " must be > 0 (or set estimate_variance)");
  }
  if (!(confidence > 0.0 && confidence < 1.0)) {
    throw std::invalid_argument("least_squares.confidence = " + core::format_number(confidence) +
                                " must be in (0, 1)");
  }
  if (!(std::isfinite(rank_tolerance) && rank_tolerance > 0.0 && rank_tolerance < 1.0)) {
    throw std::invalid_argument("least_squares.rank_tolerance = " +
                                core::format_number(rank_tolerance) + " must be in (0, 1)");
  }
}

const char* to_string(FitStatus status) {
  switch (status) {
    case FitStatus::ok:
      return "ok";
    case FitStatus::rank_deficient:
      return "rank_deficient";
    case FitStatus::too_few_observations:
      return "too_few_observations";
  }
  return "unknown";
}

ParameterFit fit_parameters(const core::Structure& structure,
                            const std::vector<Eigen::VectorXd>& inputs,
                            const std::vector<Eigen::VectorXd>& outputs,
                            const LeastSquaresSettings& settings) {
  settings.validate();
  const int n = structure.size();
  const int m = structure.parameter_count();
  if (inputs.size() != outputs.size()) {
    throw std::invalid_argument("fit_parameters: " + std::to_string(inputs.size()) +
                                " inputs but " + std::to_string(outputs.size()) + " outputs");
  }
  const int scans = static_cast<int>(inputs.size());
  ParameterFit fit;
  fit.observations = n * scans;
  fit.dof = fit.observations - m;
  if (fit.observations < m || (settings.estimate_variance && fit.dof < 1)) {
    fit.status = FitStatus::too_few_observations;
    fit.message = std::to_string(fit.observations) + " observations for " + std::to_string(m) +
                  " parameters" + (settings.estimate_variance ? " (variance estimated)" : "");
    return fit;
  }
  Eigen::MatrixXd phi(fit.observations, m);
  Eigen::VectorXd y(fit.observations);
  for (int s = 0; s < scans; ++s) {
    const auto idx = static_cast<std::size_t>(s);
    if (inputs[idx].size() != n || outputs[idx].size() != n) {
      throw std::invalid_argument("fit_parameters: scan " + std::to_string(s) +
                                  " has the wrong size (n = " + std::to_string(n) + ")");
    }
    phi.middleRows(s * n, n) = structure.regressor(inputs[idx]);
    y.segment(s * n, n) = outputs[idx];
  }

  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(phi);
  qr.setThreshold(settings.rank_tolerance);
  fit.rank = static_cast<int>(qr.rank());
  if (fit.rank < m) {
    fit.status = FitStatus::rank_deficient;
    fit.message = "the bump tests determine only " + std::to_string(fit.rank) + " of the " +
                  std::to_string(m) + " parameters of the " + core::to_string(structure.kind()) +
                  " structure; step more or other actuators";
    return fit;
  }
  fit.c = qr.solve(y);
  fit.rss = (phi * fit.c - y).squaredNorm();
  fit.noise_variance = settings.estimate_variance ? fit.rss / fit.dof : settings.noise_variance;

  // (Phi^T Phi)^-1 = P R^-1 R^-T P^T with Phi P = Q R.
  const Eigen::MatrixXd r = qr.matrixR().topLeftCorner(m, m).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd r_inv =
      r.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(m, m));
  const Eigen::MatrixXd inner = r_inv * r_inv.transpose();
  const auto& perm = qr.colsPermutation();
  fit.covariance = fit.noise_variance * (perm * inner * perm.transpose());

  const double p = 0.5 + 0.5 * settings.confidence;
  fit.quantile =
      settings.estimate_variance ? core::student_t_quantile(p, fit.dof) : core::normal_quantile(p);
  return fit;
}

ParameterFit fit_parameters(const core::Structure& structure, const BumpData& data,
                            const LeastSquaresSettings& settings) {
  std::vector<Eigen::VectorXd> u;
  std::vector<Eigen::VectorXd> y;
  u.reserve(data.scans.size());
  y.reserve(data.scans.size());
  for (const auto& scan : data.scans) {
    u.push_back(scan.u);
    y.push_back(scan.y);
  }
  return fit_parameters(structure, u, y, settings);
}

Eigen::MatrixXd direction_gain_jacobian(const core::Structure& structure, const Eigen::MatrixXd& u,
                                        const Eigen::MatrixXd& v) {
  const int m = structure.parameter_count();
  Eigen::MatrixXd j(u.cols(), m);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(m);
  for (int p = 0; p < m; ++p) {
    e.setZero();
    e(p) = 1.0;
    const Eigen::MatrixXd gp = structure.matrix(e);  // dG/dc_p (G is linear in c)
    for (int i = 0; i < u.cols(); ++i) j(i, p) = u.col(i).dot(gp * v.col(i));
  }
  return j;
}

GainEstimate estimate_gains(const core::Structure& structure, const ParameterFit& fit) {
  if (fit.status != FitStatus::ok) {
    throw std::invalid_argument(std::string("estimate_gains: the parameter fit failed (") +
                                to_string(fit.status) + "): " + fit.message);
  }
  GainEstimate est;
  Eigen::MatrixXd j;
  if (structure.kind() == core::StructureKind::circulant) {
    j = core::circulant_gain_map(structure.size(), structure.parameter_count());
    est.gains = j * fit.c;
  } else {
    core::PseudoSvd svd = core::pseudo_svd(structure.matrix(fit.c));
    est.gains = svd.gains;
    est.u = std::move(svd.u);
    est.v = std::move(svd.v);
    j = direction_gain_jacobian(structure, est.u, est.v);
  }
  est.covariance = j * fit.covariance * j.transpose();
  est.sd = est.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  est.radius = fit.quantile * est.sd;
  est.confident.resize(static_cast<std::size_t>(est.gains.size()));
  for (Eigen::Index i = 0; i < est.gains.size(); ++i) {
    est.confident[static_cast<std::size_t>(i)] = std::abs(est.gains(i)) > est.radius(i);
  }
  return est;
}

Eigen::VectorXd true_gains(const core::Structure& structure, const GainEstimate& estimate,
                           const Eigen::VectorXd& c_true) {
  if (c_true.size() != structure.parameter_count()) {
    throw std::invalid_argument("true_gains: c_true has " + std::to_string(c_true.size()) +
                                " entries, the structure " +
                                std::to_string(structure.parameter_count()));
  }
  if (structure.kind() == core::StructureKind::circulant) {
    return core::circulant_gain_map(structure.size(), structure.parameter_count()) * c_true;
  }
  const Eigen::MatrixXd g = structure.matrix(c_true);
  Eigen::VectorXd out(estimate.u.cols());
  for (Eigen::Index i = 0; i < estimate.u.cols(); ++i) {
    out(i) = estimate.u.col(i).dot(g * estimate.v.col(i));
  }
  return out;
}

}  // namespace cdlab::ident
