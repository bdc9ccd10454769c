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

void ProcessModel::validate_for(int plant_n, double sample_time) const {
  validate();
  if (plant_n > 0 && n != plant_n)
    fail("n = " + std::to_string(n) + " but the plant has n = " + std::to_string(plant_n));
  if (sample_time > 0.0) {
    if (theta / sample_time > kMaxDelaySamples)
      fail("theta = " + std::to_string(theta) + " is more than 1e5 samples of " +
           std::to_string(sample_time));
    // Both ways: a subnormal tau made Ts / tau infinite in the discretisation.
    if (tau / sample_time > kMaxLagSamples || sample_time / tau > kMaxLagSamples)
      fail("tau = " + std::to_string(tau) + " is not within 1e-9..1e9 samples of " +
           std::to_string(sample_time));
  }
  const auto bounded = [](const Eigen::VectorXd& x) {
    return x.size() == 0 || x.cwiseAbs().maxCoeff() <= kMaxMagnitude;
  };
  if (!bounded(parameters)) fail("parameters: a value beyond +-1e100");
  if (!bounded(gains)) fail("gains: a value beyond +-1e100");
  if (!bounded(gain_radius)) fail("gain_radius: a value beyond 1e100");
  // Directions are orthonormal columns, so no entry exceeds 1 in magnitude; arbitrary
  // matrices with huge entries overflowed the modal projections (found by fuzz_model).
  const auto unit_entries = [](const Eigen::MatrixXd& d) {
    return d.size() == 0 || d.cwiseAbs().maxCoeff() <= 1.0 + 1e-6;
  };
  if (!unit_entries(u) || !unit_entries(v))
    fail("u/v: an entry beyond 1 in magnitude (directions are orthonormal columns)");
  // A controller inverts the gains whose sign is known; such a gain must be one a double can
  // invert many times over (a subnormal confident gain made the SVD command infinite).
  for (Eigen::Index i = 0; i < gains.size(); ++i) {
    const double g = std::abs(gains(i));
    if (confident[static_cast<std::size_t>(i)] && g < 1.0 / kMaxMagnitude)
      fail("gains[" + sz(i) + "]: a confident gain below 1e-100 in magnitude");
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
