#pragma once
// The identified process model that flows from the identifier to the controllers (docs/DESIGN.md
// §4; on the wire it is the ProcessModel topic, this is its library form).
//
//     P_m(s) = e^{-theta s} / (tau s + 1) * G_m,   G_m = U diag(Lambda_m) V^T
//
// For a circulant structure U = V = R (the real Fourier matrix, known a priori) and `gains`
// holds the distinct gains in order of spatial frequency; each k != 0, Nyquist stands for two
// directions (columns of R). For other structures `gains` holds one gain per direction, in
// the order of the columns of `u` and `v`.

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

#include "cdlab/core/structure.hpp"

namespace cdlab::core {

struct ProcessModel {
  StructureKind structure = StructureKind::circulant;
  int n = 0;                   ///< actuators = measurement points
  std::uint32_t version = 0;   ///< increases with every new model of a run
  Eigen::VectorXd parameters;  ///< c (structure parameters)
  Eigen::MatrixXd parameter_covariance;
  Eigen::VectorXd gains;         ///< Lambda_m,ii(0), signed
  Eigen::VectorXd gain_radius;   ///< 95% confidence-interval radius of each gain
  std::vector<bool> confident;   ///< interval excludes zero
  Eigen::MatrixXd u;             ///< output directions (empty for circulant: U = R)
  Eigen::MatrixXd v;             ///< input directions (empty for circulant: V = R)
  double tau = 1.0;              ///< time constant (time units)
  double theta = 1.0;            ///< transport delay (time units)
  double noise_variance = 0.04;  ///< sigma_v^2 used for the intervals

  /// Throws std::invalid_argument naming the field when sizes disagree or a value is not
  /// finite (tau <= 0, theta < 0, gains/radius/confident of different lengths, ...).
  void validate() const;

  /// Bounds beyond validate() for a model a controller designs on: a model arrives over DDS
  /// from anyone, and a finite but absurd one (theta / Ts = 1e150, gains of 1e300) would make a
  /// design loop run for ever or a command overflow. Values far beyond any sheet process.
  static constexpr double kMaxDelaySamples = 1e5;  ///< theta / Ts (the scenario's limit)
  static constexpr double kMaxLagSamples = 1e9;    ///< tau / Ts and Ts / tau
  static constexpr double kMaxMagnitude = 1e100;   ///< |parameters|, |gains|, gain radius
  /// validate(), then: n equals plant_n (when plant_n > 0), theta / sample_time, tau /
  /// sample_time and sample_time / tau within the limits above (when sample_time > 0), every parameter, gain
  /// and radius within +-kMaxMagnitude. Throws std::invalid_argument naming the field.
  void validate_for(int plant_n, double sample_time) const;
  /// G_m, the n x n steady-state model matrix.
  Eigen::MatrixXd matrix() const;
  /// One gain per direction (length n): expands circulant pairs; identity map otherwise.
  Eigen::VectorXd direction_gains() const;
  Eigen::VectorXd direction_radius() const;
  std::vector<bool> direction_confident() const;
};

}  // namespace cdlab::core
