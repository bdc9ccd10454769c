// bench_timeline: where the microseconds of one lockstep sample go, process by process
// (bench/README.md "One sample, process by process").
//
// The closed loop of real processes (bench/common/loop_harness.hpp) with cdlab-plant and the
// arm's cdlab-controller (svd) started with --timeline FILE: each marks the instants of every
// sample (dds::SampleTimeline, CLOCK_MONOTONIC, one clock for all processes on this host) and
// writes them at its exit; this process, in the orchestrator's role, marks its own wake-ups and
// takes. The records are merged by sample number, and per step of the sample it prints p50,
// p90 and the mean of the interval in us. The steps on the loop's critical path telescope: their
// intervals add up to the sample period (profile_write k -> profile_write k + 1), exactly for the
// means; the side rows (a dds_write's own return, the orchestrator's receipt) overlap them.
//
// Then the same loop without --timeline (this process's instants only): the period the nodes'
// marks cost.

#include <unistd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "cdlab/dds/sample_timeline.hpp"
#include "loop_harness.hpp"

namespace {

using cdlab::bench::Loop;
using cdlab::bench::LoopSettings;
using cdlab::dds::SampleTimeline;
using cdlab::dds::TimelineEvent;
using cdlab::dds::TimelineFile;
using E = TimelineEvent;

constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::min();

double load_average() {
  double l = -1.0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &l) != 1) l = -1.0;
    std::fclose(f);
  }
  return l;
}

/// t[event][k]: the first instant of each event of each sample, from every process's records.
struct Merged {
  std::vector<std::vector<std::int64_t>> t;
  unsigned long long duplicates = 0, out_of_range = 0, dropped = 0;
  explicit Merged(std::size_t samples)
      : t(cdlab::dds::kTimelineEvents, std::vector<std::int64_t>(samples + 1, kNone)) {}
  void add(std::span<const cdlab::dds::TimelineRecord> records) {
    for (const auto& r : records) {
      auto& row = t[static_cast<std::size_t>(r.event)];
      if (r.k >= row.size()) {
        ++out_of_range;
        continue;
      }
      if (row[r.k] != kNone) {
        ++duplicates;
        continue;
      }
      row[r.k] = r.t_ns;
    }
  }
  std::int64_t at(E e, std::size_t k) const { return t[static_cast<std::size_t>(e)][k]; }
};

struct Stats {
  double p50 = 0, p90 = 0, mean = 0;
  std::size_t count = 0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const auto q = [&](double p) {
    return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
  };
  s.p50 = q(0.5);
  s.p90 = q(0.9);
  double sum = 0;
  for (const double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

void print_row(const char* what, const Stats& s) {
  std::printf("  %-64s %8.1f %8.1f %8.1f\n", what, s.p50, s.p90, s.mean);
}

struct Options {
  std::vector<int> n{45, 1000};
  unsigned long long samples = 5000;
  unsigned long long warmup = 200;
  int domain = 211;
  bool applied_only = false;
  bool compare_off = true;
  std::string dump;
};

/// One loop of `samples` samples after the warm-up: this process's instants (wake-up,
/// AppliedInput and Profile taken) into `own`. False with the loop's error printed when the
/// loop did not close.
bool drive(Loop& loop, SampleTimeline& own, unsigned long long total) {
  if (!loop.up()) return false;
  const unsigned n = static_cast<unsigned>(loop.scenario().plant.n);
  unsigned long long next = 0;
  auto last_progress = std::chrono::steady_clock::now();
  const bool profiles = loop.profiles_read();
  while (next < total) {
    loop.sample_waitset().wait(std::chrono::milliseconds(100));
    const std::int64_t woke = SampleTimeline::now();
    while (loop.applied().take()) {
      const cdlab_msg_AppliedInput& a = loop.applied().sample();
      const std::int64_t taken = SampleTimeline::now();
      if (cdlab::dds::text(a.run_id) != loop.run_id()) continue;
      constexpr unsigned kNotClosed = cdlab_msg_APPLIED_REJECTED | cdlab_msg_APPLIED_HELD_NO_OWNER |
                                      cdlab_msg_APPLIED_OPEN_LOOP;
      if (cdlab::dds::text(a.controller_id) != loop.controller() || (a.flags & kNotClosed) != 0 ||
          a.command._length != n)
        return loop.fail("sample " + std::to_string(a.k) + ": the plant applied no command of " +
                         loop.controller());
      own.mark_at(E::orchestrator_wake, a.k, woke);
      own.mark_at(E::applied_received, a.k, taken);
      next = std::max<unsigned long long>(next, a.k + 1);
      last_progress = std::chrono::steady_clock::now();
    }
    if (profiles)
      while (loop.profiles().take()) {
        const std::int64_t taken = SampleTimeline::now();
        if (cdlab::dds::text(loop.profiles().sample().run_id) == loop.run_id())
          own.mark_at(E::profile_received, loop.profiles().sample().k, taken);
      }
    if (std::chrono::steady_clock::now() - last_progress > std::chrono::seconds(10))
      return loop.fail("no AppliedInput " + std::to_string(next) + " within 10 s" +
                       (loop.lost() ? "; " + *loop.lost() : std::string()));
  }
  return true;
}

LoopSettings settings_for(const Options& o, int n) {
  LoopSettings s;
  s.n = n;
  s.samples = o.warmup + o.samples + 1;  // + 1: Profile k + 1 of the last measured sample
  s.domain = o.domain;
  s.name = "bench-timeline";
  s.read_profiles = !o.applied_only;
  s.read_commands = false;
  return s;
}

std::optional<TimelineFile> read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) {
    std::fprintf(stderr, "bench_timeline: %s was not written (did the node exit normally?)\n",
                 p.c_str());
    return std::nullopt;
  }
  try {
    return cdlab::dds::parse_timeline(in, p.string());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_timeline: %s\n", e.what());
    return std::nullopt;
  }
}

/// The orchestrator's period: consecutive AppliedInputs taken, over the measured samples.
Stats received_period(const Merged& m, const Options& o) {
  std::vector<double> v;
  for (auto k = o.warmup; k + 1 < o.warmup + o.samples; ++k) {
    const auto a = m.at(E::applied_received, k), b = m.at(E::applied_received, k + 1);
    if (a != kNone && b != kNone) v.push_back(static_cast<double>(b - a) * 1e-3);
  }
  return stats(std::move(v));
}

int run_n(const Options& o, int n) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("cdlab-bench-timeline-" + std::to_string(::getpid()) + "-" + std::to_string(n));
  std::filesystem::create_directories(dir);
  const auto plant_file = dir / "plant.timeline", ctrl_file = dir / "controller.timeline";
  const unsigned long long total = o.warmup + o.samples + 1;
  // 3 instants a sample in this process (wake, AppliedInput, Profile), and room for repeats.
  SampleTimeline own("orchestrator", static_cast<std::size_t>(4 * total + 64));
  LoopSettings s = settings_for(o, n);
  s.plant_args = {"--timeline", plant_file.string()};
  s.controller_args = {"--timeline", ctrl_file.string()};
  const double load0 = load_average();
  {
    Loop loop(s);
    if (!drive(loop, own, total)) return 1;
  }  // STOP, SHUTDOWN: the nodes write their timelines as they exit
  const auto plant = read_file(plant_file);
  const auto ctrl = read_file(ctrl_file);
  if (!plant || !ctrl) return 1;
  Merged m(static_cast<std::size_t>(total));
  m.add(plant->records);
  m.add(ctrl->records);
  m.add(own.records());
  m.dropped = plant->dropped + ctrl->dropped + own.dropped();

  // The loop's critical path, in order: each interval from the previous instant.
  struct Step {
    const char* what;
    E from, to;
    bool next_k = false;  // `to` is of sample k + 1
  };
  const Step chain[] = {
      {"plant -> controller: Profile k write begins -> controller awake", E::profile_write,
       E::controller_wake},
      {"controller: awake -> Profile k taken (take, deserialise)", E::controller_wake,
       E::profile_taken},
      {"controller: step (copy in, SVD step)", E::profile_taken, E::step_done},
      {"controller -> plant: command k write begins -> plant awake", E::step_done, E::plant_wake},
      {"plant: awake -> command k taken (take, deserialise)", E::plant_wake, E::command_taken},
      {"plant: limits", E::command_taken, E::limits_done},
      {"plant: AppliedInput k filled", E::limits_done, E::applied_write},
      {"plant: dds_write AppliedInput k (to the orchestrator)", E::applied_write,
       E::applied_written},
      {"plant: integration t_k -> t_k+1", E::applied_written, E::integrated},
      {"plant: Profile k+1 filled", E::integrated, E::profile_write, true},
  };
  const Step side[] = {
      {"plant: dds_write Profile k returns (serialise, send to readers)", E::profile_write,
       E::profile_written},
      {"controller: dds_write command k returns", E::step_done, E::command_written},
      {"orchestrator: AppliedInput k write begins -> taken", E::applied_write, E::applied_received},
      {"orchestrator: Profile k write begins -> taken", E::profile_write, E::profile_received},
      {"orchestrator: awake -> AppliedInput k taken", E::orchestrator_wake, E::applied_received},
  };
  constexpr std::size_t kChain = std::size(chain);
  std::vector<std::vector<double>> chain_us(kChain), side_us(std::size(side));
  std::vector<double> period_us;
  std::vector<std::string> dump_rows;
  unsigned long long incomplete = 0, no_wake_controller = 0, no_wake_plant = 0;
  for (auto k = o.warmup; k < o.warmup + o.samples; ++k) {
    // A wake-up stamp before the previous instant (the node took the sample in the wake-up
    // that began before it was sent: it did not sleep in between) counts as awake at the take.
    std::int64_t inst[kChain + 1];
    bool ok = true;
    inst[0] = m.at(E::profile_write, k);
    for (std::size_t i = 0; i < kChain; ++i) {
      std::int64_t t = m.at(chain[i].to, chain[i].next_k ? k + 1 : k);
      if (chain[i].to == E::controller_wake || chain[i].to == E::plant_wake) {
        const E taken = chain[i].to == E::controller_wake ? E::profile_taken : E::command_taken;
        if (t == kNone || t < inst[i]) {
          t = m.at(taken, k);
          ++(chain[i].to == E::controller_wake ? no_wake_controller : no_wake_plant);
        }
      }
      inst[i + 1] = t;
      if (t == kNone || inst[i] == kNone) ok = false;
    }
    if (!ok) {
      ++incomplete;
      continue;
    }
    for (std::size_t i = 0; i < kChain; ++i)
      chain_us[i].push_back(static_cast<double>(inst[i + 1] - inst[i]) * 1e-3);
    period_us.push_back(static_cast<double>(inst[kChain] - inst[0]) * 1e-3);
    for (std::size_t i = 0; i < std::size(side); ++i) {
      const auto a = m.at(side[i].from, k), b = m.at(side[i].to, k);
      if (a != kNone && b != kNone) side_us[i].push_back(static_cast<double>(b - a) * 1e-3);
    }
    if (!o.dump.empty()) {
      std::string row = std::to_string(n) + "," + std::to_string(k);
      for (std::size_t i = 0; i <= kChain; ++i) row += "," + std::to_string(inst[i] - inst[0]);
      dump_rows.push_back(std::move(row));
    }
  }
  const Stats recv_on = received_period(m, o);

  // The same loop without the nodes' marks.
  Stats recv_off;
  if (o.compare_off) {
    SampleTimeline own_off("orchestrator", static_cast<std::size_t>(4 * total + 64));
    Loop loop(settings_for(o, n));
    if (!drive(loop, own_off, total)) return 1;
    Merged off(static_cast<std::size_t>(total));
    off.add(own_off.records());
    recv_off = received_period(off, o);
  }
  const double load1 = load_average();

  std::printf(
      "\nn = %d: %llu samples after %llu of warm-up (%llu incomplete, %llu records "
      "dropped, %llu duplicates); the orchestrator's role reads %s\n",
      n, o.samples, o.warmup, incomplete, m.dropped, m.duplicates,
      o.applied_only ? "AppliedInput" : "Profile and AppliedInput (as cdlab run)");
  std::printf("  load average %.2f at start, %.2f at end\n", load0, load1);
  std::printf("  %-64s %8s %8s %8s\n", "step of sample k (us)", "p50", "p90", "mean");
  Stats sum{};
  for (std::size_t i = 0; i < kChain; ++i) {
    const Stats st = stats(chain_us[i]);
    sum.p50 += st.p50;
    sum.p90 += st.p90;
    sum.mean += st.mean;
    print_row(chain[i].what, st);
  }
  print_row("sum of the steps", sum);
  print_row("sample period: Profile k write begins -> Profile k+1 write begins", stats(period_us));
  print_row("sample period as the orchestrator takes AppliedInputs", recv_on);
  if (o.compare_off) print_row("the same without --timeline on the nodes", recv_off);
  std::printf("  overlapping the steps:\n");
  for (std::size_t i = 0; i < std::size(side); ++i) {
    if (side[i].to == E::profile_received && o.applied_only) continue;
    print_row(side[i].what, stats(side_us[i]));
  }
  const double measured = static_cast<double>(period_us.size());
  std::printf(
      "  taken without sleeping first (the wake-up counted as 0): controller %.1f%%, "
      "plant %.1f%%\n",
      measured > 0 ? 100.0 * static_cast<double>(no_wake_controller) / measured : 0.0,
      measured > 0 ? 100.0 * static_cast<double>(no_wake_plant) / measured : 0.0);
  if (!o.dump.empty()) {
    std::ofstream out(o.dump, std::ios::app);
    for (const auto& r : dump_rows) out << r << '\n';
    if (!out) {
      std::fprintf(stderr, "bench_timeline: --dump %s: writing failed\n", o.dump.c_str());
      return 1;
    }
  }
  std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "bench_timeline: the per-process timeline of one lockstep sample (bench/README.md); the "
      "real cdlab-plant and cdlab-controller (svd) run with --timeline"};
  Options o;
  app.add_option("--n", o.n, "profile points, one loop each")
      ->check(CLI::Range(5, 100000))
      ->capture_default_str();
  app.add_option("--samples", o.samples, "measured samples per loop")
      ->check(CLI::Range(1ULL, 30000ULL))
      ->capture_default_str();
  app.add_option("--warmup", o.warmup, "samples before the measured ones")
      ->check(CLI::Range(0ULL, 2000ULL))
      ->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id of the loop")
      ->check(CLI::Range(0, 230))
      ->capture_default_str();
  app.add_flag("--applied-only", o.applied_only,
               "this process reads AppliedInput only (as BM_ClosedLoopSampleOverDds), not "
               "Profile too (as cdlab run's orchestrator)");
  app.add_flag("!--no-compare", o.compare_off,
               "skip the second loop without --timeline on the nodes");
  app.add_option("--dump", o.dump,
                 "append one CSV row per sample: n, k, and the instants of the chain in ns "
                 "from Profile k's write");
  CLI11_PARSE(app, argc, argv);
  // The plant marks 8 instants a sample: the default capacity of its recorder bounds --samples
  // and --warmup.
  static_assert(SampleTimeline::kDefaultCapacity >= 8 * (30000 + 2000 + 1));

  // What one mark costs (two per interval edge at most): CLOCK_MONOTONIC through the vDSO.
  {
    SampleTimeline probe("probe", 1 << 16);
    const auto t0 = SampleTimeline::now();
    for (int i = 0; i < 1 << 16; ++i) probe.mark(E::integrated, static_cast<std::uint64_t>(i));
    const auto t1 = SampleTimeline::now();
    std::printf("one mark: %.1f ns (CLOCK_MONOTONIC read and store)\n",
                static_cast<double>(t1 - t0) / (1 << 16));
  }
  int rc = 0;
  for (const int n : o.n) rc = std::max(rc, run_n(o, n));
  return rc;
}
