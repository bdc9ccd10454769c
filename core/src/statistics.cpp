#include "cdlab/core/statistics.hpp"

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <stdexcept>
#include <string>

namespace cdlab::core {

namespace {
void check_p(double p, const char* where) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument(std::string(where) + ": p = " + std::to_string(p) +
                                " must lie in (0, 1)");
  }
}
}  // namespace

double normal_quantile(double p) {
  check_p(p, "normal_quantile");
  return boost::math::quantile(boost::math::normal_distribution<double>(0.0, 1.0), p);
}

double student_t_quantile(double p, double dof) {
  check_p(p, "student_t_quantile");
  if (!(dof > 0.0)) {
    throw std::invalid_argument("student_t_quantile: dof = " + std::to_string(dof) +
                                " must be > 0");
  }
  return boost::math::quantile(boost::math::students_t_distribution<double>(dof), p);
}

}  // namespace cdlab::core
