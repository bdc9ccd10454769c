// SVD controller: design time (robust lambda search over all distinct gains) and per-sample
// step time, for circulant n = 5 (paper), 45 (blown film), 1000 and 2000 (large dies; the
// FFT path).
#include <benchmark/benchmark.h>

#include <cmath>

#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/svd/svd_controller.hpp"

namespace {

// Gaussian spread c_j = exp(-(j-1)^2/8), j = 1..7 (the blown-film model), radius 0.05.
cdlab::core::ProcessModel model(int n) {
  cdlab::core::ProcessModel m;
  m.n = n;
  const int p = std::min(7, n / 2 + 1);
  m.parameters.resize(p);
  for (int j = 0; j < p; ++j) m.parameters(j) = std::exp(-(j * j) / 8.0);
  m.parameter_covariance = Eigen::MatrixXd::Identity(p, p) * 1e-4;
  m.gains = cdlab::core::circulant_gain_map(n, p) * m.parameters;
  m.gain_radius = Eigen::VectorXd::Constant(m.gains.size(), 0.05);
  m.confident.resize(static_cast<std::size_t>(m.gains.size()));
  for (int k = 0; k < m.gains.size(); ++k)
    m.confident[static_cast<std::size_t>(k)] = std::abs(m.gains(k)) > 0.05;
  return m;
}

void BM_Design(benchmark::State& state) {
  const cdlab::core::ProcessModel m = model(static_cast<int>(state.range(0)));
  const cdlab::svd::SvdSettings s;
  int controlled = 0;
  for (auto _ : state) {
    const cdlab::svd::SvdDesign d = cdlab::svd::design_svd(m, s);
    controlled = d.info.controlled_directions;
    benchmark::DoNotOptimize(d.info.system_mu);
  }
  state.counters["controlled"] = controlled;
}

void BM_Step(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  cdlab::svd::SvdController c;
  c.set_model(model(n));
  c.start(Eigen::VectorXd::Zero(n));
  Eigen::VectorXd y = Eigen::VectorXd::Random(n) * 0.1, u(n), ua = Eigen::VectorXd::Zero(n);
  const Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(n, false);
  for (auto _ : state) {
    c.step(y, ua, limited, u);
    benchmark::DoNotOptimize(u.data());
  }
}

void BM_StepLimited(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  cdlab::svd::SvdController c;
  c.set_model(model(n));
  c.start(Eigen::VectorXd::Zero(n));
  Eigen::VectorXd y = Eigen::VectorXd::Random(n) * 0.1, u(n), ua = Eigen::VectorXd::Zero(n);
  Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(n, false);
  limited(0) = true;  // anti-windup path: one more transform per sample
  for (auto _ : state) {
    c.step(y, ua, limited, u);
    benchmark::DoNotOptimize(u.data());
  }
}

}  // namespace

BENCHMARK(BM_Design)->Arg(5)->Arg(45)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Step)->Arg(5)->Arg(45)->Arg(1000)->Arg(2000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepLimited)->Arg(5)->Arg(45)->Arg(1000)->Arg(2000)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
