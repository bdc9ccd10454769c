#include "cdlab/identifier/dynamics_fit.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "cdlab/core/text_format.hpp"

namespace cdlab::ident {
namespace {

// One input step seen at a point: amplitude (K change) and time relative to the series' t_step.
struct Event {
  double k;
  double at;
};

// One selected measurement point of one test: its sampled response and every step (this
// test's and the earlier tests' ups and downs) that moves it.
struct Series {
  const StepResponse* response;
  int point;
  std::vector<Event> events;
};

// First time z(t) reaches `level` (linear interpolation between samples); NaN if never.
double crossing(const Eigen::VectorXd& t, const Eigen::VectorXd& z, double level) {
  for (Eigen::Index j = 1; j < z.size(); ++j) {
    if (z(j) >= level && z(j - 1) < level) {
      return t(j - 1) + (level - z(j - 1)) / (z(j) - z(j - 1)) * (t(j) - t(j - 1));
    }
  }
  return std::nan("");
}

struct Accumulated {
  double cost = 0.0;
  Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
  Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
};

// r = y - g K h(t; tau, theta), h = 1 - exp(-(t - theta)/tau) for t > theta, else 0.
Accumulated accumulate(const std::vector<Series>& series, const Eigen::Vector3d& p, bool jacobian) {
  Accumulated acc;
  const double g = p(0), tau = p(1), theta = p(2);
  for (const Series& s : series) {
    const Eigen::VectorXd& t = s.response->time;
    for (Eigen::Index j = 0; j < t.size(); ++j) {
      const double y = s.response->y(j, s.point);
      double model = 0.0;                           // sum_e K_e h(t - at_e)
      Eigen::Vector3d d = Eigen::Vector3d::Zero();  // dr/dp
      for (const Event& ev : s.events) {
        const double dt = t(j) - ev.at - theta;
        if (dt <= 0.0) continue;
        const double e = std::exp(-dt / tau);
        model += ev.k * (1.0 - e);
        d(1) += g * ev.k * e * dt / (tau * tau);
        d(2) += g * ev.k * e / tau;
      }
      d(0) = -model;
      const double r = y - g * model;
      acc.cost += r * r;
      if (jacobian) {
        acc.jtj.noalias() += d * d.transpose();
        acc.jtr.noalias() += d * r;
      }
    }
  }
  return acc;
}

}  // namespace

void DynamicsFitSettings::validate() const {
  if (!(point_fraction > 0.0 && point_fraction <= 1.0)) {
    throw std::invalid_argument("dynamics.point_fraction = " + core::format_number(point_fraction) +
                                " must be in (0, 1]");
  }
  if (max_iterations < 1) {
    throw std::invalid_argument("dynamics.max_iterations = " + std::to_string(max_iterations) +
                                " must be >= 1");
  }
  if (!(tolerance > 0.0)) {
    throw std::invalid_argument("dynamics.tolerance = " + core::format_number(tolerance) +
                                " must be > 0");
  }
  if (!(min_tau > 0.0)) {
    throw std::invalid_argument("dynamics.min_tau = " + core::format_number(min_tau) +
                                " must be > 0");
  }
}

const char* to_string(DynamicsStatus status) {
  switch (status) {
    case DynamicsStatus::ok:
      return "ok";
    case DynamicsStatus::no_response:
      return "no_response";
    case DynamicsStatus::not_converged:
      return "not_converged";
  }
  return "unknown";
}

DynamicsFit fit_dynamics(const std::vector<StepResponse>& responses,
                         const std::vector<Eigen::VectorXd>& steady_state,
                         const DynamicsFitSettings& settings) {
  settings.validate();
  if (responses.size() != steady_state.size()) {
    throw std::invalid_argument("fit_dynamics: " + std::to_string(responses.size()) +
                                " responses but " + std::to_string(steady_state.size()) +
                                " steady states");
  }
  DynamicsFit fit;
  if (responses.empty()) {
    fit.status = DynamicsStatus::no_response;
    fit.message = "no step responses recorded";
    return fit;
  }
  const Eigen::VectorXd& grid = responses.front().time;
  double kmax = 0.0;
  for (std::size_t s = 0; s < responses.size(); ++s) {
    if (responses[s].time.size() != grid.size() || !responses[s].time.isApprox(grid) ||
        responses[s].y.rows() != grid.size() || responses[s].y.cols() != steady_state[s].size()) {
      throw std::invalid_argument("fit_dynamics: response " + std::to_string(s) +
                                  " does not share the first response's time grid and size");
    }
    kmax = std::max(kmax, steady_state[s].cwiseAbs().maxCoeff());
  }
  if (!(kmax > 0.0)) {
    fit.status = DynamicsStatus::no_response;
    fit.message = "the predicted steady-state responses are all zero";
    return fit;
  }

  std::vector<Series> series;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(grid.size());
  double kk = 0.0;
  for (std::size_t s = 0; s < responses.size(); ++s) {
    for (int i = 0; i < steady_state[s].size(); ++i) {
      const double k = steady_state[s](i);
      if (std::abs(k) < settings.point_fraction * kmax) continue;
      Series se{&responses[s], i, {{k, 0.0}}};
      for (std::size_t q = 0; q < responses.size(); ++q) {
        const StepResponse& prev = responses[q];
        const double kq = steady_state[q](i);
        if (q == s || kq == 0.0 || !(prev.t_step < responses[s].t_step)) continue;
        se.events.push_back({kq, prev.t_step - responses[s].t_step});
        if (std::isfinite(prev.t_return)) {
          se.events.push_back({-kq, prev.t_return - responses[s].t_step});
        }
      }
      series.push_back(std::move(se));
      z.noalias() += k * responses[s].y.col(i);
      kk += k * k;
    }
  }
  z /= kk;  // least-squares normalised mean response, ~h(t)
  fit.points = static_cast<int>(series.size() * static_cast<std::size_t>(grid.size()));

  // Smith's two-point method: h(theta + tau/3) = 0.283, h(theta + tau) = 0.632.
  const double t28 = crossing(grid, z, 0.283);
  const double t63 = crossing(grid, z, 0.632);
  const double dt = grid.size() > 1 ? grid(1) - grid(0) : 1.0;
  if (std::isfinite(t28) && std::isfinite(t63) && t63 > t28) {
    fit.tau0 = 1.5 * (t63 - t28);
    fit.theta0 = std::max(0.0, t63 - fit.tau0);
  } else {
    fit.tau0 = std::max(dt, 0.2 * grid(grid.size() - 1));
    fit.theta0 = 0.0;
  }

  Eigen::Vector3d p(1.0, std::max(fit.tau0, settings.min_tau), fit.theta0);
  Accumulated acc = accumulate(series, p, true);
  double mu = 1e-3;
  bool converged = false;
  int it = 0;
  for (; it < settings.max_iterations && !converged; ++it) {
    bool accepted = false;
    for (int tries = 0; tries < 30 && !accepted; ++tries) {
      Eigen::Matrix3d a = acc.jtj;
      a.diagonal() += mu * acc.jtj.diagonal().cwiseMax(1e-12);
      const Eigen::Vector3d step = -a.ldlt().solve(acc.jtr);
      Eigen::Vector3d trial = p + step;
      trial(1) = std::max(trial(1), settings.min_tau);
      trial(2) = std::max(trial(2), 0.0);
      const Accumulated next = accumulate(series, trial, true);
      if (next.cost <= acc.cost) {
        const double rel =
            (trial - p).cwiseAbs().cwiseQuotient(p.cwiseAbs().cwiseMax(1e-3)).maxCoeff();
        p = trial;
        const double drop = acc.cost - next.cost;
        acc = next;
        mu = std::max(mu / 3.0, 1e-12);
        accepted = true;
        if (rel < settings.tolerance || drop <= 1e-15 * std::max(acc.cost, 1e-300))
          converged = true;
      } else {
        mu *= 4.0;
      }
    }
    if (!accepted) converged = true;  // no descent left at machine precision: a minimum
  }
  fit.gain_factor = p(0);
  fit.tau = p(1);
  fit.theta = p(2);
  fit.iterations = it;
  fit.rms_residual = std::sqrt(acc.cost / std::max(fit.points, 1));
  if (fit.points > 3) {
    const double s2 = acc.cost / (fit.points - 3);
    const Eigen::Matrix3d cov = s2 * acc.jtj.ldlt().solve(Eigen::Matrix3d::Identity());
    fit.tau_sd = std::sqrt(std::max(cov(1, 1), 0.0));
    fit.theta_sd = std::sqrt(std::max(cov(2, 2), 0.0));
  }
  if (!converged) {
    fit.status = DynamicsStatus::not_converged;
    fit.message = "Levenberg-Marquardt did not converge in " +
                  std::to_string(settings.max_iterations) + " iterations";
  }
  return fit;
}

DynamicsFit fit_dynamics(const std::vector<StepResponse>& responses,
                         const core::Structure& structure, const Eigen::VectorXd& c,
                         const DynamicsFitSettings& settings) {
  const Eigen::MatrixXd g = structure.matrix(c);
  std::vector<Eigen::VectorXd> k;
  k.reserve(responses.size());
  for (const auto& r : responses) k.push_back(g * r.u);
  return fit_dynamics(responses, k, settings);
}

}  // namespace cdlab::ident
