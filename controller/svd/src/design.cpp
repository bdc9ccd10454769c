#include "cdlab/svd/design.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/svd/robustness.hpp"

namespace cdlab::svd {

std::string to_string(DirectionStatus s) {
  switch (s) {
    case DirectionStatus::not_confident:
      return "not_confident";
    case DirectionStatus::controlled:
      return "controlled";
    case DirectionStatus::not_robust:
      return "not_robust";
  }
  return "unknown";
}

std::string to_string(DesignStatus s) {
  switch (s) {
    case DesignStatus::ok:
      return "ok";
    case DesignStatus::some_not_robust:
      return "some_not_robust";
    case DesignStatus::nothing_controlled:
      return "nothing_controlled";
  }
  return "unknown";
}

LambdaSearch find_lambda(double model_gain, double radius, double tau, double theta,
                         const SvdSettings& settings) {
  const SisoProblem problem{model_gain, radius, tau, theta};
  const double limit = settings.mu_target - settings.mu_margin;
  LambdaSearch out;
  auto evaluate = [&](double lambda) {
    ++out.evaluations;
    return peak_mu(problem, imc_pid_tuning(model_gain, tau, theta, lambda), settings);
  };
  const double lambda_lo = std::max(settings.lambda_min_factor * theta, settings.lambda_floor);
  const double lambda_cap = settings.lambda_max_factor * (tau + theta);
  MuPeak peak = evaluate(lambda_lo);
  if (peak.mu <= limit) {
    out = {true, lambda_lo, peak.mu, peak.omega, out.evaluations};
    return out;
  }
  // Expand until robust (or give up), then bisect [failing, passing].
  double fail = lambda_lo;
  double pass = lambda_lo;
  MuPeak pass_peak{};
  bool found = false;
  while (pass < lambda_cap) {
    pass = std::min(2.0 * pass, lambda_cap);
    pass_peak = evaluate(pass);
    if (pass_peak.mu <= limit) {
      found = true;
      break;
    }
    fail = pass;
  }
  if (!found) {
    out.robust = false;
    out.lambda = pass;
    out.mu = pass_peak.mu;
    out.omega = pass_peak.omega;
    return out;
  }
  while (pass - fail > settings.lambda_rel_tol * pass) {
    const double mid = 0.5 * (pass + fail);
    const MuPeak p = evaluate(mid);
    if (p.mu <= limit) {
      pass = mid;
      pass_peak = p;
    } else {
      fail = mid;
    }
  }
  out.robust = true;
  out.lambda = pass;
  out.mu = pass_peak.mu;
  out.omega = pass_peak.omega;
  return out;
}

SvdDesign design_svd(const core::ProcessModel& model, const SvdSettings& settings) {
  settings.validate();
  model.validate();
  const int n = model.n;
  if (settings.setpoint.size() != 0 && settings.setpoint.size() != n) {
    std::ostringstream os;
    os << "SvdSettings.setpoint has " << settings.setpoint.size() << " entries, model n = " << n;
    throw std::invalid_argument(os.str());
  }
  const bool circulant = model.structure == core::StructureKind::circulant;
  if (!circulant &&
      (model.u.rows() != n || model.u.cols() != n || model.v.rows() != n || model.v.cols() != n)) {
    std::ostringstream os;
    os << "design_svd: non-circulant model needs n x n u and v (n = " << n << "), got u "
       << model.u.rows() << " x " << model.u.cols() << ", v " << model.v.rows() << " x "
       << model.v.cols();
    throw std::invalid_argument(os.str());
  }

  SvdDesign d;
  d.structure = model.structure;
  d.n = n;
  d.model_version = model.version;
  d.tau = model.tau;
  d.theta = model.theta;
  d.sample_time = settings.sample_time;
  const Eigen::VectorXd gains = model.direction_gains();
  const Eigen::VectorXd radius = model.direction_radius();
  const std::vector<bool> confident = model.direction_confident();
  d.directions.resize(static_cast<std::size_t>(n));
  d.info.lambda_min = std::max(settings.lambda_min_factor * model.theta, settings.lambda_floor);

  for (int col = 0; col < n; ++col) {
    DirectionDesign& dir = d.directions[static_cast<std::size_t>(col)];
    dir.column = col;
    dir.frequency = circulant ? core::frequency_of_column(n, col) : -1;
    dir.gain = gains(col);
    dir.radius = radius(col);
    // The second column of a circulant pair shares the first one's design.
    if (circulant && col >= 2 && dir.frequency == core::frequency_of_column(n, col - 1)) {
      const DirectionDesign& twin = d.directions[static_cast<std::size_t>(col - 1)];
      DirectionDesign copy = twin;
      copy.column = col;
      copy.mu_evaluations = 0;
      dir = copy;
    } else if (!confident[static_cast<std::size_t>(col)] || dir.gain == 0.0) {
      dir.status = DirectionStatus::not_confident;
    } else {
      const LambdaSearch s = find_lambda(dir.gain, dir.radius, model.tau, model.theta, settings);
      dir.mu_evaluations = s.evaluations;
      if (s.robust) {
        dir.status = DirectionStatus::controlled;
        dir.tuning = imc_pid_tuning(dir.gain, model.tau, model.theta, s.lambda);
        dir.discrete = discretise_tustin(dir.tuning, settings.sample_time);
        dir.mu_peak = s.mu;
        dir.omega_peak = s.omega;
      } else {
        dir.status = DirectionStatus::not_robust;
        dir.mu_peak = s.mu;
        dir.omega_peak = s.omega;
      }
    }
    switch (dir.status) {
      case DirectionStatus::controlled:
        ++d.info.controlled_directions;
        d.info.system_mu = std::max(d.info.system_mu, dir.mu_peak);
        d.info.lambda_max_chosen = std::max(d.info.lambda_max_chosen, dir.tuning.lambda);
        break;
      case DirectionStatus::not_confident:
        ++d.info.not_confident_directions;
        break;
      case DirectionStatus::not_robust:
        ++d.info.not_robust_directions;
        break;
    }
  }
  if (d.info.controlled_directions == 0)
    d.info.status = DesignStatus::nothing_controlled;
  else if (d.info.not_robust_directions > 0)
    d.info.status = DesignStatus::some_not_robust;
  else
    d.info.status = DesignStatus::ok;
  return d;
}

}  // namespace cdlab::svd
