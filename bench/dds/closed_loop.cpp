// Issue 8's benchmark, in the same run as the raw and typed round trips: the wall time of one
// closed-loop sample over DDS with the real cdlab-plant and cdlab-controller (svd) processes
// (lockstep: Profile k -> SVD step -> ActuatorCommand k -> limits, CVODE to t_{k+1} -> AppliedInput
// k), n = 45 (blown film) and n = 1000, plain and with DDS Security (--security: authenticated,
// every message encrypted; the identities made by `cdlab security init` in a temporary folder),
// and the wall time of a whole `cdlab run paper-5x5`.

#include <benchmark/benchmark.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/orchestrator/child_process.hpp"

namespace {

using namespace cdlab::dds;
using cdlab::orchestrator::ChildProcess;

constexpr int kLoopDomain = 203;
constexpr int kRunDomain = 204;
constexpr int kSecureLoopDomain = 205;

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

// A circulant plant with the blown-film parameters c_j = exp(-(j-1)^2/8) on n points and the
// exact model given (no bump tests), so the SVD controls every direction with a clear sign.
std::string scenario_text(int n, double duration = 100000.0) {
  Eigen::VectorXd c(7);
  for (int j = 0; j < 7; ++j) c(j) = std::exp(-(j * j) / 8.0);
  const Eigen::VectorXd gains = cdlab::core::circulant_gain_map(n, 7) * c;
  std::ostringstream s;
  s.precision(17);
  s << "[scenario]\nname = \"bench-" << n << "\"\n[plant]\nn = " << n << "\nparameters = [";
  for (int j = 0; j < 7; ++j) s << (j ? ", " : "") << c(j);
  s << "]\n[identification]\nmode = \"given\"\nparameters = [";
  for (int j = 0; j < 7; ++j) s << (j ? ", " : "") << c(j);
  s << "]\ngain_radius = [";
  for (Eigen::Index i = 0; i < gains.size(); ++i) s << (i ? ", " : "") << 0.1 * std::abs(gains(i));
  s << "]\n[disturbance]\nrho = 0.95\nsigma = 0.38\n[run]\nduration = " << duration << "\n"
    << "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n";
  return s.str();
}

struct Loop {
  std::vector<ChildProcess> children;
  std::unique_ptr<Participant> p;
  std::unique_ptr<Writer<cdlab_msg_Control>> control;
  std::unique_ptr<Subscription<cdlab_msg_Status>> status;
  std::unique_ptr<Subscription<cdlab_msg_AppliedInput>> applied;
  std::unique_ptr<WaitSet> ws;
  unsigned long long seq = 0;

  void send(cdlab_msg_ControlCommand cmd, const std::string& target, const std::string& toml) {
    Sample<cdlab_msg_Control> c;
    assign_string(c->run_id, "bench");
    c->seq = ++seq;
    c->command = cmd;
    assign_string(c->target, target);
    assign_string(c->scenario_toml, toml);
    c->seed = 1;
    assign_string(c->arm, "svd");
    assign_string(c->constraint_set, "CS-1");
    c->disturbance_on = true;
    control->write(c);
  }
  // Waits for a Status of `component` matching `pred`; false on timeout.
  template <class Pred>
  bool wait_status(const std::string& component, Pred pred, std::chrono::seconds timeout) {
    const cdlab_msg_Status& st = status->sample();
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      while (status->take())
        if (std::string(st.component ? st.component : "") == component && pred(st)) return true;
      dds_sleepfor(DDS_MSECS(5));
    }
    return false;
  }
  static bool fail(const char* why) {
    std::fprintf(stderr, "closed loop: %s\n", why);
    return false;
  }
  /// `security`: a `cdlab security init` directory, or empty for plain DDS.
  bool start(int n, const std::string& security = {}) {
    const std::string bin = cdlab::orchestrator::executable_dir();
    const int domain = security.empty() ? kLoopDomain : kSecureLoopDomain;
    for (const char* exe : {"cdlab-plant", "cdlab-identifier", "cdlab-controller"}) {
      std::vector<std::string> argv{bin + "/" + exe, "--domain", std::to_string(domain),
                                    "--partition", "bench-loop"};
      if (std::string(exe) == "cdlab-controller") argv.insert(argv.end(), {"--controller", "svd"});
      if (!security.empty()) argv.insert(argv.end(), {"--security", security});
      children.emplace_back(exe, argv, "/dev/null");
    }
    NetworkSettings net;
    net.security = security;
    net.role = "orchestrator";
    p = std::make_unique<Participant>(domain, "bench-loop", net);
    control = std::make_unique<Writer<cdlab_msg_Control>>(*p);
    status = std::make_unique<Subscription<cdlab_msg_Status>>(*p);
    applied = std::make_unique<Subscription<cdlab_msg_AppliedInput>>(*p);
    ws = std::make_unique<WaitSet>(*p);
    ws->attach(applied->condition(), 1);
    if (!control->wait_for_readers(3, std::chrono::seconds(20))) return fail("no Control reader");
    send(cdlab_msg_CONTROL_RESET, "*", scenario_text(n));
    {
      // The design of the given model arrives on ControllerDesign.
      Subscription<cdlab_msg_ControllerDesign> designs(*p);
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
      while (!designs.take()) {
        if (std::chrono::steady_clock::now() > deadline) return fail("no ControllerDesign");
        dds_sleepfor(DDS_MSECS(5));
      }
    }
    send(cdlab_msg_CONTROL_ACTIVATE, "svd", "");
    if (!wait_status(
            "svd",
            [&](const cdlab_msg_Status& s) {
              return s.kind == cdlab_msg_STATUS_READY && s.control_seq == seq;
            },
            std::chrono::seconds(20)))
      return fail("no READY to ACTIVATE from svd");
    send(cdlab_msg_CONTROL_START, "plant", "");
    return true;
  }
  // Blocks until the next AppliedInput (one closed-loop sample) arrives.
  void next() {
    for (;;) {
      if (applied->take()) return;
      ws->wait(std::chrono::seconds(10));
    }
  }
};

void BM_ClosedLoopSampleOverDds(benchmark::State& state) {
  Loop loop;
  if (!loop.start(static_cast<int>(state.range(0)))) {
    state.SkipWithError("components did not come up");
    return;
  }
  for (int i = 0; i < 20; ++i) loop.next();  // past the start-up transient of discovery
  for (auto _ : state) loop.next();
  state.counters["n"] = static_cast<double>(state.range(0));
}

// The same loop with --security on every process: authentication, access control and
// AES-GCM on every message (docs/SECURITY.md), beside the plain number above.
void BM_SecureClosedLoopSampleOverDds(benchmark::State& state) {
  const SecurityDir security;  // declared first: removed after the loop's processes are gone
  if (!security.ok) {
    state.SkipWithError("cdlab security init failed");
    return;
  }
  Loop loop;
  if (!loop.start(static_cast<int>(state.range(0)), security.path.string())) {
    state.SkipWithError("components did not come up");
    return;
  }
  for (int i = 0; i < 20; ++i) loop.next();  // past the start-up transient of discovery
  for (auto _ : state) loop.next();
  state.counters["n"] = static_cast<double>(state.range(0));
}

void BM_WholeRunPaper5x5(benchmark::State& state) {
  const std::string bin = cdlab::orchestrator::executable_dir();
  const auto out = std::filesystem::temp_directory_path() / "cdlab-bench-run";
  for (auto _ : state) {
    ChildProcess run("cdlab",
                     {bin + "/cdlab", "run", "paper-5x5", "--out", out.string(), "--domain",
                      std::to_string(kRunDomain)},
                     "/dev/null");
    const auto rc = run.wait(std::chrono::seconds(300));
    if (!rc || *rc != 0) {
      state.SkipWithError("cdlab run paper-5x5 failed");
      break;
    }
  }
  std::filesystem::remove_all(out);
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
  const std::string bin = cdlab::orchestrator::executable_dir();
  const auto dir =
      std::filesystem::temp_directory_path() / ("cdlab-bench-run-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto scenario = dir / "bench.toml";
  std::ofstream(scenario) << scenario_text(45, kDuration);
  std::optional<SecurityDir> security;
  if (secure) {
    security.emplace();
    if (!security->ok) {
      state.SkipWithError("cdlab security init failed");
      return;
    }
  }
  long long samples = 0;
  for (auto _ : state) {
    std::vector<std::string> argv{bin + "/cdlab",
                                  "run",
                                  scenario.string(),
                                  "--out",
                                  (dir / "run").string(),
                                  "--domain",
                                  std::to_string(kSecureLoopDomain + 1)};
    if (secure) argv.insert(argv.end(), {"--security", security->path.string()});
    ChildProcess run("cdlab", argv, (dir / "cdlab.log").string());
    const auto rc = run.wait(std::chrono::seconds(600));
    if (!rc || *rc != 0) {
      state.SkipWithError("cdlab run failed");
      break;
    }
    samples += record_samples(dir / "run" / "run.sqlite");
  }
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
