#pragma once
// Robust stability of one SVD direction (paper Eqs. 8, 9, 18).
//
// Interconnection (scalar signals of direction i, s = j omega):
//   controller   u_c = Lambda_K(s) (r - y); for stability r = 0.
//   actuators    u_a = (1 + W_I(s) delta_I) u_c        (multiplicative input uncertainty)
//                -> z_I = W_I u_c,  w_I = delta_I z_I,  u_a = u_c + w_I
//   gain         y = g(s) (Lambda_m(0) + W_Lambda delta_Lambda) u_a,  g = e^{-theta s}/(tau s+1)
//                -> z_Lambda = W_Lambda u_a,  w_Lambda = delta_Lambda z_Lambda,
//                   y = Lambda_m(s) u_a + h(s) w_Lambda,  Lambda_m(s) = g(s) Lambda_m(0),
//                   h = g   (GainPathDynamics::process_dynamics, docs/DESIGN.md §5)
//                   h = 1   (GainPathDynamics::static_gain, Eq. 18 read literally).
// In Eq. 18 the controller is the lower block with input v = y and output u = -u_c (the sign
// of negative feedback sits in N's third column); with inputs [w_I, w_Lambda, u] and outputs
// [z_I, z_Lambda, v]:
//
//     N^i = [ 0          0          -W_I         ]
//           [ W_Lambda   0          -W_Lambda    ]
//           [ Lambda_m   h          -Lambda_m    ]
//
// Closing u = K v with K = Lambda_K, L = Lambda_m K, S = 1/(1 + L), T = L S:
//     v = S (Lambda_m w_I + h w_Lambda),  u = K v = T w_I + h K S w_Lambda,
//     z_I = -W_I u,  z_Lambda = W_Lambda (w_I - u) = W_Lambda (S w_I - h K S w_Lambda), so
//
//     M = F_l(N^i, K) = [ -W_I T          -W_I h K S      ]
//                       [  W_Lambda S     -W_Lambda h K S ].
//
// mu(M) (mu.hpp) depends on |M11|, |M22|, |M12 M21| and det M only; K S = T / Lambda_m(0)
// up to g, so mu depends on the relative radius W_Lambda/|Lambda_m(0)| and not on the scale
// of the gain. At omega -> 0 (T -> 1, S -> 0) mu -> max(|W_I(0)|, W_Lambda/|Lambda_m(0)|):
// no lambda makes a direction robust whose relative radius is >= 1 (not confident).

#include <Eigen/Dense>
#include <complex>

#include "cdlab/svd/imc_pid.hpp"
#include "cdlab/svd/settings.hpp"

namespace cdlab::svd {

struct SisoProblem {
  double model_gain = 0.0;   ///< Lambda_m,ii(0), signed, != 0
  double gain_radius = 0.0;  ///< W_Lambda,ii (95% CI radius), >= 0
  double tau = 1.0;
  double theta = 1.0;
};

/// W_I(j omega).
std::complex<double> input_weight_response(const InputWeight& w, double omega);

/// M(j omega) = F_l(N^i, Lambda_K) as derived above.
Eigen::Matrix2cd closed_loop_m(const SisoProblem& p, const ImcPidTuning& k, const InputWeight& w,
                               GainPathDynamics path, double omega);

/// mu(M(j omega)).
double mu_at(const SisoProblem& p, const ImcPidTuning& k, const SvdSettings& s, double omega);

struct MuPeak {
  double mu = 0.0;     ///< sup over the grid, refined
  double omega = 0.0;  ///< where (rad per time unit)
};

/// sup_w mu: log-spaced grid (settings omega_min..omega_max, points_per_decade) and a
/// golden-section refinement in log omega between the neighbours of the grid maximum.
/// points_per_decade_override > 0 replaces the setting (for grid-refinement checks).
MuPeak peak_mu(const SisoProblem& p, const ImcPidTuning& k, const SvdSettings& s,
               int points_per_decade_override = 0);

}  // namespace cdlab::svd
