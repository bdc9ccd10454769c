#pragma once
// IMC-PID for one SVD direction with FOPDT dynamics g(s) = e^{-theta s}/(tau s + 1)
// (paper Eq. 10, Morari and Zafiriou 1989):
//
//     Lambda_K(s) = Kc (1 + tau_D s + 1/(tau_I s)) / (tau_F s + 1),
//     Kc    = (2 tau + theta) / (2 (lambda + theta)) / Lambda_m(0),
//     tau_I = tau + theta/2,  tau_D = tau theta / (2 tau + theta),
//     tau_F = lambda theta / (2 (lambda + theta)).
//
// Discretisation: Tustin (bilinear, s = (2/Ts)(z-1)/(z+1)) of the partial-fraction form
//
//     Lambda_K(s) = A / s + B / (tau_F s + 1) + D,
//     A = Kc / tau_I,  D = Kc tau_D / tau_F,  B = -Kc (tau_D / tau_F - 1 + tau_F / tau_I).
//
// Why Tustin: it maps the integrator exactly to z = 1 (integral action, zero offset, kept
// exactly), maps the stable filter pole to a stable pole for any Ts, and matches the
// frequency response near crossover (about 1/(lambda + theta) rad per time unit) where the
// mu design counts; its frequency warping only shows near the Nyquist frequency pi/Ts. Tustin
// is linear, so the sum of the three discretised parts is the Tustin biquad of Lambda_K (a
// second-order section with poles z = 1 and z = p); the parallel form keeps the integral
// state explicit for bumpless start and anti-windup. With e_k the modal error at t_k:
//
//     x_I,k = x_I,k-1 + a_I (e_k + e_k-1),          a_I = A Ts / 2
//     x_F,k = p x_F,k-1 + b_F (e_k + e_k-1),        p = (2 tau_F - Ts)/(2 tau_F + Ts),
//                                                    b_F = B Ts / (2 tau_F + Ts)
//     m_k   = x_I,k + x_F,k + D e_k.
//
// When theta = 0, tau_D = tau_F = 0 and the law is the PI Kc (1 + 1/(tau_I s)) (B = 0,
// D = Kc).

#include <complex>

namespace cdlab::svd {

struct ImcPidTuning {
  double lambda = 0.0;  ///< IMC filter time constant (time units)
  double kc = 0.0;      ///< overall gain incl. 1/Lambda_m(0) (actuator units per output unit)
  double tau_i = 0.0;   ///< integral time
  double tau_d = 0.0;   ///< derivative time
  double tau_f = 0.0;   ///< filter time constant
};

/// Eq. 10. model_gain != 0, tau > 0, theta >= 0, lambda > 0 (throws std::invalid_argument).
ImcPidTuning imc_pid_tuning(double model_gain, double tau, double theta, double lambda);

/// Lambda_K(j omega) of the continuous law.
std::complex<double> imc_pid_response(const ImcPidTuning& t, double omega);

struct DiscretePid {
  double a_i = 0.0;     ///< integrator increment per (e_k + e_k-1)
  double pole = 0.0;    ///< p, filter pole in z
  double b_f = 0.0;     ///< filter input gain per (e_k + e_k-1)
  double direct = 0.0;  ///< D, direct feedthrough
};

/// Tustin discretisation for sample time ts > 0 (above).
DiscretePid discretise_tustin(const ImcPidTuning& t, double ts);

/// Frequency response of the discrete law at z = e^{j omega ts} (for checks).
std::complex<double> discrete_pid_response(const DiscretePid& d, double omega, double ts);

}  // namespace cdlab::svd
