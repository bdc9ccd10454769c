#pragma once
// The right-hand side of an explicit ODE dx/dt = f(t, x), as the integrator sees it.
//
// A system is expected to be smooth between the breakpoints its owner tells the integrator
// about; the integrator restarts at every breakpoint (see CvodeIntegrator::reset).

#include <Eigen/Dense>

namespace cdlab::plant {

class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  /// Dimension of x.
  virtual int size() const = 0;
  /// xdot = f(t, x). Called from inside the integrator: must not throw and must not allocate.
  virtual void rhs(double t, Eigen::Map<const Eigen::VectorXd> x,
                   Eigen::Map<Eigen::VectorXd> xdot) = 0;
};

}  // namespace cdlab::plant
