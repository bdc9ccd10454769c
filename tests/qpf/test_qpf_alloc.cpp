// The QPF scan must not allocate (preamble rule; DESIGN §6 workspaces). This binary replaces
// the global operator new/delete AND the C allocation functions (Eigen's internal blocking
// buffers come from std::malloc, which an operator new counter alone would miss), and counts
// calls during steady-state scans.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "cdlab/core/disturbance.hpp"
#include "qpf_test_support.hpp"

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
inline void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}
}  // namespace

extern "C" {
void* malloc(size_t size) {
  note();
  return __libc_malloc(size);
}
void* calloc(size_t n, size_t size) {
  note();
  return __libc_calloc(n, size);
}
void* realloc(void* p, size_t size) {
  note();
  return __libc_realloc(p, size);
}
void* memalign(size_t align, size_t size) {
  note();
  return __libc_memalign(align, size);
}
void* aligned_alloc(size_t align, size_t size) {
  note();
  return __libc_memalign(align, size);
}
int posix_memalign(void** out, size_t align, size_t size) {
  note();
  void* p = __libc_memalign(align, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void free(void* p) { __libc_free(p); }
}

void* operator new(std::size_t size) {
  note();
  void* p = __libc_malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  note();
  void* p = __libc_memalign(static_cast<size_t>(align), size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }

namespace cdlab::qpf::test {
namespace {

// The counter itself works (otherwise a zero below would prove nothing).
TEST(QpfAlloc, CounterSeesOperatorNewAndMalloc) {
  g_allocations = 0;
  g_counting = true;
  auto* p = new double[4];
  void* q = std::malloc(32);
  Eigen::MatrixXd big(300, 300);
  g_counting = false;
  delete[] p;
  std::free(q);
  EXPECT_GE(g_allocations.load(), 3);
}

// Closed loop under CS-1 with a disturbance large enough that rows bind and weights grow;
// `counted` scans after `warmup` scans.
long count_steady_state(int n, const Eigen::VectorXd& c, double rho_d, double sigma_d, int warmup,
                        int counted, qpf::ScanInfo* last) {
  const core::ProcessModel model = circulant_model(n, c);
  QpfController ctrl(QpfSettings{}, core::ConstraintSet::cs1());
  ctrl.set_model(model);
  core::Rng rng(42);
  const Eigen::VectorXd d = core::periodic_ar1(n, rho_d, sigma_d, rng);
  FopdtPlant plant(model.matrix(), d, 1.0, 1.0, 0.1);
  Eigen::VectorXd u_applied = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd u_cmd(n);
  Eigen::VectorXd y(n);
  const Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Constant(n, false);
  ctrl.start(u_applied);
  long total = 0;
  int newton = 0;
  for (int k = 0; k < warmup + counted; ++k) {
    y = plant.output();
    if (k >= warmup) {
      g_allocations = 0;
      g_counting = true;
    }
    ctrl.step(y, u_applied, limited, u_cmd);
    if (k >= warmup) {
      g_counting = false;
      total += g_allocations.load();
      newton += ctrl.last_scan().newton_iterations;
    }
    u_applied = u_cmd;
    plant.advance(u_applied);
  }
  *last = ctrl.last_scan();
  std::printf(
      "[qpf] n = %d: %ld allocations in %d scans (%d Newton steps, active rows %d, "
      "largest weight %.3g)\n",
      n, total, counted, newton, last->active_rows, last->largest_weight);
  return total;
}

TEST(QpfAlloc, NoAllocationPerScanN5) {
  qpf::ScanInfo last;
  EXPECT_EQ(count_steady_state(5, vec({1.0, 0.9, 0.7}), 0.8, 0.36, 100, 200, &last), 0);
  EXPECT_GT(last.largest_weight, 1.0);  // the weight schedule ran during the run
}

TEST(QpfAlloc, NoAllocationPerScanN45) {
  qpf::ScanInfo last;
  EXPECT_EQ(count_steady_state(45, blown_film_c(), 0.95, 0.38, 100, 100, &last), 0);
  EXPECT_GT(last.largest_weight, 1.0);
}

// Large n: the trailing updates are many tile products (Eigen's own blocked LLT mallocs here).
TEST(QpfAlloc, NoAllocationPerScanN400) {
  qpf::ScanInfo last;
  EXPECT_EQ(count_steady_state(400, blown_film_c(), 0.95, 0.38, 20, 10, &last), 0);
}

}  // namespace
}  // namespace cdlab::qpf::test
