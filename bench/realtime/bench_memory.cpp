// The resident memory of every process of the closed loop (cdlab-plant,
// cdlab-identifier, cdlab-controller svd, and this process in the orchestrator's role) at
// n = 1000 in lockstep, after a warm-up and then at checkpoints up to --samples samples, and
// its growth: VmRSS (resident now) and VmHWM (the peak) from /proc/<pid>/status.
//
// Growth after the warm-up is what the issue asks to be zero; it is printed per process as
// the difference (last checkpoint - warm-up) and as the least-squares slope over the
// checkpoints, in KiB per 10^4 samples, with the samples actually run (the default is 10^5;
// at ~0.7 ms per sample that is ~75 s).
//
// RSS alone is a sawtooth, not a level: Cyclone DDS receives into 1 MiB buffers
// (Sizing/ReceiveBufferSize) that it fills sequentially whenever a message outlives its receive
// (discovery, asynchronous delivery) and replaces only when full, so each process touches the
// pages of its current buffer at the rate of that traffic (~6 KiB/s here, one buffer in
// 2-3 min) and drops them when the next one comes (bench/README.md). What tells a leak from that
// is the peak: the highest RSS read in the second half of the run against the highest in the
// first, equal once a buffer has cycled in the first half (a run of at least ~6 min). The
// readings, not VmHWM: the kernel updates the high-water mark lazily (measured: VmHWM fell
// below an RSS read earlier).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "loop_harness.hpp"

namespace {

using cdlab::bench::Loop;
using cdlab::bench::LoopSettings;

struct Memory {
  long rss_kib = -1, hwm_kib = -1;
};

/// VmRSS and VmHWM of `pid` ("self" for this process); -1 when the file cannot be read.
Memory read_memory(const std::string& pid) {
  std::ifstream f("/proc/" + pid + "/status");
  Memory m;
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0)
      m.rss_kib = std::stol(line.substr(6));
    else if (line.rfind("VmHWM:", 0) == 0)
      m.hwm_kib = std::stol(line.substr(6));
  }
  return m;
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

/// Slope of y against x by least squares.
double slope(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double d = n * sxx - sx * sx;
  return d == 0.0 ? 0.0 : (n * sxy - sx * sy) / d;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_memory: RSS of every closed-loop process over lockstep samples"};
  int n = 1000;
  unsigned long long samples = 100000;
  unsigned long long warmup = 500;
  unsigned long long every = 2000;
  double minutes = 0.0;
  int domain = 208;  // bench/dds uses 203-206, bench_realtime 207
  app.add_option("--n", n, "actuators (= measurement points)")
      ->check(CLI::Range(5, 100000))
      ->capture_default_str();
  app.add_option("--samples", samples, "samples after the warm-up")
      ->check(CLI::Range(1ULL, 10000000ULL))
      ->capture_default_str();
  app.add_option("--warmup", warmup, "samples before the first reading")
      ->check(CLI::Range(1ULL, 1000000ULL))
      ->capture_default_str();
  app.add_option("--every", every, "samples between readings")
      ->check(CLI::Range(1ULL, 10000000ULL))
      ->capture_default_str();
  app.add_option("--minutes", minutes,
                 "stop at the first reading after this many minutes of measuring (0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--domain", domain, "DDS domain id")
      ->check(CLI::Range(0, 230))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  std::printf(
      "bench_memory: n = %d lockstep, %llu warm-up samples, then %llu samples, a reading "
      "every %llu%s\n",
      n, warmup, samples, every, minutes > 0 ? " (time-capped)" : "");
  std::printf("load average at start: %s\n", load_average().c_str());
  std::fflush(stdout);

  LoopSettings settings;
  settings.n = n;
  settings.samples = warmup + samples;
  settings.domain = domain;
  settings.name = "bench-mem";
  Loop loop(settings);
  if (!loop.up()) return 1;

  std::vector<std::string> names, pids;
  for (auto& c : loop.children()) {
    names.push_back(c.name());
    pids.push_back(std::to_string(c.pid()));
  }
  names.push_back("bench (orchestrator role)");
  pids.push_back("self");

  std::vector<double> at;                     // samples after warm-up, per reading
  std::vector<std::vector<Memory>> readings;  // per reading, per process
  const auto read_all = [&](unsigned long long k) {
    std::vector<Memory> r;
    for (const auto& p : pids) r.push_back(read_memory(p));
    at.push_back(static_cast<double>(k));
    readings.push_back(std::move(r));
    std::printf("%9llu", k);
    for (const auto& m : readings.back()) std::printf("  %9ld %9ld", m.rss_kib, m.hwm_kib);
    std::printf("\n");
    std::fflush(stdout);
  };

  const std::string run = loop.run_id();
  unsigned long long next_k = 0;
  const unsigned long long total = warmup + samples;
  auto last_progress = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point measuring_since;
  dds_sample_info_t info;
  bool header = false;
  auto wall0 = std::chrono::steady_clock::now();
  while (next_k < total) {
    loop.sample_waitset().wait(std::chrono::milliseconds(100));
    while (loop.applied().take(info)) {
      if (!info.valid_data) continue;
      const cdlab_msg_AppliedInput& a = loop.applied().sample();
      if (cdlab::dds::text(a.run_id) != run || a.k < next_k) continue;
      if (a.command._length != static_cast<std::uint32_t>(n) ||
          cdlab::dds::text(a.controller_id) != loop.controller()) {
        loop.fail("sample " + std::to_string(a.k) + ": the plant applied no command of " +
                  loop.controller());
        return 1;
      }
      next_k = a.k + 1;
      last_progress = std::chrono::steady_clock::now();
    }
    while (loop.commands().take(info)) {
    }
    while (loop.profiles().take(info)) {
    }
    if (!header && next_k >= warmup) {
      header = true;
      const double s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      std::printf("warm-up done: %llu samples in %.1f s (%.1f ms per sample)\n", next_k, s,
                  1e3 * s / static_cast<double>(next_k));
      std::printf("%9s", "samples");
      for (const auto& nm : names) std::printf("  %19.19s", nm.c_str());
      std::printf("\n%9s", "");
      for (std::size_t i = 0; i < names.size(); ++i) std::printf("  %9s %9s", "RSS KiB", "HWM KiB");
      std::printf("\n");
      read_all(0);
      measuring_since = std::chrono::steady_clock::now();
    }
    if (header) {
      const unsigned long long after = next_k - warmup;
      if (after >= static_cast<unsigned long long>(at.back()) + every || next_k >= total) {
        read_all(after);
        if (minutes > 0 && std::chrono::steady_clock::now() - measuring_since >
                               std::chrono::duration<double, std::ratio<60>>(minutes))
          break;
      }
    }
    if (std::chrono::steady_clock::now() - last_progress > std::chrono::seconds(10)) {
      loop.fail("no AppliedInput " + std::to_string(next_k) + " within 10 s" +
                (loop.lost() ? "; " + *loop.lost() : std::string()));
      return 1;
    }
  }
  std::printf("load average at end:   %s\n", load_average().c_str());
  if (readings.size() < 2) {
    std::fprintf(stderr, "bench_memory: fewer than two readings\n");
    return 1;
  }
  const double ran = at.back();
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - measuring_since).count();
  std::printf(
      "\nmeasured %.0f samples after warm-up (of %llu asked) in %.1f s, %.1f ms per sample\n", ran,
      samples, s, 1e3 * s / std::max(1.0, ran));
  std::printf("%-28s %12s %12s %12s %18s %16s %17s %17s\n", "process", "RSS warm KiB",
              "RSS last KiB", "growth KiB", "slope KiB/1e4 smp", "HWM growth KiB",
              "peak 1st half KiB", "peak 2nd half KiB");
  for (std::size_t p = 0; p < names.size(); ++p) {
    std::vector<double> rss;
    for (const auto& r : readings) rss.push_back(static_cast<double>(r[p].rss_kib));
    const Memory& first = readings.front()[p];
    const Memory& last = readings.back()[p];
    long peak_first = -1, peak_second = -1;
    for (std::size_t i = 0; i < readings.size(); ++i) {
      long& peak = at[i] <= ran / 2 ? peak_first : peak_second;
      peak = std::max(peak, readings[i][p].rss_kib);
    }
    std::printf("%-28s %12ld %12ld %12ld %18.1f %16ld %17ld %17ld\n", names[p].c_str(),
                first.rss_kib, last.rss_kib, last.rss_kib - first.rss_kib, slope(at, rss) * 1e4,
                last.hwm_kib - first.hwm_kib, peak_first, peak_second);
  }
  return 0;
}
