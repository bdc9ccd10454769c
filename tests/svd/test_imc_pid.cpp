// IMC-PID tuning (paper Eq. 10) and its Tustin discretisation.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "cdlab/svd/imc_pid.hpp"

namespace cdlab::svd {
namespace {

TEST(SvdImcPid, Eq10ParametersForTauThetaOne) {
  const ImcPidTuning t = imc_pid_tuning(0.5, 1.0, 1.0, 1.7);
  EXPECT_DOUBLE_EQ(t.tau_i, 1.5);
  EXPECT_DOUBLE_EQ(t.tau_d, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(t.tau_f, 1.7 / (2.0 * 2.7));
  EXPECT_DOUBLE_EQ(t.kc, 3.0 / (2.0 * 2.7) / 0.5);
  EXPECT_THROW(imc_pid_tuning(0.0, 1.0, 1.0, 1.7), std::invalid_argument);
  EXPECT_THROW(imc_pid_tuning(1.0, 1.0, 1.0, 0.0), std::invalid_argument);
}

TEST(SvdImcPid, TustinEqualsBilinearMapOfContinuousLaw) {
  // Tustin: D(e^{jwT}) = C(j w_a) with w_a = (2/T) tan(w T / 2) (exact identity).
  const ImcPidTuning t = imc_pid_tuning(-0.8, 2.0, 0.7, 1.3);
  const double ts = 0.1;
  const DiscretePid d = discretise_tustin(t, ts);
  for (double w : {0.01, 0.1, 1.0, 5.0, 20.0}) {
    const double wa = 2.0 / ts * std::tan(w * ts / 2.0);
    const std::complex<double> c = imc_pid_response(t, wa);
    const std::complex<double> z = discrete_pid_response(d, w, ts);
    EXPECT_NEAR(std::abs(z - c), 0.0, 1e-9 * std::abs(c)) << "omega " << w;
  }
  // Filter pole stays inside the unit circle; integrator exactly at z = 1 (parallel form).
  EXPECT_LT(std::abs(d.pole), 1.0);
}

TEST(SvdImcPid, ZeroDelayIsPi) {
  const ImcPidTuning t = imc_pid_tuning(2.0, 1.0, 0.0, 0.5);
  EXPECT_DOUBLE_EQ(t.tau_d, 0.0);
  EXPECT_DOUBLE_EQ(t.tau_f, 0.0);
  const DiscretePid d = discretise_tustin(t, 0.1);
  EXPECT_DOUBLE_EQ(d.direct, t.kc);
  EXPECT_DOUBLE_EQ(d.b_f, 0.0);
  EXPECT_DOUBLE_EQ(d.a_i, t.kc / t.tau_i * 0.05);
}

}  // namespace
}  // namespace cdlab::svd
