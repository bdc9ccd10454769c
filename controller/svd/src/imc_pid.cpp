#include "cdlab/svd/imc_pid.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace cdlab::svd {

ImcPidTuning imc_pid_tuning(double model_gain, double tau, double theta, double lambda) {
  if (!std::isfinite(model_gain) || model_gain == 0.0 || !std::isfinite(tau) || tau <= 0.0 ||
      !std::isfinite(theta) || theta < 0.0 || !std::isfinite(lambda) || lambda <= 0.0) {
    std::ostringstream os;
    os << "imc_pid_tuning: need model_gain != 0, tau > 0, theta >= 0, lambda > 0; got "
       << "model_gain = " << model_gain << ", tau = " << tau << ", theta = " << theta
       << ", lambda = " << lambda;
    throw std::invalid_argument(os.str());
  }
  ImcPidTuning t;
  t.lambda = lambda;
  t.kc = (2.0 * tau + theta) / (2.0 * (lambda + theta)) / model_gain;
  t.tau_i = tau + 0.5 * theta;
  t.tau_d = tau * theta / (2.0 * tau + theta);
  t.tau_f = lambda * theta / (2.0 * (lambda + theta));
  return t;
}

std::complex<double> imc_pid_response(const ImcPidTuning& t, double omega) {
  const std::complex<double> s(0.0, omega);
  return t.kc * (1.0 + t.tau_d * s + 1.0 / (t.tau_i * s)) / (t.tau_f * s + 1.0);
}

DiscretePid discretise_tustin(const ImcPidTuning& t, double ts) {
  if (!std::isfinite(ts) || ts <= 0.0) {
    std::ostringstream os;
    os << "discretise_tustin: ts = " << ts << " must be > 0";
    throw std::invalid_argument(os.str());
  }
  DiscretePid d;
  d.a_i = t.kc / t.tau_i * ts / 2.0;
  if (t.tau_f > 0.0) {
    const double b = -t.kc * (t.tau_d / t.tau_f - 1.0 + t.tau_f / t.tau_i);
    d.pole = (2.0 * t.tau_f - ts) / (2.0 * t.tau_f + ts);
    d.b_f = b * ts / (2.0 * t.tau_f + ts);
    d.direct = t.kc * t.tau_d / t.tau_f;
  } else {
    // theta = 0: tau_D = tau_F = 0, the law is the PI Kc (1 + 1/(tau_I s)).
    d.direct = t.kc;
  }
  return d;
}

std::complex<double> discrete_pid_response(const DiscretePid& d, double omega, double ts) {
  const std::complex<double> zinv = std::exp(std::complex<double>(0.0, -omega * ts));
  const std::complex<double> sum = 1.0 + zinv;
  return d.a_i * sum / (1.0 - zinv) + d.b_f * sum / (1.0 - d.pole * zinv) + d.direct;
}

}  // namespace cdlab::svd
