#pragma once
// Quantiles from Boost.Math (packaged, not hand-written).

namespace cdlab::core {

/// Standard normal quantile z with P(Z <= z) = p, 0 < p < 1.
double normal_quantile(double p);
/// Student-t quantile with `dof` degrees of freedom, dof > 0.
double student_t_quantile(double p, double dof);

}  // namespace cdlab::core
