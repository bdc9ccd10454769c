// Real-time mode: the period jitter of the real plant (cdlab-plant --realtime
// --speed S) closed by the real SVD controller process over DDS on loopback, and the share of
// late samples. One run prints every figure.
//
// In real time the plant applies, at each wall tick j = 1, 2, ... (START + j * Ts / S on its
// steady clock), the latest command it holds: it writes AppliedInput j - 1, integrates to
// t_j and writes Profile j (plant/node/plant_node.cpp, paced_ticks). Instants are the DDS
// source timestamps of those writes: the writer's own clock (CLOCK_REALTIME) read inside
// dds_write in the plant process, so they carry no transport delay. The ideal tick of
// AppliedInput k is source(Profile 0) + (k + 1) * Ts / S (START publishes Profile 0 right after
// it sets the first tick); after a stall of more than 10 periods the plant resumes its pace
// from the stall's end, and the grid here re-anchors with it (counted). The arrival at this
// process (one more loopback hop) is reported apart.
//
// Definitions:
//   jitter_k      source(AppliedInput k) - ideal tick k+1 (>= 0 up to the few us between the
//                 plant's clock read at START and its write of Profile 0)
//   period_k      source(AppliedInput k) - source(AppliedInput k-1); "long" when > 1.5 Ts/S
//   late sample   AppliedInput k did not apply the controller's command k (the answer to
//                 Profile k): it held the input or applied an older command. Compared bit for
//                 bit (AppliedInput.command against ActuatorCommand k's u).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "loop_harness.hpp"

namespace {

using cdlab::bench::Loop;
using cdlab::bench::LoopSettings;

struct Series {
  std::vector<double> v;
  double q(double p) const {
    if (v.empty()) return 0.0;
    std::vector<double> s = v;
    const auto i = static_cast<std::size_t>(p * static_cast<double>(s.size() - 1) + 0.5);
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(i), s.end());
    return s[i];
  }
  double max() const { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }
  double min() const { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }
};

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

constexpr long long kNone = -1;

struct Record {
  long long applied_src = kNone, applied_recv = kNone, profile_src = kNone, command_src = kNone;
  std::uint64_t applied_hash = 0, command_hash = 0;
  bool applied_command = false;  // AppliedInput k carried a command (not a held input)
  bool has_command = false;
};

/// The floor of the plant's jitter without the plant: the pacing of paced_ticks() (wait on a
/// DDS wait set until the next tick of a steady clock, next += period) in this process, on a
/// wait set with nothing attached, for `ticks` ticks. Prints how late each wake-up is.
/// The same pacing with std::this_thread::sleep_until (clock_nanosleep), for comparison.
void probe_sleep(double period_ns, unsigned long long ticks) {
  using Clock = std::chrono::steady_clock;
  const auto period = std::chrono::nanoseconds(static_cast<long long>(period_ns));
  Series late;
  late.v.reserve(ticks);
  auto next = Clock::now() + period;
  while (late.v.size() < ticks) {
    std::this_thread::sleep_until(next);
    late.v.push_back(std::chrono::duration<double, std::micro>(Clock::now() - next).count());
    next += period;
  }
  std::printf(
      "sleep_until probe (%llu ticks): wake-up after the tick, us: p50 %.1f  p99 %.1f  "
      "max %.1f\n",
      ticks, late.q(0.5), late.q(0.99), late.max());
}

int probe_waitset(int domain, double period_ns, unsigned long long ticks) {
  cdlab::dds::NetworkSettings net;
  cdlab::dds::Participant participant(domain, "bench-rt-probe", net);
  cdlab::dds::WaitSet ws(participant);
  using Clock = std::chrono::steady_clock;
  const auto period = std::chrono::nanoseconds(static_cast<long long>(period_ns));
  Series late;
  late.v.reserve(ticks);
  unsigned long long spins = 0;
  auto next = Clock::now() + period;
  while (late.v.size() < ticks) {
    const auto budget = std::max<std::chrono::nanoseconds>(next - Clock::now(), {});
    ws.wait(budget);
    const auto now = Clock::now();
    if (now < next) {
      ++spins;  // woke early: the plant would wait again with the rest of the budget
      continue;
    }
    late.v.push_back(std::chrono::duration<double, std::micro>(now - next).count());
    next += period;
  }
  std::printf(
      "wait-set probe (%llu ticks of %.3f ms, no DDS traffic): wake-up after the tick, "
      "us: p50 %.1f  p99 %.1f  max %.1f; early wake-ups %llu\n",
      ticks, period_ns * 1e-6, late.q(0.5), late.q(0.99), late.max(), spins);
  return 0;
}

long long now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_realtime: real-time plant + SVD controller over DDS, period jitter"};
  int n = 45;
  unsigned long long samples = 10000;
  unsigned long long warmup = 100;
  double sample_time = 0.1;
  double speed = 10.0;
  int domain = 207;  // bench/dds uses 203-206
  app.add_option("--n", n, "actuators (= measurement points)")
      ->check(CLI::Range(5, 100000))
      ->capture_default_str();
  app.add_option("--samples", samples, "samples measured (after the warm-up)")
      ->check(CLI::Range(1ULL, 10000000ULL))
      ->capture_default_str();
  app.add_option("--warmup", warmup, "samples run before the measured ones")
      ->check(CLI::Range(0ULL, 100000ULL))
      ->capture_default_str();
  app.add_option("--sample-time", sample_time, "plant.sample_time Ts (time units)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--speed", speed, "cdlab-plant --speed: one sample per Ts/speed s of wall time")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  std::string dump;
  app.add_option("--dump", dump,
                 "write k and the instants of every sample (ns since the epoch) to this CSV file");
  unsigned long long probe = 0;
  app.add_option("--probe-waitset", probe,
                 "instead: time N ticks of the plant's pacing on an empty DDS wait set")
      ->check(CLI::Range(1ULL, 1000000ULL));
  app.add_option("--domain", domain, "DDS domain id")
      ->check(CLI::Range(0, 230))
      ->capture_default_str();
  int rt_priority = 0;
  app.add_option("--rt-priority", rt_priority,
                 "start the plant with --rt-priority P (SCHED_FIFO, memory locked)")
      ->check(CLI::Range(1, 99));
  CLI11_PARSE(app, argc, argv);
  if (probe > 0) {
    std::printf("load average: %s\n", load_average().c_str());
    const int rc = probe_waitset(domain, sample_time / speed * 1e9, probe);
    probe_sleep(sample_time / speed * 1e9, probe);
    std::printf("load average: %s\n", load_average().c_str());
    return rc;
  }

  const unsigned long long total = warmup + samples;
  const double period_ns = sample_time / speed * 1e9;
  std::printf(
      "bench_realtime: n = %d, Ts = %g, speed %g -> wall period %.3f ms, %llu samples "
      "(+%llu warm-up)\n",
      n, sample_time, speed, period_ns * 1e-6, samples, warmup);
  std::printf("load average at start: %s\n", load_average().c_str());
  std::fflush(stdout);

  LoopSettings settings;
  settings.n = n;
  settings.sample_time = sample_time;
  settings.samples = total;
  settings.domain = domain;
  std::ostringstream sp;
  sp.precision(17);
  sp << speed;
  settings.plant_args = {"--realtime", "--speed", sp.str()};
  if (rt_priority > 0) {
    settings.plant_args.push_back("--rt-priority");
    settings.plant_args.push_back(std::to_string(rt_priority));
    std::printf("plant: SCHED_FIFO priority %d, memory locked\n", rt_priority);
  }
  settings.name = "bench-rt";
  std::vector<Record> rec(total);
  Loop loop(settings);
  if (!loop.up()) return 1;

  // Everything arrives through the three readers; nothing is sized in this loop.
  unsigned long long applied_seen = 0;
  const auto give_up = std::chrono::seconds(10);  // no AppliedInput for this long: not running
  auto last_progress = std::chrono::steady_clock::now();
  dds_sample_info_t info;
  const std::string run = loop.run_id();
  const std::string ctrl = loop.controller();
  while (applied_seen < total) {
    loop.sample_waitset().wait(std::chrono::milliseconds(100));
    const long long recv = now_ns();
    while (loop.applied().take(info)) {
      if (!info.valid_data) continue;
      const cdlab_msg_AppliedInput& a = loop.applied().sample();
      if (cdlab::dds::text(a.run_id) != run || a.k >= total) continue;
      Record& r = rec[a.k];
      r.applied_src = info.source_timestamp;
      r.applied_recv = recv;
      r.applied_command = a.command._length > 0;
      r.applied_hash = cdlab::bench::hash_values(a.command._buffer, a.command._length);
      ++applied_seen;
      last_progress = std::chrono::steady_clock::now();
    }
    while (loop.commands().take(info)) {
      if (!info.valid_data) continue;
      const cdlab_msg_ActuatorCommand& c = loop.commands().sample();
      if (cdlab::dds::text(c.run_id) != run || cdlab::dds::text(c.controller_id) != ctrl ||
          c.k >= total)
        continue;
      Record& r = rec[c.k];
      r.command_src = info.source_timestamp;
      r.has_command = true;
      r.command_hash = cdlab::bench::hash_values(c.u._buffer, c.u._length);
    }
    while (loop.profiles().take(info)) {
      if (!info.valid_data) continue;
      const cdlab_msg_Profile& p = loop.profiles().sample();
      if (cdlab::dds::text(p.run_id) != run || p.k >= total) continue;
      if (rec[p.k].profile_src == kNone) rec[p.k].profile_src = info.source_timestamp;
    }
    if (std::chrono::steady_clock::now() - last_progress > give_up) {
      loop.fail("no AppliedInput for 10 s after " + std::to_string(applied_seen) + " samples" +
                (loop.lost() ? "; " + *loop.lost() : std::string()));
      return 1;
    }
  }
  std::printf("load average at end:   %s\n", load_average().c_str());

  if (!dump.empty()) {
    std::ofstream out(dump);
    out << "k,profile_src_ns,command_src_ns,applied_src_ns,applied_arrival_ns,on_time\n";
    for (unsigned long long k = 0; k < total; ++k) {
      const Record& r = rec[k];
      out << k << ',' << r.profile_src << ',' << r.command_src << ',' << r.applied_src << ','
          << r.applied_recv << ','
          << (r.has_command && r.applied_command && r.applied_hash == r.command_hash) << '\n';
    }
    if (!out) std::fprintf(stderr, "bench_realtime: --dump: cannot write %s\n", dump.c_str());
  }
  if (rec[0].profile_src == kNone) {
    std::fprintf(stderr, "bench_realtime: Profile 0 never arrived: no anchor for the ticks\n");
    return 1;
  }
  const double s0 = static_cast<double>(rec[0].profile_src);
  Series jitter, period_dev, hop, turnaround, slack;
  unsigned long long long_periods = 0, missing = 0, late = 0, held = 0, older = 0, unseen = 0;
  // The ideal grid is the plant's: tick j of AppliedInput k = anchor + (k + 1 - anchor_k) Ts/S.
  // After a stall of more than 10 periods the plant resumes its pace from now instead of
  // racing to catch up (paced_ticks: next tick = now + period, now read right after it wrote
  // Profile k+1); the grid here re-anchors the same way, on source(Profile k+1), and counts it.
  double anchor = s0;
  unsigned long long anchor_k = 0, rebased = 0;
  // Least-squares line of the AppliedInput instants (minus the re-anchoring shifts) against k:
  // its slope is the period the plant kept against CLOCK_REALTIME (which NTP may slew).
  double sk = 0, st = 0, skk = 0, skt = 0, cnt = 0;
  for (unsigned long long k = 0; k < total; ++k) {
    const Record& r = rec[k];
    const double ideal = anchor + static_cast<double>(k + 1 - anchor_k) * period_ns;
    const double shift = anchor - (s0 + static_cast<double>(anchor_k) * period_ns);
    if (r.applied_src != kNone && k + 1 < total && rec[k + 1].profile_src != kNone &&
        static_cast<double>(rec[k + 1].profile_src) - (ideal + period_ns) > 10.0 * period_ns) {
      anchor = static_cast<double>(rec[k + 1].profile_src);
      anchor_k = k + 1;
      if (k >= warmup) ++rebased;
    }
    if (k < warmup) continue;
    if (r.applied_src == kNone) {
      ++missing;
      continue;
    }
    const double kk = static_cast<double>(k + 1);
    jitter.v.push_back((static_cast<double>(r.applied_src) - ideal) * 1e-3);
    const double ta = static_cast<double>(r.applied_src) - s0 - shift;
    sk += kk;
    st += ta;
    skk += kk * kk;
    skt += kk * ta;
    cnt += 1;
    hop.v.push_back(static_cast<double>(r.applied_recv - r.applied_src) * 1e-3);
    if (k > 0 && rec[k - 1].applied_src != kNone) {
      const double p = static_cast<double>(r.applied_src - rec[k - 1].applied_src);
      period_dev.v.push_back((p - period_ns) * 1e-3);
      if (p > 1.5 * period_ns) ++long_periods;
    }
    if (r.has_command && r.profile_src != kNone) {
      turnaround.v.push_back(static_cast<double>(r.command_src - r.profile_src) * 1e-3);
      slack.v.push_back((ideal - static_cast<double>(r.command_src)) * 1e-3);
    }
    const bool on_time = r.has_command && r.applied_command && r.applied_hash == r.command_hash;
    if (!on_time) {
      ++late;
      if (!r.applied_command)
        ++held;
      else if (!r.has_command)
        ++unseen;  // the plant applied a command this process never received: unverified
      else
        ++older;
    }
  }
  const double measured = static_cast<double>(samples - missing);
  const double slope = (cnt * skt - sk * st) / (cnt * skk - sk * sk);
  std::printf("\nperiod: ideal %.3f ms, kept %.6f ms (least squares; %+.1f ppm)\n",
              period_ns * 1e-6, slope * 1e-6, (slope / period_ns - 1.0) * 1e6);
  std::printf(
      "jitter (AppliedInput source time - ideal tick), us: p50 %.1f  p99 %.1f  max %.1f"
      "  (min %.1f)\n",
      jitter.q(0.5), jitter.q(0.99), jitter.max(), jitter.min());
  std::printf("period - ideal, us: p1 %.1f  p50 %.1f  p99 %.1f  max %.1f\n", period_dev.q(0.01),
              period_dev.q(0.5), period_dev.q(0.99), period_dev.max());
  std::printf("long periods (> 1.5 x %.1f ms): %llu of %zu (%.3f %%)\n", period_ns * 1e-6,
              long_periods, period_dev.v.size(),
              100.0 * static_cast<double>(long_periods) /
                  std::max<double>(1.0, static_cast<double>(period_dev.v.size())));
  std::printf(
      "late samples (command k not applied at tick k+1): %llu of %.0f (%.3f %%): held input %llu, "
      "an older command %llu, a command this process never received (unverified) %llu\n",
      late, measured, 100.0 * static_cast<double>(late) / std::max(1.0, measured), held, older,
      unseen);
  std::printf(
      "controller turnaround (source(command k) - source(Profile k)), us: p50 %.1f  p99 "
      "%.1f  max %.1f\n",
      turnaround.q(0.5), turnaround.q(0.99), turnaround.max());
  std::printf("slack (ideal tick k+1 - source(command k)), us: min %.1f  p1 %.1f  p50 %.1f\n",
              slack.min(), slack.q(0.01), slack.q(0.5));
  std::printf(
      "one more hop (arrival here - source(AppliedInput)), us: p50 %.1f  p99 %.1f  max "
      "%.1f\n",
      hop.q(0.5), hop.q(0.99), hop.max());
  std::printf(
      "stalls of more than 10 periods (the plant resumed its pace, the grid re-anchored): "
      "%llu\n",
      rebased);
  if (missing > 0) std::printf("AppliedInput samples that never arrived here: %llu\n", missing);
  std::printf("goal p99 <= 1 ms: %s\n", jitter.q(0.99) <= 1000.0 ? "met" : "NOT met");
  return 0;
}
