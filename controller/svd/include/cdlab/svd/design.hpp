#pragma once
// SVD controller design (paper Eqs. 6, 9-11, 18; docs/DESIGN.md §5):
//
//     K(s) = V Lambda_K(s) U^T,
//
// Lambda_K,ii = 0 for directions whose gain sign is not known with confidence, else the
// IMC-PID of Eq. 10 with the smallest lambda_i >= max(lambda_min_factor theta, lambda_floor)
// for which sup_w mu_i(w) <= mu_target - mu_margin (robustness.hpp). Search: accept the lower
// bound if it passes; else double lambda until it passes, then bisect between the last
// failing and the first passing value to lambda_rel_tol and keep the passing end (so mu at
// the chosen lambda sits just below the target). By Eq. 9 the whole-system mu is
// max_i sup_w mu_i over the controlled directions.
//
// A circulant model is designed once per distinct gain (spatial frequency k) and the design
// is copied to both columns of R of a pair; a paired frequency counts as two controlled
// directions.

#include <cstdint>
#include <string>
#include <vector>

#include "cdlab/core/process_model.hpp"
#include "cdlab/svd/imc_pid.hpp"
#include "cdlab/svd/settings.hpp"

namespace cdlab::svd {

enum class DirectionStatus {
  not_confident,  ///< interval includes zero: Lambda_K,ii = 0, direction left alone
  controlled,     ///< robust IMC-PID designed
  not_robust,     ///< confident, but no lambda up to lambda_max gives mu < 1: left alone
};
std::string to_string(DirectionStatus s);

struct DirectionDesign {
  int column = 0;       ///< column of U and V (of R for a circulant)
  int frequency = -1;   ///< circulant spatial frequency k, -1 otherwise
  double gain = 0.0;    ///< Lambda_m,ii(0)
  double radius = 0.0;  ///< W_Lambda,ii
  DirectionStatus status = DirectionStatus::not_confident;
  ImcPidTuning tuning{};    ///< valid when controlled
  DiscretePid discrete{};   ///< Tustin, zero when not controlled
  double mu_peak = 0.0;     ///< sup_w mu_i at the chosen lambda (0 when not controlled)
  double omega_peak = 0.0;  ///< where
  int mu_evaluations = 0;   ///< sup_w evaluations used by the lambda search
};

enum class DesignStatus {
  ok,                  ///< every confident direction is controlled robustly
  some_not_robust,     ///< at least one confident direction had no robust lambda
  nothing_controlled,  ///< no direction is controlled (the controller holds its input)
};
std::string to_string(DesignStatus s);

struct SvdDesignInfo {
  DesignStatus status = DesignStatus::nothing_controlled;
  int controlled_directions = 0;  ///< columns of V moved (a circulant pair counts twice)
  int not_confident_directions = 0;
  int not_robust_directions = 0;
  double system_mu = 0.0;          ///< max_i sup_w mu_i over controlled directions (Eq. 9)
  double lambda_min = 0.0;         ///< the lower bound used
  double lambda_max_chosen = 0.0;  ///< largest lambda_i chosen
};

struct SvdDesign {
  core::StructureKind structure = core::StructureKind::circulant;
  int n = 0;
  std::uint32_t model_version = 0;
  double tau = 0.0;
  double theta = 0.0;
  double sample_time = 0.0;
  /// One per column of U and V (of R for a circulant), length n. The directions themselves
  /// are the model's (core::ModalBasis applies them).
  std::vector<DirectionDesign> directions;
  SvdDesignInfo info;
};

/// Designs from a model (validated here; std::invalid_argument names the problem).
SvdDesign design_svd(const core::ProcessModel& model, const SvdSettings& settings);

/// The robust lambda search for one direction (exposed for tests and tools).
struct LambdaSearch {
  bool robust = false;
  double lambda = 0.0;
  double mu = 0.0;
  double omega = 0.0;
  int evaluations = 0;
};
LambdaSearch find_lambda(double model_gain, double radius, double tau, double theta,
                         const SvdSettings& settings);

}  // namespace cdlab::svd
