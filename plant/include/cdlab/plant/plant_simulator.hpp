#pragma once
// The whole plant core the cdlab-plant node drives (docs/DESIGN.md §2, §3), in sample time:
//
//     tau dx/dt = -x + G u(t - theta),    y_k = x(t_k) + d + v_k,    t_k = k Ts
//
// u is zero-order held: the input applied at sample k (after limit enforcement) acts on
// [t_k, t_{k+1}) and reaches the process theta later. advance() integrates with CVODE from t_k
// to t_{k+1} segment by segment, cut at every breakpoint t_j + theta of the delayed input inside
// the interval, so the state is exact (to the CVODE tolerance) for any theta >= 0. Per segment,
// PlantIntegration::full_state (the default) has CVODE integrate the n lanes, restarting it at
// every breakpoint; modal has it integrate the scalar mode every lane shares
// (modal_propagator.hpp), exact for this plant (one tau) and some 100 times cheaper; the two
// agree to the integration tolerance. A scenario chooses with plant.integration.
//
// Initial condition after reset: x(0) = 0 and a zero input history (the plant at rest),
// applied input zero until the first apply().
//
// Disturbance d: an output profile applied as a step at t = 0; every sample has t_k >= 0, so
// every measurement contains it. set_disturbance() changes it from the current sample on.
//
// Noise: one core::Rng (std::mt19937_64) seeded from the reset seed. Draw order: on arrival at
// each sample k (k = 0 at reset, then at the end of each advance()), if noise is on, exactly one
// call core::gaussian_noise(rng, sigma, v) draws the n values v_k in sensor order 0..n-1; with
// noise off nothing is drawn (v_k = 0). measure() never draws, so it may be called any number
// of times. The same seed, disturbance, noise switch and command sequence therefore give a
// bit-identical y stream.
//
// Lifecycle: construct (validates, allocates) -> reset -> { measure, apply, advance }*. The
// per-sample calls apply() and advance() do not allocate.

#include <Eigen/Dense>
#include <cstdint>

#include "cdlab/core/constraints.hpp"
#include "cdlab/core/disturbance.hpp"
#include "cdlab/plant/actuator_limiter.hpp"
#include "cdlab/plant/cd_process.hpp"
#include "cdlab/plant/cvode_integrator.hpp"
#include "cdlab/plant/delay_line.hpp"
#include "cdlab/plant/modal_propagator.hpp"

namespace cdlab::plant {

/// What CVODE integrates over a segment of constant delayed input.
enum class PlantIntegration {
  modal,      ///< the scalar mode phi, applied to the n lanes in O(n) (modal_propagator.hpp)
  full_state  ///< the n-dimensional state x itself
};
const char* to_string(PlantIntegration integration);

struct PlantSettings {
  int n = 5;                 ///< actuators = measurement points
  Eigen::MatrixXd g;         ///< n x n interaction matrix G = P_t(0) (e.g. core::Structure::matrix)
  double tau = 1.0;          ///< time constant (time units)
  double theta = 1.0;        ///< transport delay (time units), >= 0, any value
  double ts = 0.1;           ///< sample time Ts (time units)
  double noise_sigma = 0.2;  ///< measurement noise standard deviation sigma_v (profile units)
  std::uint64_t seed = 1;    ///< default seed for reset()
  bool noise_on = true;      ///< default noise switch for reset()
  core::ConstraintSet constraints = core::ConstraintSet::cs1();
  CvodeSettings cvode;
  PlantIntegration integration = PlantIntegration::full_state;
  LimiterSettings limiter;

  /// Throws std::invalid_argument naming the field and the offending value.
  void validate() const;
};

class PlantSimulator {
 public:
  explicit PlantSimulator(PlantSettings settings);
  PlantSimulator(const PlantSimulator&) = delete;
  PlantSimulator& operator=(const PlantSimulator&) = delete;

  /// Back to k = 0 at rest with the settings' seed, zero disturbance, settings' noise switch.
  void reset();
  /// Back to k = 0 at rest; disturbance of length n (finite). Draws v_0 if noise is on.
  void reset(std::uint64_t seed, const Eigen::Ref<const Eigen::VectorXd>& disturbance,
             bool noise_on);

  /// Enforces the limits on a command for [t_k, t_{k+1}); on rejection the last applied input
  /// is kept. A later apply() in the same sample replaces an earlier one.
  const LimitResult& apply(const Eigen::Ref<const Eigen::VectorXd>& u_command);
  /// Integrates from t_k to t_{k+1} with the held input and moves to sample k + 1.
  void advance();

  /// y_k = x(t_k) + d + v_k.
  const Eigen::VectorXd& measure() const { return y_; }
  long sample() const { return k_; }
  double time() const { return static_cast<double>(k_) * settings_.ts; }
  const Eigen::VectorXd& state() const { return x_; }                    ///< x(t_k), noise free
  const Eigen::VectorXd& noise_free_output() const { return y_clean_; }  ///< x(t_k) + d
  const Eigen::VectorXd& noise() const { return v_; }                    ///< v_k
  const Eigen::VectorXd& applied_input() const { return applied_; }
  const Eigen::VectorXd& disturbance() const { return d_; }
  const LimitResult& last_limit_result() const { return limiter_.last_result(); }
  bool noise_on() const { return noise_on_; }

  /// New disturbance from the current sample on (y_k is recomputed with the same v_k).
  void set_disturbance(const Eigen::Ref<const Eigen::VectorXd>& disturbance);
  /// Replaces the active constraint set (allocates; call between runs, not per sample).
  void set_constraints(const core::ConstraintSet& constraints);

  const PlantSettings& settings() const { return settings_; }
  const CdProcess& process() const { return process_; }
  const DelayLine& delay_line() const { return delay_; }
  /// Counters of the integrator in use: the scalar mode's (modal) or the n-state one's.
  CvodeStats integrator_stats() const;
  const ModalPropagator& modal() const { return modal_; }

 private:
  void arrive();  // noise draw and output at the current sample
  void advance_full_state(double t0, double t1, double eps);

  PlantSettings settings_;
  CdProcess process_;
  CvodeIntegrator integrator_;  // refers to process_: declared after it
  ModalPropagator modal_;
  DelayLine delay_;
  ActuatorLimiter limiter_;
  core::Rng rng_;
  long k_ = 0;
  bool noise_on_ = true;
  bool need_restart_ = true;
  Eigen::VectorXd x_, d_, v_, y_, y_clean_, applied_;
};

}  // namespace cdlab::plant
