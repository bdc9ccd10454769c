#pragma once
// Models, plants and an exact closed-loop simulator shared by the controller unit tests
// (tests/svd, tests/loopshaping, tests/qpf; header only, target cdlab_test_support).
//
// Plant (paper Eq. 12 for the 5x5 case), simulated exactly for tau = 1, Ts = 0.1 and a delay
// theta = 1 of D = 10 whole samples:
//     x_{k+1} = a x_k + (1 - a) G u_{k-D},  a = e^{-Ts/tau},   y_k = x_k + d_k,
// in lockstep with the controller: y_k -> step(y_k, u_{k-1} as applied, limited) -> u_k,
// clipped to [-limit, limit] (the min-max rows of a constraint set; bending not modelled).

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <deque>

#include "cdlab/core/controller.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/structure.hpp"

namespace cdlab::test {

/// The paper's true 5x5 plant, c = (1, 0.9, 0.7): gains 4.2, 0.4236, -0.0236.
inline Eigen::Vector3d paper_c() { return {1.0, 0.9, 0.7}; }
inline Eigen::MatrixXd paper_plant() { return core::CirculantStructure(5, 3).matrix(paper_c()); }

/// scenarios/blown-film-45.toml: n = 45, c_j = exp(-(j-1)^2 / 8), j = 1..7 (docs/DESIGN.md §7).
inline Eigen::VectorXd blown_film_c() {
  Eigen::VectorXd c(7);
  for (int j = 0; j < 7; ++j) c(j) = std::exp(-(j * j) / 8.0);
  return c;
}

/// A circulant model from parameters c (tau = theta = 1) with one radius for every distinct
/// gain; a gain is confident when |gain| > radius.
inline core::ProcessModel circulant_model(int n, const Eigen::VectorXd& c, double radius) {
  core::ProcessModel m;
  m.structure = core::StructureKind::circulant;
  m.n = n;
  m.parameters = c;
  m.parameter_covariance = Eigen::MatrixXd::Identity(c.size(), c.size()) * 1e-4;
  m.gains = core::circulant_gain_map(n, static_cast<int>(c.size())) * c;
  m.gain_radius = Eigen::VectorXd::Constant(m.gains.size(), radius);
  m.confident.resize(static_cast<std::size_t>(m.gains.size()));
  for (Eigen::Index k = 0; k < m.gains.size(); ++k)
    m.confident[static_cast<std::size_t>(k)] = std::abs(m.gains(k)) > radius;
  m.tau = 1.0;
  m.theta = 1.0;
  return m;
}

/// The paper's Table 1 model (c = 1.0900, 0.9013, 0.6878) with the Figure 6 interval radii:
/// the third gain, +0.0568, has the wrong sign (true -0.0236) and is not confident.
inline core::ProcessModel table1_model() {
  core::ProcessModel m = circulant_model(5, Eigen::Vector3d(1.0900, 0.9013, 0.6878), 0.0);
  m.parameter_covariance = Eigen::Matrix3d::Identity() * 1e-3;
  m.gain_radius = Eigen::Vector3d(0.3920, 0.2772, 0.2772);
  m.confident = {true, true, false};
  return m;
}

/// The same circulant model handed over as a general structure with U = V = R: one gain,
/// radius and confidence per direction (columns of R), n^2 zero parameters.
inline core::ProcessModel as_general(const core::ProcessModel& circulant) {
  core::ProcessModel g = circulant;
  g.structure = core::StructureKind::general;
  g.parameters = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(circulant.n) * circulant.n);
  g.parameter_covariance.resize(0, 0);
  g.gains = circulant.direction_gains();
  g.gain_radius = circulant.direction_radius();
  g.confident = circulant.direction_confident();
  g.u = core::real_fourier_matrix(circulant.n);
  g.v = g.u;
  return g;
}

struct Trace {
  Eigen::MatrixXd y;       // n x steps, measured (noise-free)
  Eigen::MatrixXd u;       // n x steps, applied
  Eigen::MatrixXd u_cmd;   // n x steps, commanded
  int first_limited = -1;  // first sample with a clipped actuator
};

/// Closed loop from rest under u0 with the disturbance d_k = disturbance(k) (any callable
/// int -> VectorXd); after_step(k) is called after sample k's step() (to record controller
/// state).
template <class Disturbance, class AfterStep>
Trace simulate_with(core::ControllerCore& c, const Eigen::MatrixXd& g, Disturbance disturbance,
                    const Eigen::VectorXd& u0, int steps, double limit, AfterStep after_step) {
  const double tau = 1.0, ts = 0.1;
  const int delay = 10;
  const int n = static_cast<int>(g.rows());
  const double a = std::exp(-ts / tau);
  Trace t;
  t.y.resize(n, steps);
  t.u.resize(n, steps);
  t.u_cmd.resize(n, steps);
  std::deque<Eigen::VectorXd> pipe(static_cast<std::size_t>(delay), u0);  // u_{k-D} .. u_{k-1}
  Eigen::VectorXd x = g * u0;                                             // at rest under u0
  Eigen::VectorXd u_applied = u0, u_cmd(n), y(n);
  Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(n, false);
  c.start(u0);
  for (int k = 0; k < steps; ++k) {
    y = x + disturbance(k);
    c.step(y, u_applied, limited, u_cmd);
    after_step(k);
    for (int i = 0; i < n; ++i) {
      u_applied(i) = std::clamp(u_cmd(i), -limit, limit);
      limited(i) = u_applied(i) != u_cmd(i);
    }
    if (t.first_limited < 0 && limited.any()) t.first_limited = k;
    t.y.col(k) = y;
    t.u.col(k) = u_applied;
    t.u_cmd.col(k) = u_cmd;
    pipe.push_back(u_applied);
    x = a * x + (1.0 - a) * g * pipe.front();
    pipe.pop_front();
  }
  return t;
}

template <class Disturbance>
Trace simulate_with(core::ControllerCore& c, const Eigen::MatrixXd& g, Disturbance disturbance,
                    const Eigen::VectorXd& u0, int steps, double limit = 1e300) {
  return simulate_with(c, g, disturbance, u0, steps, limit, [](int) {});
}

/// Closed loop with a constant disturbance d.
inline Trace simulate(core::ControllerCore& c, const Eigen::MatrixXd& g, const Eigen::VectorXd& d,
                      const Eigen::VectorXd& u0, int steps, double limit = 1e300) {
  return simulate_with(
      c, g, [&d](int) -> const Eigen::VectorXd& { return d; }, u0, steps, limit);
}

/// sigma(y) = sqrt(mean_i y_i^2) (experiment/metrics.hpp).
inline double sigma(const Eigen::VectorXd& y) { return std::sqrt(y.squaredNorm() / y.size()); }

/// RMS over samples [from, to) and all points (sigma_final uses the last settle window).
inline double window_sigma(const Eigen::MatrixXd& y, int from, int to) {
  return std::sqrt(y.middleCols(from, to - from).squaredNorm() /
                   static_cast<double>(y.rows() * (to - from)));
}

}  // namespace cdlab::test
