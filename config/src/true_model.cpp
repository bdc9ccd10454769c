#include "cdlab/config/true_model.hpp"

#include <cmath>
#include <limits>

#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/structure.hpp"

namespace cdlab::config {

core::ProcessModel true_model(const Scenario& s) {
  const PlantSection& p = s.plant;
  core::ProcessModel m;
  m.structure = p.structure;
  m.n = p.n;
  m.version = 1;
  if (p.structure == core::StructureKind::circulant) {
    m.parameters = p.parameters;
    m.gains = true_gains(s);
  } else {
    core::PseudoSvd svd = core::pseudo_svd(p.true_matrix());
    m.parameters = p.structure == core::StructureKind::general
                       ? core::GeneralStructure::parameters_of(p.matrix)
                       : p.parameters;
    m.gains = std::move(svd.gains);
    m.u = std::move(svd.u);
    m.v = std::move(svd.v);
  }
  m.gain_radius = Eigen::VectorXd::Zero(m.gains.size());
  const double largest = m.gains.size() > 0 ? m.gains.cwiseAbs().maxCoeff() : 0.0;
  const double rounding = 64.0 * p.n * std::numeric_limits<double>::epsilon() * largest;
  m.confident.resize(static_cast<std::size_t>(m.gains.size()));
  for (Eigen::Index i = 0; i < m.gains.size(); ++i)
    m.confident[static_cast<std::size_t>(i)] = std::abs(m.gains(i)) > rounding;
  m.tau = p.tau;
  m.theta = p.theta;
  m.noise_variance = p.noise_variance;
  m.validate();
  return m;
}

}  // namespace cdlab::config
