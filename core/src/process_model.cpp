#include "cdlab/core/process_model.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "cdlab/core/pseudo_svd.hpp"

namespace cdlab::core {

namespace {

[[noreturn]] void fail(const std::string& msg) {
  throw std::invalid_argument("process_model." + msg);
}

std::string sz(Eigen::Index v) { return std::to_string(v); }

}  // namespace

void ProcessModel::validate() const {
  if (n < 1) fail("n = " + std::to_string(n) + " must be >= 1");
  if (!std::isfinite(tau) || tau <= 0.0) fail("tau = " + std::to_string(tau) + " must be > 0");
  if (!std::isfinite(theta) || theta < 0.0) {
    fail("theta = " + std::to_string(theta) + " must be >= 0");
  }
  if (!std::isfinite(noise_variance) || noise_variance < 0.0) {
    fail("noise_variance = " + std::to_string(noise_variance) + " must be >= 0");
  }
  if (!parameters.allFinite()) fail("parameters contain a non-finite value");
  if (parameter_covariance.size() != 0) {
    if (parameter_covariance.rows() != parameters.size() ||
        parameter_covariance.cols() != parameters.size()) {
      fail("parameter_covariance is " + sz(parameter_covariance.rows()) + " x " +
           sz(parameter_covariance.cols()) + ", expected " + sz(parameters.size()) + " square");
    }
    if (!parameter_covariance.allFinite()) fail("parameter_covariance has a non-finite value");
  }
  const Eigen::Index expected =
      structure == StructureKind::circulant ? distinct_gain_count(n) : Eigen::Index{n};
  if (gains.size() != expected) {
    fail("gains has length " + sz(gains.size()) + ", expected " + sz(expected) + " for " +
         to_string(structure) + " n = " + std::to_string(n));
  }
  if (!gains.allFinite()) fail("gains contain a non-finite value");
  if (gain_radius.size() != gains.size()) {
    fail("gain_radius has length " + sz(gain_radius.size()) + ", gains " + sz(gains.size()));
  }
  for (Eigen::Index i = 0; i < gain_radius.size(); ++i) {
    if (!std::isfinite(gain_radius(i)) || gain_radius(i) < 0.0) {
      fail("gain_radius[" + sz(i) + "] = " + std::to_string(gain_radius(i)) +
           " must be finite and >= 0");
    }
  }
  if (static_cast<Eigen::Index>(confident.size()) != gains.size()) {
    fail("confident has length " + std::to_string(confident.size()) + ", gains " +
         sz(gains.size()));
  }
  if (structure == StructureKind::circulant) {
    if (parameters.size() < 1 || parameters.size() > n / 2 + 1) {
      fail("parameters has length " + sz(parameters.size()) +
           ", expected 1..n/2+1 = " + std::to_string(n / 2 + 1) + " for a circulant");
    }
    if (u.size() != 0 || v.size() != 0) fail("u/v must be empty for a circulant (U = V = R)");
  } else {
    if (u.rows() != n || u.cols() != n) {
      fail("u is " + sz(u.rows()) + " x " + sz(u.cols()) + ", expected " + std::to_string(n) +
           " square");
    }
    if (v.rows() != n || v.cols() != n) {
      fail("v is " + sz(v.rows()) + " x " + sz(v.cols()) + ", expected " + std::to_string(n) +
           " square");
    }
    if (!u.allFinite() || !v.allFinite()) fail("u or v has a non-finite value");
  }
}

Eigen::MatrixXd ProcessModel::matrix() const {
  if (structure == StructureKind::circulant) {
    return CirculantStructure(n, static_cast<int>(parameters.size())).matrix(parameters);
  }
  return u * gains.asDiagonal() * v.transpose();
}

Eigen::VectorXd ProcessModel::direction_gains() const {
  if (structure == StructureKind::circulant) return expand_gains(n, gains);
  return gains;
}

Eigen::VectorXd ProcessModel::direction_radius() const {
  if (structure == StructureKind::circulant) return expand_gains(n, gain_radius);
  return gain_radius;
}

std::vector<bool> ProcessModel::direction_confident() const {
  if (structure != StructureKind::circulant) return confident;
  if (static_cast<int>(confident.size()) != distinct_gain_count(n)) {
    fail("confident has length " + std::to_string(confident.size()) + ", expected " +
         std::to_string(distinct_gain_count(n)));
  }
  std::vector<bool> out(static_cast<size_t>(n));
  for (int col = 0; col < n; ++col) {
    out[static_cast<size_t>(col)] = confident[static_cast<size_t>(frequency_of_column(n, col))];
  }
  return out;
}

}  // namespace cdlab::core
