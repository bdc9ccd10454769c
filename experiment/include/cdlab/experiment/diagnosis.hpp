#pragma once
// Per-direction closed-loop diagnosis: the paper's model-requirements theory, computed for the
// TRUE plant under the law a controller actually designed (docs/DESIGN.md §10.1). Pure library
// (Eigen and the controller cores; no DDS).
//
// Units: time in the scenario's time unit, gains in profile units per actuator unit, spectral
// radii and gain ratios dimensionless.
//
// ---- Directions
// A controller works in the directions of its model, G_m = U diag(Lambda_m) V^T (modal_basis.hpp).
// Direction i has model gain Lambda_m,i and true gain Lambda_t,i = u_i^T G_t v_i, with G_t the
// plant's own matrix (config::PlantSection::true_matrix()).
//  - Circulant plant and model: U = V = R (the real Fourier matrix, pseudo_svd.hpp) diagonalises
//    both, so the loop of each spatial frequency k is exactly decoupled from the others. One
//    entry per distinct gain (k = 0 .. n/2), `multiplicity` columns of R sharing it.
//  - Toeplitz and general: the pseudo-SVD directions of the model (model.u, model.v); the true
//    plant is in general not diagonal in them. The analysis keeps the diagonal of
//    M = U^T G_t V and reports the neglected part per direction as
//        coupling_i = max(||M_i,j!=i||_2, ||M_j!=i,i||_2) / |M_ii|         (0 for a circulant).
//
// ---- True dynamics of one direction (exact zero-order-hold sample, as the plant integrates it)
// tau dx/dt = -x + Lambda_t m(t - theta), m held on [t_k, t_k+1), theta = (D + f) Ts with
// D = floor(theta/Ts + 1e-9) and 0 <= f < 1 (f < 1e-9 counts as 0; the convention of the plant's
// delay line and of loopshaping::nominal_gain_margin):
//     x_k+1 = a x_k + Lambda_t (b0 m_k-D + b1 m_k-D-1),
//     a = e^{-Ts/tau},  b0 = 1 - a^{1-f},  b1 = a^{1-f} - a,      so  b0 + b1 = 1 - a.
// y_k = x_k + d: the constant output disturbance d does not change the homogeneous dynamics.
//
// ---- Linearised control laws per direction (ModalLaw: e_k = -(U^T y_k)_i the modal error,
// m_k = (V^T u_k)_i the modal input computed at t_k and held on [t_k, t_k+1), u_applied = the
// last command because no limit binds, so anti-windup and penalty terms are inactive):
//  - QPF (controller/qpf). With no active row the scan is the unconstrained least squares
//        u* - u_k-1 = -(G_m^T G_m + beta I)^-1 G_m^T y_k,     u_k = u_k-1 + alpha (u* - u_k-1),
//    so with K = (G_m^T G_m + beta I)^-1 G_m^T (taken from the controller's own model_matrix(),
//    alpha() and settings().beta) and kappa_i = v_i^T K u_i (= Lambda_m,i / (Lambda_m,i^2 + beta)
//    when G_m = U diag(Lambda_m) V^T):
//        m_k = m_k-1 + alpha kappa_i e_k                                  (a discrete integrator)
//    kappa_i = 0 (a zero model gain) means the direction is not controlled.
//  - SVD (controller/svd), a controlled direction: the Tustin IMC-PID of imc_pid.hpp,
//        x_I,k = x_I,k-1 + a_I (e_k + e_k-1),  x_F,k = p x_F,k-1 + b_F (e_k + e_k-1),
//        m_k = x_I,k + x_F,k + D e_k,
//    with the coefficients of the design in force (SvdController::design()). Directions the
//    design leaves alone (sign not known, or no robust lambda) hold their input: "not controlled".
//  - Loop shaping (controller/loopshaping), a controlled mode: the velocity-form PI
//        m_k = m_k-1 + kp (e_k - e_k-1) + ki Ts e_k
//    with kp and ki Ts of the mode's first column (LoopShapingController::design()); h = 0 modes
//    are "not controlled".
//  - External controllers and any other kind: no linear law is known in-process; not diagnosed.
//
// ---- Closed loop, spectral radius, times
// State z_k = [x_k, m_k-1 .. m_k-D-1, xi_k] (xi the law's states); the closed-loop matrix A_cl
// follows from the two equations above with e_k = -x_k. rho = max |eig(A_cl)|; stable iff
// rho < 1. For a direction that is not controlled the loop is open, m constant: rho = a
// (stable, decays with tau). Times of the dominant eigenvalue z* (largest modulus):
//     efold_time = Ts / |ln rho|   growth by e when unstable, decay by e when stable
//                                  (+infinity when rho = 1; 0 when rho = 0)
//     period     = 2 pi Ts / |arg z*|  when z* is not real positive (2 Ts for a negative real z*),
//                  else none.
//
// ---- Cause classes
// With the gain ratio r = Lambda_t / Lambda_m, the loop of direction i is the law's nominal loop
// L_1(z) = C(z) Lambda_m (b0 z + b1) / (z^{D+1} (z - a)) (true dynamics, model gain) times r.
// Its critical gain ratio r_c is the smallest r > 0 for which a closed-loop pole lies on the unit
// circle: 1 + r L_1(e^{jw}) = 0, so
//     r_c = min over w in (0, pi] with Im L_1(e^{jw}) = 0 and Re L_1(e^{jw}) < 0 of 1/|L_1(e^{jw})|
// (the gain margin of the nominal loop; found on a grid of max(4096, 64 (D + 2)) points with
// bisection; +infinity when there is no such w; 0 when the loop is unstable already as r -> 0+).
// Every integral law here is stable for 0 < r < r_c and unstable for r < 0 (paper Theorem 1).
//  - "not controlled"      the controller leaves the direction alone (SVD, loop shaping h = 0);
//  - "stable"              rho < 1;
//  - "wrong sign"          unstable and r <= 0 (model gain sign differs from the true one; a zero
//                          true gain has no sign to match);
//  - "too fast for delay"  unstable, r > 0 and r_c <= 1: the law is unstable on the true
//                          dynamics even with the model gain right (a move filter or tuning too
//                          fast for the true delay and lag);
//  - "over-inversion"      unstable, r > r_c > 1: the nominal loop is stable but the model gain is
//                          smaller than the true one by more than the gain margin,
//                          |Lambda_m| < |Lambda_t| / r_c, so the inverse is too large.

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/controller.hpp"
#include "cdlab/core/process_model.hpp"

namespace cdlab::experiment {

/// The exact ZOH sample of e^{-theta s}/(tau s + 1) (header): x_k+1 = a x_k + g (b0 m_k-D +
/// b1 m_k-D-1).
struct SampledFopdt {
  double a = 0.0;
  double b0 = 0.0;
  double b1 = 0.0;
  int delay = 0;  ///< D, whole samples
  double sample_time = 0.0;
};
/// Throws std::invalid_argument for tau <= 0, theta < 0, ts <= 0 (or not finite), or a delay
/// beyond kMaxDiagnosisDelay samples.
SampledFopdt sample_fopdt(double tau, double theta, double ts);

/// The closed-loop matrix has D + 2 + (law states) rows; beyond this delay (samples) the eigen
/// decomposition per direction gets too slow for a report, and the arm is not diagnosed.
constexpr int kMaxDiagnosisDelay = 1000;

/// A linear per-direction law from the modal error e_k to the modal input m_k:
///     m_k = c . xi_k + d e_k,     xi_k+1 = A xi_k + b e_k.
struct ModalLaw {
  Eigen::MatrixXd a;
  Eigen::VectorXd b;
  Eigen::VectorXd c;
  double d = 0.0;
};
/// QPF: m_k = m_k-1 + alpha kappa e_k.
ModalLaw qpf_law(double alpha, double kappa);
/// SVD Tustin IMC-PID with coefficients a_I, p, b_F, D (imc_pid.hpp). The filter state is
/// dropped when b_F = 0 (theta = 0: never excited, and its pole p = -1 would count).
ModalLaw svd_law(double a_i, double pole, double b_f, double direct);
/// Loop shaping: m_k = m_k-1 + kp (e_k - e_k-1) + ki_ts e_k.
ModalLaw loopshaping_law(double kp, double ki_ts);

/// Law C(z) at z = e^{jw}.
std::complex<double> law_response(const ModalLaw& law, double w);

/// The closed-loop matrix of `law` on the sampled plant with gain `true_gain` (header).
Eigen::MatrixXd closed_loop_matrix(const ModalLaw& law, const SampledFopdt& plant,
                                   double true_gain);

struct LoopPoles {
  double spectral_radius = 0.0;
  std::complex<double> dominant;  ///< an eigenvalue of largest modulus (imaginary part >= 0)
};
LoopPoles closed_loop_poles(const ModalLaw& law, const SampledFopdt& plant, double true_gain);

/// r_c of the header for a law designed for `model_gain` (!= 0). +infinity when no pole ever
/// reaches the unit circle for r > 0.
double critical_gain_ratio(const ModalLaw& law, const SampledFopdt& plant, double model_gain);

struct DirectionDiagnosis {
  int direction = 0;               ///< 1-based, in the order of the model's gains (report tables)
  int column = 0;                  ///< first column of U, V (of R for a circulant), 0-based
  int frequency = -1;              ///< circulant spatial frequency index k, -1 otherwise
  int multiplicity = 1;            ///< columns sharing the direction (2 for a circulant pair)
  double spatial_frequency = 0.0;  ///< cycles per actuator spacing (k/n; else sign changes)
  double true_gain = 0.0;
  double model_gain = 0.0;
  double model_radius = 0.0;  ///< 95% radius of the model gain
  double gain_ratio = 0.0;    ///< r = true / model (0 when the model gain is 0)
  double coupling = 0.0;      ///< neglected off-diagonal part (header); 0 for a circulant
  bool controlled = false;
  double critical_gain_ratio = 0.0;  ///< r_c (controlled only; +infinity possible)
  double spectral_radius = 0.0;
  bool stable = true;
  double efold_time = 0.0;  ///< Ts / |ln rho| (header)
  double period = 0.0;      ///< 0 when the dominant pole is real positive
  std::string cause;        ///< one of the cause classes of the header
};

struct ArmDiagnosis {
  std::string arm;
  std::string controller;  ///< instance active at t = 0 (the one diagnosed)
  std::string kind;
  std::string model;  ///< "identified" or "true"
  bool diagnosed = false;
  std::string note;  ///< why not diagnosed, or what to keep in mind (swaps); empty otherwise
  std::vector<DirectionDiagnosis> directions;
};

/// The true plant of a scenario as the diagnosis needs it.
struct TruePlant {
  core::StructureKind structure = core::StructureKind::circulant;
  Eigen::MatrixXd g;               ///< G_t
  Eigen::VectorXd distinct_gains;  ///< circulant: true gain by spatial frequency
  SampledFopdt dynamics;
};
TruePlant true_plant(const config::Scenario& s);

/// Diagnosis of a built-in controller core that has designed for `model` (set_model called;
/// its constraint set is irrelevant: the loop is linearised with no limit binding). Recognises
/// svd::SvdController, qpf::QpfController and loopshaping::LoopShapingController; any other
/// core gives diagnosed = false with a note. Throws std::invalid_argument when the model and
/// the plant disagree in n or structure.
ArmDiagnosis diagnose_controller(const core::ControllerCore& designed,
                                 const core::ProcessModel& model, const TruePlant& plant);

/// Every arm of the scenario, in order: builds each arm's controller (config::build_controller,
/// the nodes' glue), designs it for the arm's model (`identified`, or config::true_model(s)
/// when arm.model is "true") and diagnoses it. External controllers: diagnosed = false, with a
/// note. Never throws for a problem of the diagnosis itself: it becomes the note.
std::vector<ArmDiagnosis> diagnose_arms(const config::Scenario& s,
                                        const core::ProcessModel& identified);

}  // namespace cdlab::experiment
