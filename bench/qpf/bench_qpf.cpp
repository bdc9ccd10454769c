// Time per QPF scan (docs/DESIGN.md §6) in closed loop, after a warm-up so the weights and the
// warm start are in their steady state, at n = 5, 45, 240, 1000 under CS-1 (tight: [-1, 1],
// bend limit 2) and CS-2 (loose: [-10, 10], 10). Plant: exact discrete FOPDT (tau = theta = 1,
// Ts = 0.1) with the model's own G, outside the timed region (manual timing of step() only).
// n = 5: the paper's 5x5 (c = 1, 0.9, 0.7; disturbance rho 0.8, sigma 0.12); n >= 45:
// blown-film-like circulant c_j = exp(-(j-1)^2/8), j = 1..7 (rho 0.95, sigma 0.38).
// Besides the mean (the benchmark's time) it reports the median and the largest scan, and the
// solver's work per scan.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "cdlab/core/constraints.hpp"
#include "cdlab/core/disturbance.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/qpf/qpf_controller.hpp"

namespace {

using cdlab::core::ProcessModel;

ProcessModel circulant_model(int n, const Eigen::VectorXd& c) {
  ProcessModel m;
  m.structure = cdlab::core::StructureKind::circulant;
  m.n = n;
  m.parameters = c;
  m.gains = cdlab::core::circulant_gain_map(n, static_cast<int>(c.size())) * c;
  m.gain_radius = Eigen::VectorXd::Zero(m.gains.size());
  m.confident.assign(static_cast<size_t>(m.gains.size()), true);
  return m;
}

// x_{k+1} = a x_k + (1 - a) G u_{k-D}, y = x + d.
struct Plant {
  Eigen::MatrixXd g;
  Eigen::VectorXd d, x, gu;
  std::vector<Eigen::VectorXd> past;
  int head = 0;
  double a = std::exp(-0.1);
  Plant(const Eigen::MatrixXd& g_in, const Eigen::VectorXd& d_in)
      : g(g_in),
        d(d_in),
        x(Eigen::VectorXd::Zero(g_in.rows())),
        gu(g_in.rows()),
        past(11, Eigen::VectorXd::Zero(g_in.rows())) {}
  void output(Eigen::VectorXd& y) const { y = x + d; }
  void advance(const Eigen::VectorXd& u) {
    past[static_cast<size_t>(head)] = u;
    head = (head + 1) % 11;
    gu.noalias() = g * past[static_cast<size_t>(head)];
    x = a * x + (1.0 - a) * gu;
  }
};

// Args: n, warm-up scans, constraint set (1: CS-1, 2: CS-2).
void BM_QpfScan(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool cs1 = state.range(2) == 1;
  state.SetLabel(cs1 ? "CS-1" : "CS-2");
  Eigen::VectorXd c;
  double rho_d = 0.95, sigma_d = 0.38;
  if (n == 5) {
    c = Eigen::Vector3d(1.0, 0.9, 0.7);
    rho_d = 0.8;
    sigma_d = 0.12;
  } else {
    c.resize(7);
    for (int j = 0; j < 7; ++j) c(j) = std::exp(-(j * j) / 8.0);
  }
  const ProcessModel model = circulant_model(n, c);
  cdlab::qpf::QpfController ctrl(
      cdlab::qpf::QpfSettings{},
      cs1 ? cdlab::core::ConstraintSet::cs1() : cdlab::core::ConstraintSet::cs2());
  ctrl.set_model(model);
  cdlab::core::Rng rng(1997);
  Plant plant(model.matrix(), cdlab::core::periodic_ar1(n, rho_d, sigma_d, rng));
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n), cmd(n), y(n);
  const Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(n, false);
  ctrl.start(u);
  const int warmup = static_cast<int>(state.range(1));
  for (int k = 0; k < warmup; ++k) {
    plant.output(y);
    ctrl.step(y, u, limited, cmd);
    u = cmd;
    plant.advance(u);
  }
  long newton = 0, factorizations = 0, scans = 0, active = 0, resolves = 0;
  std::vector<double> times;
  times.reserve(1 << 16);
  for (auto _ : state) {
    plant.output(y);
    const auto t0 = std::chrono::steady_clock::now();
    ctrl.step(y, u, limited, cmd);
    const auto t1 = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(t1 - t0).count();
    state.SetIterationTime(dt);
    if (times.size() < times.capacity()) times.push_back(dt);
    newton += ctrl.last_scan().newton_iterations;
    factorizations += ctrl.last_scan().factorizations;
    resolves += ctrl.last_scan().resolves;
    active += ctrl.last_scan().active_rows;
    ++scans;
    u = cmd;
    plant.advance(u);
  }
  const auto per_scan = [scans](long total) {
    return static_cast<double>(total) / static_cast<double>(scans);
  };
  state.counters["newton_per_scan"] = per_scan(newton);
  // Newton steps that refactored (the others reused the factor of the same active set).
  state.counters["factor_per_scan"] = per_scan(factorizations);
  state.counters["resolves_per_scan"] = per_scan(resolves);
  state.counters["active_rows"] = per_scan(active);
  // Share of the dense triangle the factor stores, and which factorisation ran.
  state.counters["factor_fill"] = static_cast<double>(ctrl.factor_nonzeros()) /
                                  (0.5 * static_cast<double>(n) * static_cast<double>(n - 1));
  state.counters["sparse"] = ctrl.sparse_hessian() ? 1.0 : 0.0;
  if (!times.empty()) {
    const auto mid = times.begin() + static_cast<std::ptrdiff_t>(times.size() / 2);
    std::nth_element(times.begin(), mid, times.end());
    state.counters["median_ms"] = *mid * 1e3;
    state.counters["max_ms"] = *std::max_element(times.begin(), times.end()) * 1e3;
  }
}

// A few hundred warm-up scans = tens of time units: the weights have settled by then.
BENCHMARK(BM_QpfScan)
    ->ArgNames({"n", "warmup", "cs"})
    ->ArgsProduct({{5, 45, 240}, {300}, {1, 2}})
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_QpfScan)
    ->ArgNames({"n", "warmup", "cs"})
    ->ArgsProduct({{1000}, {100}, {1, 2}})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
