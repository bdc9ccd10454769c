#pragma once
// Design of the loop-shaping controller for one process model: the spatial filter h per
// mode, the temporal PI it scales, and the facts the design report shows. The rule, its
// equations and sources are in loopshaping_controller.hpp; this header names the pieces.
//
// A "mode" is one distinct spatial gain: for a circulant model the spatial frequency
// k = 0 .. n/2 (columns 2k-1 and 2k of R share it), otherwise one direction (column of U and
// V) each.

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "cdlab/core/process_model.hpp"
#include "cdlab/loopshaping/settings.hpp"

namespace cdlab::loopshaping {

enum class ModeStatus {
  controlled,        ///< 0 < h <= 1: PI behind the spatial filter
  not_confident,     ///< gain sign not known (confident == false or |gain| <= radius): h = 0
  small_gain,        ///< |gain| < min_relative_gain * max|gain|: h = 0
  beyond_bandwidth,  ///< nu >= spatial bandwidth: h = 0
};
std::string to_string(ModeStatus s);

struct ModeDesign {
  int first_column = 0;        ///< column of R (circulant) or of U, V
  int multiplicity = 1;        ///< columns sharing the mode (2 for a circulant pair)
  double frequency = 0.0;      ///< nu, cycles per actuator spacing
  double gain = 0.0;           ///< model gain Lambda_m(0), profile units per actuator unit
  double radius = 0.0;         ///< 95% interval radius of the gain
  bool confident = false;      ///< sign known: confident flag and |gain| > radius
  double relative_gain = 0.0;  ///< |gain| / max |gain|
  double spatial = 0.0;        ///< raised-cosine window S(nu), in [0, 1]
  double robust_cap = 0.0;     ///< GM_0 / (gain_margin (1 + radius / |gain|))
  double filter = 0.0;         ///< h = min(S, robust_cap) when controlled, else 0
  ModeStatus status = ModeStatus::not_confident;
  double kp = 0.0;             ///< h * tau / (gain (lambda_0 + theta)), actuator per profile unit
  double ki = 0.0;             ///< kp / tau_I, actuator per (profile unit * time unit)
  double time_constant = 0.0;  ///< closed loop, (lambda_0 + theta) / h - theta; 0 if left alone
  double gain_margin = 0.0;    ///< GM_0 / (h (1 + radius/|gain|)); 0 if left alone
};

struct LoopShapingDesign {
  core::StructureKind structure = core::StructureKind::circulant;
  int n = 0;
  std::uint32_t model_version = 0;
  double tau = 0.0;
  double theta = 0.0;
  double sample_time = 0.0;
  double lambda = 0.0;               ///< lambda_0, base closed-loop time constant
  double integral_time = 0.0;        ///< tau_I = tau
  double nominal_gain_margin = 0.0;  ///< GM_0: gain margin of the sampled loop at h = 1
  double spatial_bandwidth = 0.0;    ///< nu_b in force
  bool bandwidth_automatic = true;   ///< nu_b from bandwidth_gain_ratio
  /// The modes; their directions are the model's (core::ModalBasis applies them).
  std::vector<ModeDesign> modes;
  Eigen::VectorXd kp_column;     ///< kp of each column's mode (length n)
  Eigen::VectorXd ki_ts_column;  ///< ki * Ts of each column's mode (length n)
  int controlled_modes = 0;
  int controlled_directions = 0;  ///< columns moved (a circulant pair counts twice)
};

/// Designs for `model` with sample time ts > 0. Throws std::invalid_argument naming the
/// problem (model.validate(), sizes of gains or directions, ts).
LoopShapingDesign design_loop_shaping(const core::ProcessModel& model,
                                      const LoopShapingSettings& settings, double ts);

/// Raised-cosine spatial window: 1 for nu <= (1 - width) nu_b, 0 for nu >= nu_b,
/// (1 + cos(pi (nu - nu_p) / (nu_b - nu_p))) / 2 in between (nu_p = (1 - width) nu_b).
double spatial_window(double nu, double nu_b, double width);

/// GM_0: the gain margin of the sampled loop L_0(z) = C_0(z) P_0(z) of one mode at h = 1 and
/// true gain = model gain, with C_0 the velocity-form PI (kp g = tau / (lambda + theta),
/// tau_I = tau) and P_0 the exact zero-order-hold sample of e^{-theta s} / (tau s + 1)
/// (fractional delays included). Found as 1 / |L_0| at the phase crossovers of a frequency
/// grid on (0, pi/Ts], refined by bisection; the smallest value. +infinity if none.
double nominal_gain_margin(double tau, double theta, double lambda, double ts);

/// Spatial frequency of a direction that is not a column of R: the number of sign changes of
/// v around the circle (v_{n-1} -> v_0 included; entries below 1e-9 max|v| skipped), which is
/// even, over 2 n. Exactly k / n for both columns of R of frequency k; within 1 / (2 n) of
/// (m - 1) / (2 n) for the m-th eigenvector of a symmetric Toeplitz matrix (m - 1 interior
/// sign changes, plus one at the wrap when the end entries differ in sign).
double direction_frequency(const Eigen::Ref<const Eigen::VectorXd>& v);

}  // namespace cdlab::loopshaping
