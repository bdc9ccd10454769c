#pragma once
// The paper's Table 1 model (c = 1.0900, 0.9013, 0.6878) with the Figure 6 interval radii,
// shared by the SVD tests.

#include "cdlab/core/process_model.hpp"
#include "cdlab/core/pseudo_svd.hpp"

namespace cdlab::svd::testing {

inline core::ProcessModel table1_model() {
  core::ProcessModel m;
  m.structure = core::StructureKind::circulant;
  m.n = 5;
  m.parameters = Eigen::Vector3d(1.0900, 0.9013, 0.6878);
  m.parameter_covariance = Eigen::Matrix3d::Identity() * 1e-3;
  m.gains = core::circulant_gain_map(5, 3) * m.parameters;
  m.gain_radius = Eigen::Vector3d(0.3920, 0.2772, 0.2772);
  m.confident = {true, true, false};
  m.tau = 1.0;
  m.theta = 1.0;
  return m;
}

}  // namespace cdlab::svd::testing
