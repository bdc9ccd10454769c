#pragma once
// The instants of each lockstep sample in one process, for bench_timeline (bench/README.md,
// "One sample, process by process"): a benchmarking aid that a node turns on only with
// `--timeline FILE` (cdlab-plant, cdlab-controller). Off, the node holds a null pointer and
// each hook is one branch on it.
//
// Instants are CLOCK_MONOTONIC in ns: one clock for every process on the host, so the records
// of the plant, the controller and the bench merge by sample number into one timeline. The
// records go into storage sized at construction (mark() never allocates and never blocks;
// past the capacity a record is counted as dropped, not stored) and are written once, at the
// node's exit, to the file the user named on the command line.
//
// File format (text, one record a line):
//   cdlab-timeline 1 <process> <records> <dropped>
//   <k> <event> <t_ns>
// in the order the records were marked; <event> is an event_name().

#include <time.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <istream>
#include <optional>
#include <ostream>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace cdlab::dds {

/// The instants of lockstep sample k, in the order of the loop (docs/PROTOCOL.md "Lockstep").
enum class TimelineEvent : std::uint8_t {
  profile_write,      ///< plant: dds_write of Profile k begins
  profile_written,    ///< plant: it returned
  controller_wake,    ///< controller: the wake-up (on_wake) in which it took Profile k
  profile_taken,      ///< controller: dds_take returned Profile k
  step_done,          ///< controller: its step for k is done (the command's dds_write begins)
  command_written,    ///< controller: dds_write of ActuatorCommand k returned
  plant_wake,         ///< plant: the wake-up (on_wake) in which it took command k
  command_taken,      ///< plant: dds_take returned command k
  limits_done,        ///< plant: the limits applied to command k
  applied_write,      ///< plant: dds_write of AppliedInput k begins
  applied_written,    ///< plant: it returned
  integrated,         ///< plant: integrated from t_k to t_k+1 (Profile k + 1 comes next)
  orchestrator_wake,  ///< orchestrator: the wake-up in which it took AppliedInput k
  applied_received,   ///< orchestrator: dds_take returned AppliedInput k
  profile_received,   ///< orchestrator: dds_take returned Profile k
};
inline constexpr std::size_t kTimelineEvents = 15;

inline constexpr std::array<std::string_view, kTimelineEvents> kTimelineEventNames{
    "profile_write",     "profile_written",  "controller_wake", "profile_taken",
    "step_done",         "command_written",  "plant_wake",      "command_taken",
    "limits_done",       "applied_write",    "applied_written", "integrated",
    "orchestrator_wake", "applied_received", "profile_received"};

inline std::string_view event_name(TimelineEvent e) {
  return kTimelineEventNames[static_cast<std::size_t>(e)];
}
inline std::optional<TimelineEvent> event_from_name(std::string_view name) {
  for (std::size_t i = 0; i < kTimelineEvents; ++i)
    if (kTimelineEventNames[i] == name) return static_cast<TimelineEvent>(i);
  return std::nullopt;
}

struct TimelineRecord {
  std::uint64_t k = 0;
  std::int64_t t_ns = 0;  ///< CLOCK_MONOTONIC
  TimelineEvent event = TimelineEvent::profile_write;
  friend bool operator==(const TimelineRecord&, const TimelineRecord&) = default;
};

/// Process names: a word of [a-z0-9_-], so the header line splits on spaces.
inline bool valid_timeline_process(std::string_view p) {
  if (p.empty() || p.size() > 64) return false;
  for (const char c : p)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-')) return false;
  return true;
}

class SampleTimeline {
 public:
  /// 2^18 records: the plant marks 8 a sample, so 32768 samples (6 MiB).
  static constexpr std::size_t kDefaultCapacity = std::size_t{1} << 18;
  static constexpr std::size_t kMaxCapacity = std::size_t{1} << 24;  ///< 384 MiB

  SampleTimeline(std::string process, std::size_t capacity = kDefaultCapacity)
      : process_(std::move(process)) {
    if (!valid_timeline_process(process_))
      throw std::invalid_argument("timeline process name must be 1-64 of [a-z0-9_-], got \"" +
                                  process_.substr(0, 64) + "\"");
    if (capacity < 1 || capacity > kMaxCapacity)
      throw std::invalid_argument("timeline capacity must be in 1.." +
                                  std::to_string(kMaxCapacity) + ", got " +
                                  std::to_string(capacity));
    // Value-initialised: the pages are touched now, not on the first marks of the loop.
    records_.resize(capacity);
  }

  /// CLOCK_MONOTONIC in ns (vDSO: no system call).
  static std::int64_t now() noexcept {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  }

  void mark(TimelineEvent e, std::uint64_t k) noexcept { mark_at(e, k, now()); }
  /// Records an instant taken earlier (the wake-up, before the sample's k was known).
  void mark_at(TimelineEvent e, std::uint64_t k, std::int64_t t_ns) noexcept {
    if (size_ == records_.size()) {
      ++dropped_;
      return;
    }
    records_[size_++] = TimelineRecord{k, t_ns, e};
  }

  const std::string& process() const { return process_; }
  std::size_t capacity() const { return records_.size(); }
  std::span<const TimelineRecord> records() const { return {records_.data(), size_}; }
  /// Records past the capacity (not stored).
  std::uint64_t dropped() const { return dropped_; }

  void write(std::ostream& out) const {
    out << "cdlab-timeline 1 " << process_ << ' ' << size_ << ' ' << dropped_ << '\n';
    for (const auto& r : records())
      out << r.k << ' ' << event_name(r.event) << ' ' << r.t_ns << '\n';
  }

 private:
  std::string process_;
  std::vector<TimelineRecord> records_;
  std::size_t size_ = 0;
  std::uint64_t dropped_ = 0;
};

/// A timeline file as read back.
struct TimelineFile {
  std::string process;
  std::uint64_t dropped = 0;
  std::vector<TimelineRecord> records;
};

/// Reads a file written by SampleTimeline::write. Throws std::runtime_error naming `origin`,
/// the line and the field that is wrong (never the line's text), for more than `max_records`
/// records, or when the count in the header does not match the records.
inline TimelineFile parse_timeline(std::istream& in, const std::string& origin,
                                   std::size_t max_records = SampleTimeline::kMaxCapacity) {
  constexpr std::size_t kMaxLine = 128;  // "<k> <event> <t_ns>" is at most 60 characters
  const auto bad = [&](std::size_t line, const std::string& what) {
    return std::runtime_error(origin + ": line " + std::to_string(line) + ": " + what);
  };
  const auto number = [&](std::string_view s, auto& v, std::size_t line, const char* field) {
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size() || s.empty())
      throw bad(line, std::string(field) + " is not a number in range");
  };
  const auto split = [](std::string_view s, std::array<std::string_view, 5>& f) {
    std::size_t n = 0;
    while (!s.empty()) {
      const auto sp = s.find(' ');
      if (n == f.size()) return n + 1;
      f[n++] = s.substr(0, sp);
      if (sp == std::string_view::npos) break;
      s.remove_prefix(sp + 1);
    }
    return n;
  };
  TimelineFile out;
  std::string line;
  line.reserve(kMaxLine);
  std::array<std::string_view, 5> f{};
  std::size_t lineno = 0;
  std::uint64_t expected = 0;
  const auto getline = [&]() -> bool {
    line.clear();
    char c;
    while (in.get(c)) {
      if (c == '\n') return true;
      if (line.size() >= kMaxLine)
        throw bad(lineno, "longer than " + std::to_string(kMaxLine) + " characters");
      line.push_back(c);
    }
    return !line.empty();
  };
  ++lineno;
  if (!getline()) throw std::runtime_error(origin + ": empty (no cdlab-timeline header)");
  if (split(line, f) != 5 || f[0] != "cdlab-timeline")
    throw bad(lineno, "not a cdlab-timeline header");
  if (f[1] != "1") throw bad(lineno, "unknown format version (this reader knows 1)");
  if (!valid_timeline_process(f[2])) throw bad(lineno, "process is not a word of [a-z0-9_-]");
  out.process = std::string(f[2]);
  number(f[3], expected, lineno, "the record count");
  number(f[4], out.dropped, lineno, "the dropped count");
  if (expected > max_records)
    throw bad(lineno, "holds " + std::to_string(expected) + " records, more than the " +
                          std::to_string(max_records) + " allowed");
  out.records.reserve(static_cast<std::size_t>(expected));
  for (;;) {
    ++lineno;
    if (!getline()) break;
    if (out.records.size() == expected)
      throw bad(lineno, "more records than the header's " + std::to_string(expected));
    if (split(line, f) != 3) throw bad(lineno, "not \"<k> <event> <t_ns>\"");
    TimelineRecord r;
    number(f[0], r.k, lineno, "k");
    const auto e = event_from_name(f[1]);
    if (!e) throw bad(lineno, "unknown event");
    r.event = *e;
    number(f[2], r.t_ns, lineno, "t_ns");
    out.records.push_back(r);
  }
  if (out.records.size() != expected)
    throw std::runtime_error(origin + ": " + std::to_string(out.records.size()) +
                             " records, the header says " + std::to_string(expected));
  return out;
}

/// `--timeline FILE` of a node: the file is created at start (so a path that cannot be
/// written is an option error before the node joins a run) and written once by flush().
class TimelineRecorder {
 public:
  TimelineRecorder(const std::string& path, std::string process,
                   std::size_t capacity = SampleTimeline::kDefaultCapacity)
      : path_(path), timeline_(std::move(process), capacity) {
    out_.open(path_, std::ios::out | std::ios::trunc);
    if (!out_)
      throw std::invalid_argument("--timeline " + path_ + ": cannot create the file (" +
                                  std::strerror(errno) + ")");
  }
  SampleTimeline& timeline() { return timeline_; }
  const std::string& path() const { return path_; }
  /// Writes the records; throws std::runtime_error naming the flag and the path on failure.
  void flush() {
    timeline_.write(out_);
    out_.close();
    if (!out_) throw std::runtime_error("--timeline " + path_ + ": writing the file failed");
  }

 private:
  std::string path_;
  SampleTimeline timeline_;
  std::ofstream out_;
};

}  // namespace cdlab::dds
