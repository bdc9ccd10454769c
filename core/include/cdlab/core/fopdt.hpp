#pragma once
// First order plus dead time g(s) = e^{-theta s} / (tau s + 1)  (paper Eq. 7), tau and theta
// in the time unit of the scenario (s), omega in rad per time unit.

#include <complex>
#include <vector>

namespace cdlab::core {

std::complex<double> fopdt_response(double omega, double tau, double theta);
/// count points from 10^lo to 10^hi, evenly spaced in log10; count >= 2.
std::vector<double> logspace(double lo, double hi, int count);

}  // namespace cdlab::core
