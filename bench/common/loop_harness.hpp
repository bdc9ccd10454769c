#pragma once
// The closed loop of real cdlab-plant, cdlab-identifier and cdlab-controller (svd) processes,
// brought up as `cdlab run` drives an arm (docs/PROTOCOL.md "Phases of a run";
// orchestrator/run/src/phase_runner.cpp): the components started from the orchestrator's
// launch_plan (--parent-pid, the run's DDS options, pinned to loopback by the default
// NetworkSettings), a run id and a partition of its own per start (the processes of an earlier
// start can never answer this one's Controls), every component's Status before the first
// Control, RESET for identification (mode "given": the model at once), every ControllerDesign,
// RESET for the arm, ACTIVATE svd at 0, START of the plant until the arm's last sample, each
// Control answered READY by everyone it addresses. This process plays the orchestrator; what
// it leaves out is the run record, its own Status and the check for another run on the
// partition.
//
// Shared by every benchmark of the loop of processes: bench_dds_roundtrip's closed-loop
// sample (plain and with DDS Security), bench_timeline, bench_realtime (the plant started
// with --realtime --speed S) and bench_memory. The scenario is a circulant with the
// blown-film parameters and the exact model given, so the SVD controls every direction.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/component.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "cdlab/process/child_process.hpp"
#include "cdlab/run/components.hpp"

namespace cdlab::bench {

struct LoopSettings {
  int n = 45;
  double sample_time = 0.1;                  ///< plant.sample_time, time units
  unsigned long long samples = 0;            ///< the arm's samples (START until_sample)
  int domain = 207;                          // 0..230 (cdlab::dds::Participant)
  std::vector<std::string> plant_args;       ///< appended to cdlab-plant's argv (e.g. --realtime)
  std::vector<std::string> controller_args;  ///< appended to the arm's controller's argv
  std::string name = "bench";                ///< prefix of the partition, run id and log folder
  std::string security;  ///< a `cdlab security init` directory; empty: plain DDS
  // The sample readers of this process besides AppliedInput. The orchestrator's sample joiner
  // reads Profile and AppliedInput; every reader is one more send per sample for the plant.
  bool read_profiles = true;
  bool read_commands = true;

  void validate() const {
    if (n < 5 || n > 100000)
      throw std::invalid_argument("n must be in 5..100000, got " + std::to_string(n));
    if (!(sample_time > 0.0)) throw std::invalid_argument("sample_time must be > 0");
    if (samples < 1) throw std::invalid_argument("samples must be >= 1");
  }
};

inline std::string scenario_text(const LoopSettings& s) {
  Eigen::VectorXd c(7);
  for (int j = 0; j < 7; ++j) c(j) = std::exp(-(j * j) / 8.0);
  const Eigen::VectorXd gains = core::circulant_gain_map(s.n, 7) * c;
  std::ostringstream o;
  o.precision(17);
  o << "[scenario]\nname = \"" << s.name << "-" << s.n << "\"\n[plant]\nn = " << s.n
    << "\nsample_time = " << s.sample_time << "\nparameters = [";
  for (int j = 0; j < 7; ++j) o << (j ? ", " : "") << c(j);
  o << "]\n[identification]\nmode = \"given\"\nparameters = [";
  for (int j = 0; j < 7; ++j) o << (j ? ", " : "") << c(j);
  o << "]\ngain_radius = [";
  for (Eigen::Index i = 0; i < gains.size(); ++i) o << (i ? ", " : "") << 0.1 * std::abs(gains(i));
  o << "]\n[disturbance]\nrho = 0.95\nsigma = 0.38\n[run]\nduration = "
    << static_cast<double>(s.samples) * s.sample_time << "\n"
    << "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n";
  return o.str();
}

/// Whole-sample sources of the bench: AppliedInput and ActuatorCommand, each with its
/// dds_sample_info_t (source_timestamp: the writer's clock at its dds_write).
class Loop {
 public:
  static constexpr std::uint64_t kSeed = 1;

  explicit Loop(LoopSettings settings)
      : settings_((settings.validate(), std::move(settings))),
        tag_(std::to_string(::getpid()) + "-" + std::to_string(++starts_)),
        run_id_(settings_.name + "-" + std::to_string(settings_.n) + "-" + tag_),
        logs_(std::filesystem::temp_directory_path() / ("cdlab-" + settings_.name + "-" + tag_)),
        scenario_(config::parse_scenario(scenario_text(settings_), "<bench>")),
        arm_(scenario_.run.arms.at(0)) {
    dds_.domain = settings_.domain;
    dds_.partition = settings_.name + "-" + tag_;
    dds_.network.role = "orchestrator";
    dds_.network.security = settings_.security;
    try {
      bring_up();
      up_ = true;
    } catch (const std::exception& e) {
      fail(e.what());
    }
  }

  ~Loop() {
    if (participant_ && control_) {
      try {
        const auto stop = send(cdlab_msg_CONTROL_STOP, "*");
        (void)await(stop, components_, std::chrono::seconds(2));
        send(cdlab_msg_CONTROL_SHUTDOWN, "*");
      } catch (const std::exception&) {
        // Best effort: ~ChildProcess terminates whatever is left.
      }
    }
    for (auto& c : children_)
      if (!c.wait(std::chrono::seconds(5))) c.stop();
    if (error_.empty()) std::filesystem::remove_all(logs_);
  }

  Loop(const Loop&) = delete;
  Loop& operator=(const Loop&) = delete;

  bool up() const { return up_; }
  const std::string& error() const { return error_; }
  const std::string& run_id() const { return run_id_; }
  const std::string& controller() const { return arm_.controller; }
  unsigned long long samples() const { return samples_; }
  const config::Scenario& scenario() const { return scenario_; }
  std::vector<orchestrator::ChildProcess>& children() { return children_; }
  dds::Subscription<cdlab_msg_AppliedInput>& applied() { return *applied_; }
  /// Only with settings.read_commands (else std::logic_error).
  dds::Subscription<cdlab_msg_ActuatorCommand>& commands() { return *present(commands_); }
  bool profiles_read() const { return profiles_ != nullptr; }
  /// Only with settings.read_profiles (else std::logic_error).
  dds::Subscription<cdlab_msg_Profile>& profiles() { return *present(profiles_); }
  /// Wakes when AppliedInput, ActuatorCommand or Profile (those read) holds samples (take
  /// them all: a read condition stays triggered while its reader holds samples).
  dds::WaitSet& sample_waitset() { return *sample_ws_; }

  /// Records `why` (the first one wins) with where the component logs are kept; false.
  bool fail(const std::string& why) {
    if (error_.empty()) {
      error_ = why + " (component logs: " + logs_.string() + ")";
      std::fprintf(stderr, "%s: %s\n", settings_.name.c_str(), error_.c_str());
    }
    return false;
  }

  /// A child that exited, named with its exit code; nullopt while all run.
  std::optional<std::string> lost() {
    for (auto& c : children_)
      if (!c.running())
        return "component " + c.name() + " exited (code " +
               std::to_string(c.exit_code().value_or(-1)) + ")";
    return std::nullopt;
  }

 private:
  struct Reply {
    bool ready = false;
    std::string detail;
  };

  template <class P>
  static P& present(P& p) {
    if (!p) throw std::logic_error("this loop was set up without that reader (LoopSettings)");
    return p;
  }

  unsigned long long send(cdlab_msg_ControlCommand verb, const std::string& target,
                          const plant::ArmSetup* setup = nullptr, unsigned long long at_sample = 0,
                          unsigned long long until_sample = 0) {
    cdlab_msg_Control& c = *control_out_;
    dds::assign_string(c.run_id, run_id_);
    c.seq = ++seq_;
    c.command = verb;
    dds::assign_string(c.target, target);
    dds::assign_string(c.scenario_toml, verb == cdlab_msg_CONTROL_RESET ? scenario_.source : "");
    c.seed = kSeed;
    dds::assign_string(c.arm, setup ? setup->arm : "");
    dds::assign_string(c.constraint_set, setup ? setup->constraint_set : "");
    c.disturbance_on = setup && setup->disturbance_on;
    c.noise_on = setup && setup->noise_on;
    c.at_sample = at_sample;
    c.until_sample = until_sample;
    dds::assign_string(c.controller, "");
    control_->write(control_out_);
    return c.seq;
  }

  void pump(std::chrono::milliseconds wait) {
    ws_->wait(wait);
    while (status_->take()) {
      const cdlab_msg_Status& st = status_->sample();
      const std::string component(dds::text(st.component_id));
      if (first_seen_.count(component) == 0)
        first_seen_[component] = std::chrono::steady_clock::now();
      if (dds::text(st.run_id) != run_id_) continue;
      if ((st.kind == cdlab_msg_STATUS_READY || st.kind == cdlab_msg_STATUS_FAULT) &&
          st.control_seq > 0)
        replies_[{component, st.control_seq}] = {st.kind == cdlab_msg_STATUS_READY,
                                                 std::string(dds::text(st.detail))};
      else if (st.kind == cdlab_msg_STATUS_FAULT)
        faults_.emplace(component, std::string(dds::text(st.detail)));
      else if (st.kind == cdlab_msg_STATUS_DONE)
        done_.insert(component);
    }
    while (models_->take())
      if (dds::text(models_->sample().run_id) == run_id_)
        model_version_ = std::max(model_version_, models_->sample().version);
    while (designs_->take()) {
      const cdlab_msg_ControllerDesign& d = designs_->sample();
      if (dds::text(d.run_id) != run_id_) continue;
      auto& v = design_version_[std::string(dds::text(d.component_id))];
      v = std::max(v, d.model_version);
    }
    if (const auto gone = lost()) throw std::runtime_error(*gone);
  }

  std::vector<std::string> await(unsigned long long seq, const std::vector<std::string>& who,
                                 std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      std::vector<std::string> missing;
      for (const auto& c : who) {
        const auto it = replies_.find({c, seq});
        if (it == replies_.end())
          missing.push_back(c);
        else if (!it->second.ready)
          throw std::runtime_error("component " + c + " refused Control " + std::to_string(seq) +
                                   ": " + it->second.detail);
      }
      if (missing.empty() || std::chrono::steady_clock::now() >= deadline) return missing;
      pump(std::chrono::milliseconds(20));
    }
  }

  void call(const std::string& what, const std::vector<std::string>& who,
            cdlab_msg_ControlCommand verb, const std::string& target,
            const plant::ArmSetup* setup = nullptr, unsigned long long at_sample = 0,
            unsigned long long until_sample = 0) {
    const auto missing =
        await(send(verb, target, setup, at_sample, until_sample), who, kAnswerTimeout);
    if (!missing.empty()) {
      std::string names;
      for (const auto& m : missing) names += (names.empty() ? "" : ", ") + m;
      throw std::runtime_error("no answer to " + what + " from " + names);
    }
  }

  template <class Done>
  void wait_until(Done done, std::chrono::milliseconds timeout, const std::string& what) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!done()) {
      if (std::chrono::steady_clock::now() >= deadline) throw std::runtime_error(what);
      pump(std::chrono::milliseconds(20));
    }
  }

  void bring_up() {
    using namespace std::chrono;
    components_ = orchestrator::run_components(scenario_);
    samples_ = static_cast<unsigned long long>(config::arm_samples(scenario_));
    participant_ = std::make_unique<dds::Participant>(dds_.domain, dds_.partition, dds_.network);
    control_ = std::make_unique<dds::Writer<cdlab_msg_Control>>(*participant_);
    status_ = std::make_unique<dds::Subscription<cdlab_msg_Status>>(*participant_);
    models_ = std::make_unique<dds::Subscription<cdlab_msg_ProcessModel>>(*participant_);
    designs_ = std::make_unique<dds::Subscription<cdlab_msg_ControllerDesign>>(*participant_);
    applied_ = std::make_unique<dds::Subscription<cdlab_msg_AppliedInput>>(*participant_);
    if (settings_.read_commands)
      commands_ = std::make_unique<dds::Subscription<cdlab_msg_ActuatorCommand>>(*participant_);
    if (settings_.read_profiles)
      profiles_ = std::make_unique<dds::Subscription<cdlab_msg_Profile>>(*participant_);
    // Two wait sets: a read condition stays triggered while its reader holds samples, and
    // Status is not drained while the loop is timed (a wait set over it would spin there).
    ws_ = std::make_unique<dds::WaitSet>(*participant_);
    ws_->attach_each(1, {status_->condition(), models_->condition(), designs_->condition()});
    sample_ws_ = std::make_unique<dds::WaitSet>(*participant_);
    sample_ws_->attach(applied_->condition(), 1);
    if (commands_) sample_ws_->attach(commands_->condition(), 2);
    if (profiles_) sample_ws_->attach(profiles_->condition(), 3);

    std::filesystem::create_directories(logs_);
    for (auto c : orchestrator::launch_plan(scenario_, orchestrator::executable_dir(), dds_)) {
      if (c.id == "plant")
        c.argv.insert(c.argv.end(), settings_.plant_args.begin(), settings_.plant_args.end());
      if (c.id == arm_.controller)
        c.argv.insert(c.argv.end(), settings_.controller_args.begin(),
                      settings_.controller_args.end());
      children_.emplace_back(c.id, c.argv, (logs_ / (c.id + ".log")).string());
    }

    const auto found = [&] {
      for (const auto& c : components_)
        if (first_seen_.count(c) == 0) return false;
      return true;
    };
    wait_until(found, duration_cast<milliseconds>(kDiscoveryTimeout),
               "not every component sent a Status within 60 s");
    auto last = steady_clock::time_point{};
    for (const auto& c : components_) last = std::max(last, first_seen_[c]);
    while (steady_clock::now() - last < kDiscoverySettle) pump(milliseconds(20));
    if (!control_->wait_for_readers(static_cast<std::uint32_t>(components_.size()),
                                    duration_cast<milliseconds>(kAnswerTimeout)))
      throw std::runtime_error("the Control writer did not match every component");

    const plant::ArmSetup identification = plant::identification_setup(scenario_);
    call("RESET for identification", components_, cdlab_msg_CONTROL_RESET, "*", &identification);
    wait_until([&] { return done_.count("identifier") > 0 && model_version_ > 0; },
               duration_cast<milliseconds>(kAnswerTimeout),
               "the identifier published no model (or no DONE) within 30 s");
    for (const auto& [name, spec] : scenario_.controllers)
      wait_until(
          [&, name = name] {
            if (const auto f = faults_.find(name); f != faults_.end())
              throw std::runtime_error("component " + name + " has no design: " + f->second);
            const auto d = design_version_.find(name);
            return d != design_version_.end() && d->second >= model_version_;
          },
          duration_cast<milliseconds>(kDesignTimeout),
          "component " + name + " published no ControllerDesign within 60 s");

    const plant::ArmSetup arm = plant::arm_setup(scenario_, arm_);
    call("RESET for arm " + arm_.name, components_, cdlab_msg_CONTROL_RESET, "*", &arm);
    call("ACTIVATE at sample 0", {arm_.controller}, cdlab_msg_CONTROL_ACTIVATE, arm_.controller,
         nullptr, 0);
    call("START", {"plant"}, cdlab_msg_CONTROL_START, "plant", nullptr, 0, samples_);
  }

  // The answer and notice timeouts of `cdlab run` (RunOptions); discovery longer, since a
  // secure start does the handshakes of four processes on two shared cores.
  static constexpr auto kDiscoveryTimeout = std::chrono::seconds(60);
  static constexpr auto kAnswerTimeout = std::chrono::seconds(30);
  static constexpr auto kDesignTimeout = std::chrono::seconds(60);
  // After the last component's first Status: its transient-local history and the rest of
  // discovery settle (the orchestrator's kHistorySettle is 200 ms; the integration harness
  // waits 300 ms), so every component matches our Control writer before the first RESET
  // (one matched later gets it from the writer's transient-local history, but later).
  static constexpr auto kDiscoverySettle = std::chrono::milliseconds(300);
  static inline int starts_ = 0;  // several loops in one process (Google Benchmark's calls)

  LoopSettings settings_;
  std::string tag_, run_id_;
  std::filesystem::path logs_;
  dds::DdsOptions dds_;
  config::Scenario scenario_;
  config::ArmSpec arm_;
  std::vector<std::string> components_;
  unsigned long long samples_ = 0;
  // Declared before the DDS entities: ~Loop waits for the children first.
  std::vector<orchestrator::ChildProcess> children_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<cdlab_msg_Control>> control_;
  dds::Sample<cdlab_msg_Control> control_out_;
  std::unique_ptr<dds::Subscription<cdlab_msg_Status>> status_;
  std::unique_ptr<dds::Subscription<cdlab_msg_ProcessModel>> models_;
  std::unique_ptr<dds::Subscription<cdlab_msg_ControllerDesign>> designs_;
  std::unique_ptr<dds::Subscription<cdlab_msg_AppliedInput>> applied_;
  std::unique_ptr<dds::Subscription<cdlab_msg_ActuatorCommand>> commands_;
  std::unique_ptr<dds::Subscription<cdlab_msg_Profile>> profiles_;
  std::unique_ptr<dds::WaitSet> ws_;
  std::unique_ptr<dds::WaitSet> sample_ws_;
  unsigned long long seq_ = 0;
  std::map<std::string, std::chrono::steady_clock::time_point> first_seen_;
  std::map<std::pair<std::string, unsigned long long>, Reply> replies_;
  std::map<std::string, std::string> faults_;
  std::set<std::string> done_;
  std::uint32_t model_version_ = 0;
  std::map<std::string, std::uint32_t> design_version_;
  bool up_ = false;
  std::string error_;
};

/// FNV-1a over the bytes of a double sequence: equal commands hash equal (the plant copies
/// the command it applied into AppliedInput.command bit for bit).
inline std::uint64_t hash_values(const double* v, std::uint32_t count) {
  std::uint64_t h = 1469598103934665603ULL;
  const auto* b = reinterpret_cast<const unsigned char*>(v);
  for (std::size_t i = 0; i < count * sizeof(double); ++i) {
    h ^= b[i];
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace cdlab::bench
