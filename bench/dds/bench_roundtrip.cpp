// One Profile -> ActuatorCommand round trip through the typed DDS layer, beside the same
// round trip written directly against the Cyclone C API, n = 45 and n = 1000, in one run.
// The echo side runs in a child process (this executable with --echo), on loopback, so the
// numbers include the real RTPS path. Prints both and their ratio. closed_loop.cpp adds, in the
// same run, one closed-loop sample with the real plant and SVD processes and a whole run.

#include <benchmark/benchmark.h>
#include <dds/dds.h>

#include <charconv>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <system_error>

#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/process/child_process.hpp"
#include "domains.hpp"

namespace {

using namespace cdlab::dds;

// ---------------------------------------------------------------- typed layer
/// One end of the typed round trip: writes Out, takes In (which wakes `ws`).
template <class Out, class In>
struct TypedEnd {
  Participant p;
  Writer<Out> writer;
  Subscription<In> reader;
  WaitSet ws;
  Sample<Out> out;
  TypedEnd(int domain, std::int32_t strength)
      : p(domain, "bench"), writer(p, strength), reader(p), ws(p) {
    ws.attach(reader.condition(), 1);
    assign_string(out->run_id, "bench");
  }
};

/// The measuring side: Profile out, ActuatorCommand back.
using TypedSide = TypedEnd<cdlab_msg_Profile, cdlab_msg_ActuatorCommand>;

// An echo process exits after this long without a sample. Longer than any benchmark that runs
// between two round-trip repetitions (random interleaving puts the secure and whole-run ones,
// tens of seconds, between them; with 30 s the echoes had gone and the next round trip hung).
constexpr std::chrono::seconds kEchoIdle{600};

int typed_echo(int domain) {
  TypedEnd<cdlab_msg_ActuatorCommand, cdlab_msg_Profile> echo(domain, 1);
  const cdlab_msg_Profile& y = echo.reader.sample();
  cdlab_msg_ActuatorCommand& u = *echo.out;
  assign_string(u.controller_id, "echo");
  for (;;) {
    if (echo.ws.wait(kEchoIdle) == 0) return 0;
    while (echo.reader.take()) {
      u.k = y.k;
      assign(u.u, view(y.y));
      echo.writer.write(u);
    }
  }
}

// ---------------------------------------------------------------- raw C API
struct RawSide {
  dds_entity_t participant, pub, sub, tp, tc, writer, reader, rc, ws;
  cdlab_msg_Profile y;
  cdlab_msg_ActuatorCommand u;
  void* ubuf;
  explicit RawSide(int domain) {
    std::memset(&y, 0, sizeof y);
    std::memset(&u, 0, sizeof u);
    participant = check(dds_create_participant(domain, nullptr, nullptr), "participant");
    Qos part = partition_qos("bench");
    pub = check(dds_create_publisher(participant, part.get(), nullptr), "publisher");
    sub = check(dds_create_subscriber(participant, part.get(), nullptr), "subscriber");
    tp = check(dds_create_topic(participant, &cdlab_msg_Profile_desc, "cdlab_Profile",
                                topic_qos(TopicKind::profile).get(), nullptr),
               "topic");
    tc = check(
        dds_create_topic(participant, &cdlab_msg_ActuatorCommand_desc, "cdlab_ActuatorCommand",
                         topic_qos(TopicKind::command).get(), nullptr),
        "topic");
    writer =
        check(dds_create_writer(pub, tp, writer_qos(TopicKind::profile).get(), nullptr), "writer");
    reader =
        check(dds_create_reader(sub, tc, reader_qos(TopicKind::command).get(), nullptr), "reader");
    rc = check(dds_create_readcondition(reader, DDS_ANY_STATE), "readcondition");
    ws = check(dds_create_waitset(participant), "waitset");
    check(dds_waitset_attach(ws, rc, 1), "attach");
    y.run_id = dds_string_dup("bench");
    ubuf = &u;
  }
  ~RawSide() {
    dds_sample_free(&y, &cdlab_msg_Profile_desc, DDS_FREE_CONTENTS);
    dds_sample_free(&u, &cdlab_msg_ActuatorCommand_desc, DDS_FREE_CONTENTS);
    dds_delete(participant);
  }
};

int raw_echo(int domain) {
  const dds_entity_t participant = dds_create_participant(domain, nullptr, nullptr);
  Qos part = partition_qos("bench");
  const dds_entity_t pub = dds_create_publisher(participant, part.get(), nullptr);
  const dds_entity_t sub = dds_create_subscriber(participant, part.get(), nullptr);
  const dds_entity_t tp = dds_create_topic(participant, &cdlab_msg_Profile_desc, "cdlab_Profile",
                                           topic_qos(TopicKind::profile).get(), nullptr);
  const dds_entity_t tc =
      dds_create_topic(participant, &cdlab_msg_ActuatorCommand_desc, "cdlab_ActuatorCommand",
                       topic_qos(TopicKind::command).get(), nullptr);
  const dds_entity_t reader =
      dds_create_reader(sub, tp, reader_qos(TopicKind::profile).get(), nullptr);
  const dds_entity_t writer =
      dds_create_writer(pub, tc, writer_qos(TopicKind::command, 1).get(), nullptr);
  const dds_entity_t rc = dds_create_readcondition(reader, DDS_ANY_STATE);
  const dds_entity_t ws = dds_create_waitset(participant);
  if (participant < 0 || pub < 0 || sub < 0 || tp < 0 || tc < 0 || reader < 0 || writer < 0 ||
      rc < 0 || ws < 0 || dds_waitset_attach(ws, rc, 1) < 0)
    return 2;
  cdlab_msg_Profile y;
  cdlab_msg_ActuatorCommand u;
  std::memset(&y, 0, sizeof y);
  std::memset(&u, 0, sizeof u);
  u.run_id = dds_string_dup("bench");
  u.controller_id = dds_string_dup("echo");
  void* ybuf = &y;
  dds_sample_info_t info;
  for (;;) {
    if (dds_waitset_wait(ws, nullptr, 0, DDS_SECS(kEchoIdle.count())) == 0) return 0;
    while (dds_take(reader, &ybuf, &info, 1, 1) > 0) {
      if (!info.valid_data) continue;
      u.k = y.k;
      if (u.u._maximum < y.y._length) {
        dds_free(u.u._buffer);
        u.u._buffer = static_cast<double*>(dds_alloc(sizeof(double) * y.y._length));
        u.u._maximum = y.y._length;
        u.u._release = true;
      }
      std::memcpy(u.u._buffer, y.y._buffer, sizeof(double) * y.y._length);
      u.u._length = y.y._length;
      if (dds_write(writer, &u) < 0) return 3;
    }
  }
}

TypedSide* g_typed = nullptr;
RawSide* g_raw = nullptr;

void BM_TypedRoundTrip(benchmark::State& state) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  Eigen::VectorXd profile = Eigen::VectorXd::LinSpaced(n, 0.0, 1.0);
  Eigen::VectorXd command(n);
  auto& s = *g_typed;
  unsigned long long k = 1000000ull * static_cast<unsigned long long>(n);
  for (auto _ : state) {
    s.out->k = ++k;
    assign(s.out->y, profile);
    s.writer.write(s.out);
    for (bool got = false; !got;) {
      s.ws.wait(std::chrono::seconds(5));
      while (s.reader.take())
        if (s.reader.sample().k == k) got = true;
    }
    copy_to(s.reader.sample().u, command);
    benchmark::DoNotOptimize(command.data());
  }
}

void BM_RawRoundTrip(benchmark::State& state) {
  const auto n = static_cast<std::uint32_t>(state.range(0));
  auto& s = *g_raw;
  std::vector<double> profile(n, 0.5), command(n);
  s.y.y._buffer = static_cast<double*>(dds_alloc(sizeof(double) * n));
  s.y.y._maximum = n;
  s.y.y._release = true;
  unsigned long long k = 1000000ull * n;
  dds_sample_info_t info;
  for (auto _ : state) {
    s.y.k = ++k;
    std::memcpy(s.y.y._buffer, profile.data(), sizeof(double) * n);
    s.y.y._length = n;
    dds_write(s.writer, &s.y);
    for (bool got = false; !got;) {
      dds_waitset_wait(s.ws, nullptr, 0, DDS_SECS(5));
      while (dds_take(s.reader, &s.ubuf, &info, 1, 1) > 0)
        if (info.valid_data && s.u.k == k) got = true;
    }
    std::memcpy(command.data(), s.u.u._buffer, sizeof(double) * s.u.u._length);
    benchmark::DoNotOptimize(command.data());
  }
  dds_free(s.y.y._buffer);
  s.y.y._buffer = nullptr;
  s.y.y._maximum = 0;
}

// Repetitions alternate raw and typed runs in time; the ratio uses the medians, which are
// robust to other load on a 2-core machine.
void round_trip_runs(benchmark::internal::Benchmark* b) {
  b->Arg(45)->Arg(1000)->Unit(benchmark::kMicrosecond)->MinTime(0.3)->Repetitions(5);
  b->ReportAggregatesOnly(true);
}
BENCHMARK(BM_RawRoundTrip)->Apply(round_trip_runs);
BENCHMARK(BM_TypedRoundTrip)->Apply(round_trip_runs);

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs)
      if (r.aggregate_name == "median" || r.repetitions <= 1)
        if (!r.error_occurred) {
          const std::string name = r.run_name.function_name + "/" + r.run_name.args;
          times_[name] = r.GetAdjustedRealTime();
          for (const auto& [counter, value] : r.counters) counters_[name + ":" + counter] = value;
        }
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    for (const char* n : {"45", "1000"}) {
      const double raw = times_[std::string("BM_RawRoundTrip/") + n];
      const double typed = times_[std::string("BM_TypedRoundTrip/") + n];
      if (raw > 0)
        std::printf("round trip n=%-5s raw %8.1f us  typed %8.1f us  typed/raw %.3f (median)\n", n,
                    raw, typed, typed / raw);
      const double loop = counters_[std::string("BM_ClosedLoopSampleOverDds/") + n + ":median_us"];
      if (raw > 0 && loop > 0)
        std::printf("closed-loop sample n=%-5s %8.1f us over DDS (median) = %.1f raw round trips\n",
                    n, loop, loop / raw);
      const double plant = counters_[std::string("BM_InProcessSample/") + n + ":plant_us"];
      const double ctrl = counters_[std::string("BM_InProcessSample/") + n + ":controller_us"];
      if (raw > 0 && loop > 0 && plant > 0)
        std::printf(
            "  parts n=%-5s raw round trip %.1f + plant step %.1f + controller step %.1f = %.1f "
            "us; DDS sample / parts = %.2f (goal <= 1.5)\n",
            n, raw, plant, ctrl, raw + plant + ctrl, loop / (raw + plant + ctrl));
    }
  }

 private:
  std::map<std::string, double> times_;
  std::map<std::string, double> counters_;
};

}  // namespace

int main(int argc, char** argv) {
  const NetworkSettings loopback;  // "lo", unicast to 127.0.0.1
  // The echo child: --echo typed|raw DOMAIN (the domain its parent chose).
  if (argc == 4 && std::strcmp(argv[1], "--echo") == 0) {
    const bool typed = std::strcmp(argv[2], "typed") == 0;
    int domain = -1;
    const std::string_view d(argv[3]);
    const auto [end, ec] = std::from_chars(d.data(), d.data() + d.size(), domain);
    if (ec != std::errc() || end != d.data() + d.size() || domain < 0 || domain > 230) return 2;
    if (!typed) {
      // The raw side still needs the loopback configuration: create the domain with it.
      if (dds_create_domain(domain, loopback.cyclone_xml().c_str()) < 0) return 2;
      return raw_echo(domain);
    }
    return typed_echo(domain);
  }
  // Repetitions of raw and typed runs are interleaved in random order (unless the user says
  // otherwise), so load that comes and goes on a small machine hits both alike.
  std::vector<char*> args{argv[0]};
  std::string interleave = "--benchmark_enable_random_interleaving=true";
  bool user_set = false;
  auto& domains = cdlab::bench::roundtrip_domains();
  for (int i = 1; i < argc; ++i) {
    // --domain-base B (ours, not Google Benchmark's): domains.hpp.
    if (std::strcmp(argv[i], "--domain-base") == 0) {
      int base = -1;
      const std::string_view b(i + 1 < argc ? argv[i + 1] : "");
      const auto [end, ec] = std::from_chars(b.data(), b.data() + b.size(), base);
      if (ec != std::errc() || end != b.data() + b.size() || base < 0 || base > 227) {
        std::fprintf(stderr, "bench_dds_roundtrip: --domain-base must be in 0..227, got \"%s\"\n",
                     std::string(b.substr(0, 32)).c_str());
        return 2;
      }
      domains = cdlab::bench::RoundtripDomains::from_base(base);
      ++i;
      continue;
    }
    user_set |= std::strncmp(argv[i], "--benchmark_enable_random_interleaving", 38) == 0;
    args.push_back(argv[i]);
  }
  if (!user_set) args.push_back(interleave.data());
  int nargs = static_cast<int>(args.size());
  benchmark::Initialize(&nargs, args.data());
  const std::string exe = cdlab::orchestrator::executable_dir() + "/bench_dds_roundtrip";
  cdlab::orchestrator::ChildProcess typed_echo_proc(
      "typed echo", {exe, "--echo", "typed", std::to_string(domains.typed)});
  cdlab::orchestrator::ChildProcess raw_echo_proc(
      "raw echo", {exe, "--echo", "raw", std::to_string(domains.raw)});
  TypedSide typed(domains.typed, 0);
  if (dds_create_domain(domains.raw, loopback.cyclone_xml().c_str()) < 0) return 2;
  RawSide raw(domains.raw);
  g_typed = &typed;
  g_raw = &raw;
  // Wait for discovery in both directions before timing anything.
  while (typed.writer.matched_readers() < 1 || typed.reader.reader().matched_writers() < 1)
    dds_sleepfor(DDS_MSECS(10));
  dds_publication_matched_status_t pm;
  dds_subscription_matched_status_t sm;
  do {
    dds_sleepfor(DDS_MSECS(10));
    dds_get_publication_matched_status(raw.writer, &pm);
    dds_get_subscription_matched_status(raw.reader, &sm);
  } while (pm.current_count < 1 || sm.current_count < 1);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
