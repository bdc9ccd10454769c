// The per-sample path (apply + advance + measure) must not allocate once warmed up
// (preamble rule; DESIGN §3). This binary replaces the global operator new/delete AND
// interposes the C allocation functions (malloc, calloc, realloc, posix_memalign,
// aligned_alloc, memalign; forwarded to glibc's __libc_* implementations), so it also sees
// allocations made inside SUNDIALS, which is C and calls malloc directly.

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <new>

#include "cdlab/plant/exact_discrete_plant.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "plant_test_util.hpp"

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);
}

namespace {
std::atomic<bool> counting{false};
std::atomic<long> new_calls{0};
std::atomic<long> c_alloc_calls{0};

void note_c_alloc() {
  if (counting.load(std::memory_order_relaxed)) c_alloc_calls.fetch_add(1);
}
void note_new() {
  if (counting.load(std::memory_order_relaxed)) new_calls.fetch_add(1);
}
void* checked(void* p) {
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) noexcept {
  note_c_alloc();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  note_c_alloc();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  note_c_alloc();
  return __libc_realloc(p, size);
}
void free(void* p) noexcept { __libc_free(p); }
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  note_c_alloc();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  note_c_alloc();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  note_c_alloc();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}

// Replaceable global allocation functions; they call __libc_malloc directly so a C++
// allocation is counted once, as a new call, not also as a C call.
void* operator new(std::size_t size) {
  note_new();
  return checked(__libc_malloc(size == 0 ? 1 : size));
}
void* operator new[](std::size_t size) {
  note_new();
  return checked(__libc_malloc(size == 0 ? 1 : size));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  note_new();
  return __libc_malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  note_new();
  return __libc_malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t al) {
  note_new();
  return checked(__libc_memalign(static_cast<std::size_t>(al), size == 0 ? 1 : size));
}
void* operator new[](std::size_t size, std::align_val_t al) {
  note_new();
  return checked(__libc_memalign(static_cast<std::size_t>(al), size == 0 ? 1 : size));
}
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }

namespace cdlab::plant {
namespace {

struct Counts {
  long news = 0;
  long c_allocs = 0;
};

template <class F>
Counts count_during(F&& f) {
  new_calls = 0;
  c_alloc_calls = 0;
  counting = true;
  f();
  counting = false;
  return {new_calls.load(), c_alloc_calls.load()};
}

// A command that moves every sample and regularly violates CS-1's bending limit, so the
// Dykstra projection and mid-interval breakpoints (theta = 0.37) are both exercised.
void command(int k, Eigen::VectorXd& u) {
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    u(i) = 1.5 * std::sin(0.3 * k + 2.1 * static_cast<double>(i));
  }
}

PlantSettings settings45(CvodeMethod method, CvodeIteration iteration) {
  PlantSettings s;
  s.n = 45;
  s.g = Eigen::MatrixXd::Zero(45, 45);
  for (int i = 0; i < 45; ++i) {
    for (int j = 0; j < 45; ++j) {
      const int d = std::min(std::abs(i - j), 45 - std::abs(i - j));
      if (d < 7) s.g(i, j) = std::exp(-d * d / 8.0);
    }
  }
  s.theta = 0.37;
  s.noise_on = true;
  s.cvode.method = method;
  s.cvode.iteration = iteration;
  return s;
}

class PlantAllocation : public ::testing::TestWithParam<std::pair<CvodeMethod, CvodeIteration>> {};

TEST_P(PlantAllocation, CvodeStepDoesNotAllocate) {
  PlantSimulator plant(settings45(GetParam().first, GetParam().second));
  Eigen::VectorXd u(45);
  int k = 0;
  for (; k < 20; ++k) {  // warm-up
    command(k, u);
    plant.apply(u);
    plant.advance();
  }
  long projected = 0;
  double sink = 0.0;
  const Counts c = count_during([&] {
    for (int j = 0; j < 100; ++j, ++k) {
      command(k, u);
      projected += plant.apply(u).info.bending_enforced ? 1 : 0;
      plant.advance();
      sink += plant.measure()(0);
    }
  });
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.c_allocs, 0);
  EXPECT_GT(projected, 0);  // the bending projection was on the measured path
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_GE(plant.integrator_stats().reinits, 100);
  std::cout << "[ info ] " << to_string(GetParam().first) << "/" << to_string(GetParam().second)
            << ": operator new calls " << c.news << ", C allocation calls " << c.c_allocs
            << ", CVodeReInit calls " << plant.integrator_stats().reinits
            << ", bending projections " << projected << "\n";
}

INSTANTIATE_TEST_SUITE_P(
    Methods, PlantAllocation,
    ::testing::Values(std::make_pair(CvodeMethod::adams, CvodeIteration::fixed_point),
                      std::make_pair(CvodeMethod::bdf, CvodeIteration::newton_diag)));

TEST(PlantAllocationExact, ExactStepDoesNotAllocate) {
  const PlantSettings s = settings45(CvodeMethod::adams, CvodeIteration::fixed_point);
  ExactDiscretePlant exact(s.g, 1.0, 0.1, 10);
  Eigen::VectorXd u(45);
  for (int k = 0; k < 20; ++k) {
    command(k, u);
    exact.step(u);
  }
  const Counts c = count_during([&] {
    for (int k = 0; k < 100; ++k) {
      command(k, u);
      exact.step(u);
    }
  });
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.c_allocs, 0);
}

TEST(PlantAllocationExact, CounterSeesAnAllocation) {
  // The counters must be live, or the zero expectations above could not fail.
  const Counts c = count_during([] {
    auto* v = new Eigen::VectorXd(100);
    delete v;
  });
  EXPECT_GE(c.news, 1);
  EXPECT_GE(c.c_allocs, 1);  // Eigen's heap storage goes through malloc
}

}  // namespace
}  // namespace cdlab::plant

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
