#include "cdlab/svd/robustness.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "cdlab/core/fopdt.hpp"
#include "cdlab/svd/mu.hpp"

namespace cdlab::svd {

std::complex<double> input_weight_response(const InputWeight& w, double omega) {
  const std::complex<double> s(0.0, omega);
  return w.k * (w.a * s + 1.0) / (w.b * s + w.c);
}

Eigen::Matrix2cd closed_loop_m(const SisoProblem& p, const ImcPidTuning& k, const InputWeight& w,
                               GainPathDynamics path, double omega) {
  const std::complex<double> g = core::fopdt_response(omega, p.tau, p.theta);
  const std::complex<double> lm = g * p.model_gain;
  const std::complex<double> kk = imc_pid_response(k, omega);
  const std::complex<double> h = path == GainPathDynamics::process_dynamics ? g : 1.0;
  const std::complex<double> sens = 1.0 / (1.0 + lm * kk);
  const std::complex<double> comp = lm * kk * sens;
  const std::complex<double> wi = input_weight_response(w, omega);
  const double wl = p.gain_radius;
  Eigen::Matrix2cd m;
  m(0, 0) = -wi * comp;
  m(0, 1) = -wi * h * kk * sens;
  m(1, 0) = wl * sens;
  m(1, 1) = -wl * h * kk * sens;
  return m;
}

double mu_at(const SisoProblem& p, const ImcPidTuning& k, const SvdSettings& s, double omega) {
  return mu_two_scalar(closed_loop_m(p, k, s.input_weight, s.gain_path, omega));
}

MuPeak peak_mu(const SisoProblem& p, const ImcPidTuning& k, const SvdSettings& s,
               int points_per_decade_override) {
  const double lo = std::log10(s.omega_min);
  const double hi = std::log10(s.omega_max);
  const int ppd = points_per_decade_override > 0 ? points_per_decade_override : s.points_per_decade;
  const int count = std::max(2, static_cast<int>(std::ceil((hi - lo) * ppd)) + 1);
  auto f = [&](double lw) { return mu_at(p, k, s, std::pow(10.0, lw)); };
  // The grid is walked in place (no vector of frequencies) so the search is cheap.
  int best = 0;
  double best_mu = -1.0;
  for (int i = 0; i < count; ++i) {
    const double lw = lo + (hi - lo) * i / (count - 1);
    const double m = f(lw);
    if (m > best_mu) {
      best_mu = m;
      best = i;
    }
  }
  MuPeak out{best_mu, std::pow(10.0, lo + (hi - lo) * best / (count - 1))};
  // Golden section for the maximum between the grid neighbours of the best point.
  double a = lo + (hi - lo) * std::max(0, best - 1) / (count - 1);
  double b = lo + (hi - lo) * std::min(count - 1, best + 1) / (count - 1);
  constexpr double kInvPhi = 0.6180339887498949;
  double c = b - kInvPhi * (b - a);
  double d = a + kInvPhi * (b - a);
  double fc = f(c), fd = f(d);
  while (b - a > s.omega_rel_tol) {
    if (fc > fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - kInvPhi * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + kInvPhi * (b - a);
      fd = f(d);
    }
  }
  for (const auto& [lw, m] : {std::pair{c, fc}, std::pair{d, fd}}) {
    if (m > out.mu) {
      out.mu = m;
      out.omega = std::pow(10.0, lw);
    }
  }
  return out;
}

}  // namespace cdlab::svd
