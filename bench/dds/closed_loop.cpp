// The closed-loop benchmark, in the same run as the raw and typed round trips: the wall time of one
// closed-loop sample over DDS with the real cdlab-plant and cdlab-controller (svd) processes
// (lockstep: Profile k -> SVD step -> ActuatorCommand k -> limits, CVODE to t_{k+1} -> AppliedInput
// k), n = 45 (blown film) and n = 1000, plain and with DDS Security (--security: authenticated,
// every message encrypted; the identities made by `cdlab security init` in a temporary folder),
// the same sample's parts without DDS (the plant's and the controller's step, in-process),
// and the wall time of a whole `cdlab run paper-5x5`.

#include <benchmark/benchmark.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "cdlab/config/controllers.hpp"
#include "cdlab/config/scenario.hpp"
#include "cdlab/controllers/builtin.hpp"
#include "cdlab/dds/component.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/identifier/scenario_setup.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "cdlab/process/child_process.hpp"
#include "domains.hpp"
#include "loop_harness.hpp"

namespace {

using namespace cdlab::dds;
using cdlab::orchestrator::ChildProcess;

/// A fresh `cdlab security init` directory for the secure variant, removed with this object.
struct SecurityDir {
  std::filesystem::path path = std::filesystem::temp_directory_path() /
                               ("cdlab-bench-security-" + std::to_string(::getpid()));
  bool ok = false;
  SecurityDir() {
    std::filesystem::remove_all(path);
    ChildProcess init(
        "cdlab security init",
        {cdlab::orchestrator::executable_dir() + "/cdlab", "security", "init", path.string()},
        "/dev/null");
    const auto rc = init.wait(std::chrono::seconds(60));
    ok = rc && *rc == 0;
  }
  ~SecurityDir() { std::filesystem::remove_all(path); }
};

// The arm's samples of the closed-loop benchmark: more than any timing takes (duration 10^5).
constexpr unsigned long long kLoopSamples = 1000000;

// The loop's scenario (bench/common/loop_harness.hpp: a circulant with the blown-film
// parameters c_j = exp(-(j-1)^2/8) on n points and the exact model given, no bump tests).
std::string scenario_text(int n, unsigned long long samples = kLoopSamples) {
  cdlab::bench::LoopSettings s;
  s.n = n;
  s.samples = samples;
  return cdlab::bench::scenario_text(s);
}

/// Per-sample wall times of a timed loop: reserved up front, so recording one allocates nothing.
struct SampleTimes {
  std::vector<double> us;
  explicit SampleTimes(std::size_t capacity) { us.reserve(capacity); }
  void add(std::chrono::steady_clock::duration d) {
    if (us.size() < us.capacity())
      us.push_back(std::chrono::duration<double, std::micro>(d).count());
  }
  double quantile(double q) {
    if (us.empty()) return 0.0;
    const auto i = static_cast<std::size_t>(q * static_cast<double>(us.size() - 1));
    std::nth_element(us.begin(), us.begin() + static_cast<std::ptrdiff_t>(i), us.end());
    return us[i];
  }
};

// A sample that takes this long means the loop is not closed (the orchestrator's
// --silence-timeout).
constexpr auto kSampleTimeout = std::chrono::seconds(10);

/// The closed loop of real processes (bench/common/loop_harness.hpp), as the closed-loop
/// benchmark reads it: AppliedInput only, one sample at a time.
cdlab::bench::LoopSettings loop_settings(int n, const std::string& security) {
  cdlab::bench::LoopSettings s;
  s.n = n;
  s.samples = kLoopSamples;
  const auto& d = cdlab::bench::roundtrip_domains();
  s.domain = security.empty() ? d.loop : d.secure_loop;
  s.security = security;
  s.name = "bench-loop";
  s.read_profiles = false;
  s.read_commands = false;
  return s;
}

/// Walks a Loop's AppliedInputs one sample at a time.
class LockstepCursor {
 public:
  explicit LockstepCursor(cdlab::bench::Loop& loop) : loop_(loop) {}

  /// Waits for the plant's AppliedInput of the next sample. False (the loop's error() says
  /// why) when none comes within kSampleTimeout, or when it did not apply the arm's
  /// controller's command: then the loop is not closed and there is nothing to measure.
  bool next() {
    const auto deadline = std::chrono::steady_clock::now() + kSampleTimeout;
    auto& applied = loop_.applied();
    for (;;) {
      while (applied.take()) {
        const cdlab_msg_AppliedInput& a = applied.sample();
        if (text(a.run_id) != loop_.run_id() || a.k < next_k_) continue;
        if (a.k != next_k_) note_gap(a.k);
        constexpr unsigned kNotClosed = cdlab_msg_APPLIED_REJECTED |
                                        cdlab_msg_APPLIED_HELD_NO_OWNER |
                                        cdlab_msg_APPLIED_OPEN_LOOP;
        if (text(a.controller_id) != loop_.controller() || (a.flags & kNotClosed) != 0 ||
            a.command._length != static_cast<std::uint32_t>(loop_.scenario().plant.n))
          return loop_.fail("sample " + std::to_string(a.k) + ": the plant applied no command of " +
                            loop_.controller() + " (controller_id '" +
                            std::string(text(a.controller_id)) + "', flags " +
                            std::to_string(a.flags) + ", " + std::string(text(a.reason)) + ")");
        next_k_ = a.k + 1;
        return true;
      }
      if (next_k_ >= loop_.samples()) return loop_.fail("the arm's samples are used up");
      if (std::chrono::steady_clock::now() >= deadline) {
        std::string why = "no AppliedInput " + std::to_string(next_k_) + " within " +
                          std::to_string(kSampleTimeout.count()) + " s: the loop did not close";
        if (const auto gone = loop_.lost()) why += "; " + *gone;
        return loop_.fail(why);
      }
      loop_.sample_waitset().wait(std::chrono::milliseconds(100));
    }
  }

  /// Samples the plant applied that never reached this reader. The loop itself went on (the
  /// plant only moves on with a command), so a gap is counted and reported, not an error.
  unsigned long long missed() const { return missed_; }

 private:
  /// AppliedInput k arrived while next_k_ was due. Seen on two shared cores under heavy load;
  /// the matched count tells whether the plant's writer was lost and found again (a stalled
  /// process misses the 1 s participant lease, and a volatile reader that matches again
  /// starts at the writer's current sample).
  void note_gap(unsigned long long k) {
    missed_ += k - next_k_;
    dds_subscription_matched_status_t m{};
    (void)dds_get_subscription_matched_status(loop_.applied().reader().get(), &m);
    std::fprintf(stderr,
                 "closed loop: AppliedInput %llu-%llu did not arrive (plant writer matched %u "
                 "time(s))\n",
                 next_k_, k - 1, m.total_count);
  }

  cdlab::bench::Loop& loop_;
  unsigned long long next_k_ = 0;
  unsigned long long missed_ = 0;
};

/// Samples before the timing: the start-up transient of discovery and the first designs.
constexpr int kWarmUpSamples = 20;

void measure(benchmark::State& state, const std::string& security) {
  cdlab::bench::Loop loop(loop_settings(static_cast<int>(state.range(0)), security));
  if (!loop.up()) {
    state.SkipWithError(("the loop did not come up: " + loop.error()).c_str());
    return;
  }
  LockstepCursor cursor(loop);
  for (int i = 0; i < kWarmUpSamples; ++i)
    if (!cursor.next()) {
      state.SkipWithError(loop.error().c_str());
      return;
    }
  SampleTimes times(static_cast<std::size_t>(state.max_iterations));
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if (!cursor.next()) {
      state.SkipWithError(loop.error().c_str());
      break;
    }
    times.add(std::chrono::steady_clock::now() - t0);
  }
  state.counters["n"] = static_cast<double>(state.range(0));
  state.counters["median_us"] = times.quantile(0.5);
  state.counters["p99_us"] = times.quantile(0.99);
  state.counters["missed"] = static_cast<double>(cursor.missed());
}

void BM_ClosedLoopSampleOverDds(benchmark::State& state) { measure(state, {}); }

// The same loop with --security on every process: authentication, access control and
// AES-GCM on every message (docs/SECURITY.md), beside the plain number above.
void BM_SecureClosedLoopSampleOverDds(benchmark::State& state) {
  const SecurityDir security;  // declared first: removed after the loop's processes are gone
  if (!security.ok) {
    state.SkipWithError("cdlab security init failed");
    return;
  }
  measure(state, security.path.string());
}

// The parts of one closed-loop sample without DDS, on the same scenario and arm as the loop
// above: the plant's step (limits, then CVODE to the next sample: PlantSimulator::apply and
// advance, as the plant node does per command) and the SVD controller's step, timed separately
// per sample in the same closed loop. The report divides the DDS sample by raw round trip +
// plant step + controller step.
void BM_InProcessSample(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const cdlab::config::Scenario s = cdlab::config::parse_scenario(scenario_text(n), "<bench>");
  const cdlab::config::ArmSpec& arm = s.run.arms.at(0);
  const cdlab::plant::ArmSetup setup = cdlab::plant::arm_setup(s, arm);
  cdlab::plant::PlantSimulator plant(
      cdlab::plant::scenario_plant_settings(s, setup.constraint_set));
  cdlab::plant::reset_for_arm(plant, s, 1, setup);
  auto controller = cdlab::config::build_controller(cdlab::controllers::builtin_controllers(), s,
                                                    arm.controller, arm.constraint_set);
  controller->set_model(cdlab::ident::scenario_given_model(s));
  Eigen::VectorXd command(n);
  Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Zero(n);
  controller->start(plant.applied_input());
  long projected = 0, warm = 0;
  const auto one = [&](SampleTimes* plant_t, SampleTimes* ctrl_t, SampleTimes* limit_t) {
    const auto t0 = std::chrono::steady_clock::now();
    controller->step(plant.measure(), plant.applied_input(), limited, command);
    const auto t1 = std::chrono::steady_clock::now();
    const auto& r = plant.apply(command);
    const auto t2 = std::chrono::steady_clock::now();
    for (Eigen::Index i = 0; i < n; ++i) limited(i) = r.info.limited(i);
    projected += r.info.bending_enforced ? 1 : 0;
    warm += r.info.bending_enforced && r.info.iterations == 0 ? 1 : 0;
    plant.advance();
    const auto t3 = std::chrono::steady_clock::now();
    if (ctrl_t) ctrl_t->add(t1 - t0);
    if (plant_t) plant_t->add(t3 - t1);
    if (limit_t) limit_t->add(t2 - t1);
  };
  for (int i = 0; i < kWarmUpSamples; ++i) one(nullptr, nullptr, nullptr);
  projected = warm = 0;
  const auto cap = static_cast<std::size_t>(state.max_iterations);
  SampleTimes plant_t(cap), ctrl_t(cap), limit_t(cap);
  for (auto _ : state) one(&plant_t, &ctrl_t, &limit_t);
  state.counters["n"] = static_cast<double>(n);
  state.counters["plant_us"] = plant_t.quantile(0.5);
  state.counters["limits_us"] = limit_t.quantile(0.5);
  state.counters["controller_us"] = ctrl_t.quantile(0.5);
  // Share of samples whose command violated a bending row (the projection ran).
  state.counters["projected"] =
      static_cast<double>(projected) / static_cast<double>(std::max<long>(state.iterations(), 1));
  // Share of those the projection's warm start settled in one solve (no iteration).
  state.counters["warm"] =
      static_cast<double>(warm) / static_cast<double>(std::max<long>(projected, 1));
}

void BM_WholeRunPaper5x5(benchmark::State& state) {
  const std::string bin = cdlab::orchestrator::executable_dir();
  const auto out = std::filesystem::temp_directory_path() / "cdlab-bench-run";
  for (auto _ : state) {
    ChildProcess run("cdlab",
                     {bin + "/cdlab", "run", "paper-5x5", "--out", out.string(), "--domain",
                      std::to_string(cdlab::bench::roundtrip_domains().run)},
                     "/dev/null");
    const auto rc = run.wait(std::chrono::seconds(300));
    if (!rc || *rc != 0) {
      state.SkipWithError("cdlab run paper-5x5 failed");
      break;
    }
  }
  std::filesystem::remove_all(out);
}

/// Wall seconds of arm `arm` in a run record: from its phase event to the next phase event
/// (the next arm's, or the end). 0 when the record has no such events.
double arm_wall_seconds(const std::filesystem::path& db, const std::string& arm) {
  sqlite3* h = nullptr;
  double seconds = 0.0;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* st = nullptr;
    const char* sql =
        "SELECT (SELECT min(wall_unix) FROM event WHERE kind = 'phase' AND wall_unix > a.w) - a.w "
        "FROM (SELECT min(wall_unix) AS w FROM event WHERE kind = 'phase' AND arm = ?1) a";
    if (sqlite3_prepare_v2(h, sql, -1, &st, nullptr) == SQLITE_OK &&
        sqlite3_bind_text(st, 1, arm.c_str(), -1, SQLITE_TRANSIENT) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
      seconds = sqlite3_column_double(st, 0);
    sqlite3_finalize(st);
  }
  sqlite3_close(h);
  return seconds;
}

/// Closed-loop samples of a run: the AppliedInput rows of its record.
long long record_samples(const std::filesystem::path& db) {
  sqlite3* h = nullptr;
  long long n = 0;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(h, "SELECT count(*) FROM applied", -1, &st, nullptr) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
      n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
  }
  sqlite3_close(h);
  return n;
}

// A whole `cdlab run` of one SVD arm (n = 45, the given model) with every
// component a process, plain (range(0) = 0) and with --security (1): the wall time per
// closed-loop sample including start-up, discovery and (secure) the handshakes, so an upper
// bound on the loop's own cost.
void BM_RunSampleOverDds(benchmark::State& state) {
  const bool secure = state.range(0) != 0;
  constexpr double kDuration = 500.0;  // time units; the samples are counted in the record
  constexpr double kSampleTime = 0.1;  // LoopSettings::sample_time
  const std::string bin = cdlab::orchestrator::executable_dir();
  const auto dir =
      std::filesystem::temp_directory_path() / ("cdlab-bench-run-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto scenario = dir / "bench.toml";
  std::ofstream(scenario) << scenario_text(
      45, static_cast<unsigned long long>(std::llround(kDuration / kSampleTime)));
  std::optional<SecurityDir> security;
  if (secure) {
    security.emplace();
    if (!security->ok) {
      state.SkipWithError("cdlab security init failed");
      return;
    }
  }
  long long samples = 0;
  double arm_seconds = 0.0;
  for (auto _ : state) {
    std::vector<std::string> argv{bin + "/cdlab",
                                  "run",
                                  scenario.string(),
                                  "--out",
                                  (dir / "run").string(),
                                  "--domain",
                                  std::to_string(cdlab::bench::roundtrip_domains().secure_run)};
    if (secure) argv.insert(argv.end(), {"--security", security->path.string()});
    ChildProcess run("cdlab", argv, (dir / "cdlab.log").string());
    const auto rc = run.wait(std::chrono::seconds(600));
    if (!rc || *rc != 0) {
      state.SkipWithError("cdlab run failed");
      break;
    }
    samples += record_samples(dir / "run" / "run.sqlite");
    arm_seconds += arm_wall_seconds(dir / "run" / "run.sqlite", "svd");
  }
  // The arm alone (its 5000 samples, every one recorded by the orchestrator), without the
  // start-up, identification and the writing of the run folder.
  if (arm_seconds > 0)
    state.counters["arm_samples_per_s"] =
        static_cast<double>(state.iterations()) * kDuration / kSampleTime / arm_seconds;
  state.counters["samples"] =
      static_cast<double>(samples) / static_cast<double>(state.iterations());
  state.counters["us_per_sample"] =
      benchmark::Counter(static_cast<double>(samples) * 1e-6,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  std::filesystem::remove_all(dir);
}

}  // namespace

BENCHMARK(BM_ClosedLoopSampleOverDds)
    ->Arg(45)
    ->Arg(1000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_InProcessSample)
    ->Arg(45)
    ->Arg(1000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime()
    ->MinTime(1.0);
BENCHMARK(BM_SecureClosedLoopSampleOverDds)
    ->Arg(45)
    ->Arg(1000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_RunSampleOverDds)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("secure")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);
BENCHMARK(BM_WholeRunPaper5x5)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
