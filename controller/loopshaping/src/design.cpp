#include "cdlab/loopshaping/design.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>

#include "cdlab/core/process_model.hpp"
#include "cdlab/core/pseudo_svd.hpp"

namespace cdlab::loopshaping {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// The sampled loop L_0 of one mode (see nominal_gain_margin), at w = omega Ts in (0, pi].
struct SampledLoop {
  double k = 0.0;   // kp g = tau / (lambda + theta)
  double c = 0.0;   // Ts / tau_I
  double a = 0.0;   // e^{-Ts/tau}
  double b1 = 0.0;  // weight of u_{k-D}
  double b2 = 0.0;  // weight of u_{k-D-1} (fractional delay)
  int delay = 0;    // D = floor(theta / Ts)

  std::complex<double> value(double w) const {
    const std::complex<double> zi = std::polar(1.0, -w);  // z^{-1}
    const std::complex<double> pi_part = k * ((1.0 + c) - zi) / (1.0 - zi);
    const std::complex<double> plant = std::pow(zi, delay + 1) * (b1 + b2 * zi) / (1.0 - a * zi);
    return pi_part * plant;
  }
  /// Unwrapped phase: the delay's -(D+1) w plus the arguments of the four first-order
  /// factors, each continuous on (0, pi].
  double phase(double w) const {
    const std::complex<double> zi = std::polar(1.0, -w);
    return -(delay + 1) * w + std::arg((1.0 + c) - zi) + std::arg(b1 + b2 * zi) -
           std::arg(1.0 - zi) - std::arg(1.0 - a * zi);
  }
  /// Number of crossings of the negative real axis passed at w (phase <= -pi - 2 pi m).
  int crossings(double w) const {
    const double p = phase(w);
    const double tol = 1e-12;
    if (p > -kPi + tol) return 0;
    return static_cast<int>(std::floor((-kPi + tol - p) / (2.0 * kPi))) + 1;
  }
};

}  // namespace

std::string to_string(ModeStatus s) {
  switch (s) {
    case ModeStatus::controlled:
      return "controlled";
    case ModeStatus::not_confident:
      return "not_confident";
    case ModeStatus::small_gain:
      return "small_gain";
    case ModeStatus::beyond_bandwidth:
      return "beyond_bandwidth";
  }
  return "unknown";
}

double spatial_window(double nu, double nu_b, double width) {
  if (!(nu_b > 0.0)) return 0.0;
  const double nu_p = (1.0 - width) * nu_b;
  if (nu <= nu_p) return 1.0;
  if (nu >= nu_b) return 0.0;
  return 0.5 * (1.0 + std::cos(kPi * (nu - nu_p) / (nu_b - nu_p)));
}

double nominal_gain_margin(double tau, double theta, double lambda, double ts) {
  if (!(tau > 0.0) || !(theta >= 0.0) || !(ts > 0.0) || !(lambda + theta > 0.0))
    throw std::invalid_argument(
        "nominal_gain_margin: needs tau > 0, theta >= 0, ts > 0, "
        "lambda + theta > 0");
  SampledLoop l;
  l.k = tau / (lambda + theta);
  l.c = ts / tau;
  l.a = std::exp(-ts / tau);
  const double q = theta / ts;
  // The scan below grows with the delay in samples; a model's theta is bounded by
  // ProcessModel::kMaxDelaySamples, checked here too so the cast to int is always defined.
  if (!(q <= core::ProcessModel::kMaxDelaySamples))
    throw std::invalid_argument("nominal_gain_margin: theta / ts = " + std::to_string(q) +
                                " is beyond 1e5 samples");
  l.delay = static_cast<int>(std::floor(q + 1e-9));
  double f = q - l.delay;
  if (f < 1e-9) f = 0.0;
  const double a_rest = std::pow(l.a, 1.0 - f);  // e^{-(1-f) Ts / tau}
  l.b1 = 1.0 - a_rest;
  l.b2 = a_rest - l.a;

  const int points = std::max(4096, 64 * (l.delay + 2));
  double gm = std::numeric_limits<double>::infinity();
  double w_prev = kPi / points;
  int c_prev = l.crossings(w_prev);
  for (int i = 2; i <= points; ++i) {
    const double w = kPi * i / points;
    const int c = l.crossings(w);
    if (c > c_prev) {
      // Bisect for the crossing in (w_prev, w].
      double lo = w_prev, hi = w;
      for (int it = 0; it < 100 && hi - lo > 1e-15 * hi; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (l.crossings(mid) > c_prev)
          hi = mid;
        else
          lo = mid;
      }
      gm = std::min(gm, 1.0 / std::abs(l.value(hi)));
    }
    w_prev = w;
    c_prev = c;
  }
  return gm;
}

double direction_frequency(const Eigen::Ref<const Eigen::VectorXd>& v) {
  const Eigen::Index n = v.size();
  if (n == 0) return 0.0;
  const double floor = 1e-9 * v.cwiseAbs().maxCoeff();
  int changes = 0;
  int first_sign = 0;
  int last_sign = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (std::abs(v(i)) <= floor) continue;
    const int s = v(i) > 0.0 ? 1 : -1;
    if (first_sign == 0) first_sign = s;
    if (last_sign != 0 && s != last_sign) ++changes;
    last_sign = s;
  }
  if (first_sign != last_sign) ++changes;  // around the circle: v_{n-1} -> v_0
  return static_cast<double>(changes) / (2.0 * static_cast<double>(n));
}

LoopShapingDesign design_loop_shaping(const core::ProcessModel& model,
                                      const LoopShapingSettings& settings, double ts) {
  settings.validate();
  model.validate();
  if (!std::isfinite(ts) || ts <= 0.0) {
    std::ostringstream os;
    os << "design_loop_shaping: sample time must be finite and > 0, got " << ts;
    throw std::invalid_argument(os.str());
  }
  const int n = model.n;
  const bool circulant = model.structure == core::StructureKind::circulant;

  LoopShapingDesign d;
  d.structure = model.structure;
  d.n = n;
  d.model_version = model.version;
  d.tau = model.tau;
  d.theta = model.theta;
  d.sample_time = ts;

  // Modes: spatial frequency, gain, radius, sign confidence.
  const int count = circulant ? core::distinct_gain_count(n) : n;
  d.modes.resize(static_cast<std::size_t>(count));
  double gain_max = 0.0;
  for (int i = 0; i < count; ++i) {
    ModeDesign& m = d.modes[static_cast<std::size_t>(i)];
    if (circulant) {
      m.first_column = i == 0 ? 0 : 2 * i - 1;
      m.multiplicity = core::multiplicity_of_frequency(n, i);
      m.frequency = static_cast<double>(i) / n;
    } else {
      m.first_column = i;
      m.multiplicity = 1;
      m.frequency = direction_frequency(model.v.col(i));
    }
    m.gain = model.gains(i);
    m.radius = model.gain_radius(i);
    m.confident = model.confident[static_cast<std::size_t>(i)] && std::abs(m.gain) > m.radius;
    gain_max = std::max(gain_max, std::abs(m.gain));
  }
  for (ModeDesign& m : d.modes)
    m.relative_gain = gain_max > 0.0 ? std::abs(m.gain) / gain_max : 0.0;

  // Temporal PI and the loop's gain margin at h = 1.
  const double floor = settings.lambda_floor > 0.0 ? settings.lambda_floor : ts;
  d.lambda = std::max(settings.lambda_factor * model.theta, floor);
  d.integral_time = model.tau;
  d.nominal_gain_margin = nominal_gain_margin(model.tau, model.theta, d.lambda, ts);

  // Spatial bandwidth.
  if (settings.spatial_bandwidth > 0.0) {
    d.spatial_bandwidth = settings.spatial_bandwidth;
    d.bandwidth_automatic = false;
  } else {
    d.bandwidth_automatic = true;
    std::vector<int> order(static_cast<std::size_t>(count));
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
      const ModeDesign& a = d.modes[static_cast<std::size_t>(x)];
      const ModeDesign& b = d.modes[static_cast<std::size_t>(y)];
      if (a.frequency != b.frequency) return a.frequency < b.frequency;
      return a.relative_gain > b.relative_gain;
    });
    const double ratio = settings.bandwidth_gain_ratio;
    d.spatial_bandwidth = 1.0;  // no mode below the ratio: the largest allowed bandwidth
    for (std::size_t j = 0; j < order.size(); ++j) {
      const ModeDesign& cur = d.modes[static_cast<std::size_t>(order[j])];
      if (cur.relative_gain >= ratio) continue;
      if (j == 0) {
        d.spatial_bandwidth = cur.frequency;
      } else {
        const ModeDesign& prev = d.modes[static_cast<std::size_t>(order[j - 1])];
        const double r_prev = prev.relative_gain;
        const double r_cur = std::max(cur.relative_gain, 1e-300);
        const double t = std::log(r_prev / ratio) / std::log(r_prev / r_cur);
        d.spatial_bandwidth = prev.frequency + t * (cur.frequency - prev.frequency);
      }
      break;
    }
  }

  // Per mode: spatial filter, robustness cap, PI gains.
  d.kp_column = Eigen::VectorXd::Zero(n);
  d.ki_ts_column = Eigen::VectorXd::Zero(n);
  const double gm0 = d.nominal_gain_margin;
  for (ModeDesign& m : d.modes) {
    m.spatial = spatial_window(m.frequency, d.spatial_bandwidth, settings.rolloff_width);
    const double delta =
        m.gain != 0.0 ? m.radius / std::abs(m.gain) : std::numeric_limits<double>::infinity();
    m.robust_cap = gm0 / (settings.gain_margin * (1.0 + delta));
    if (!m.confident) {
      m.status = ModeStatus::not_confident;
    } else if (m.relative_gain < settings.min_relative_gain) {
      m.status = ModeStatus::small_gain;
    } else if (m.spatial <= 0.0) {
      m.status = ModeStatus::beyond_bandwidth;
    } else {
      m.status = ModeStatus::controlled;
      m.filter = std::min(m.spatial, m.robust_cap);
      m.kp = m.filter * model.tau / (m.gain * (d.lambda + model.theta));
      m.ki = m.kp / d.integral_time;
      m.time_constant = (d.lambda + model.theta) / m.filter - model.theta;
      m.gain_margin = gm0 / (m.filter * (1.0 + delta));
      ++d.controlled_modes;
      d.controlled_directions += m.multiplicity;
      for (int c = 0; c < m.multiplicity; ++c) {
        d.kp_column(m.first_column + c) = m.kp;
        d.ki_ts_column(m.first_column + c) = m.ki * ts;
      }
    }
  }
  return d;
}

}  // namespace cdlab::loopshaping
