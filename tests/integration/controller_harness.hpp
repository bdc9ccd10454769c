#pragma once
// Test harness for the identifier and controller node tests: the test plays the orchestrator
// (Control out, Status in) over the typed DDS layer, records the data topics (Status,
// AppliedInput, ActuatorCommand, Profile, ProcessModel, ControllerDesign), and can play a
// minimal lockstep plant itself (PlantSimulator stepped in the test, docs/PROTOCOL.md
// "Lockstep") so a node can be tested without cdlab-plant.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/core/design_report.hpp"
#include "cdlab/dds/convert.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/plant/plant_simulator.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "cdlab/process/child_process.hpp"
#include "run_harness.hpp"

namespace cdlab::testing {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

inline std::string str(const char* s) { return s != nullptr ? s : ""; }

inline std::string scenario_text(const std::string& name) { return test::shipped_scenario(name); }

struct StatusRecord {
  std::string component, run_id, state, detail;
  cdlab_msg_StatusKind kind{};
  unsigned long long control_seq = 0, k = 0;
};

struct AppliedRecord {
  unsigned long long k = 0;
  std::string controller_id;
  Eigen::VectorXd u;
  unsigned flags = 0;
};

/// An ActuatorCommand as the test's reader saw it (EXCLUSIVE ownership: the owner's only).
struct CommandRecord {
  unsigned long long k = 0;
  std::string controller_id;
  Eigen::VectorXd u;
};

struct ProfileSeen {
  unsigned long long k = 0;
  bool repeat = false;
};

/// A ControllerDesign sample, its facts through dds::from_message.
struct DesignRecord {
  std::string component, kind;
  std::uint32_t model_version = 0;
  bool unchanged = false;
  core::DesignReport report;
};

inline bool have_executable(const std::string& name) {
  return std::filesystem::exists(std::string(CDLAB_BIN_DIR) + "/" + name);
}

/// Starts a node of the build with the test's domain; its output goes to a log file beside
/// the binaries, named after `tag` (default: the executable) and the test domain.
inline std::unique_ptr<orchestrator::ChildProcess> start_node(
    const std::string& exe, const std::vector<std::string>& extra = {},
    const std::string& tag = {}) {
  std::vector<std::string> argv{std::string(CDLAB_BIN_DIR) + "/" + exe, "--domain",
                                std::to_string(CDLAB_TEST_DOMAIN)};
  argv.insert(argv.end(), extra.begin(), extra.end());
  const std::string log = std::string(CDLAB_BIN_DIR) + "/" + (tag.empty() ? exe : tag) + "-domain" +
                          std::to_string(CDLAB_TEST_DOMAIN) + ".log";
  std::filesystem::remove(log);
  return std::make_unique<orchestrator::ChildProcess>(exe, argv, log);
}

/// Starts cdlab-controller for instance `name` of the scenario as the orchestrator does:
/// --controller <kind> --id <name> --strength <strength>.
inline std::unique_ptr<orchestrator::ChildProcess> start_controller(const config::Scenario& s,
                                                                    const std::string& name) {
  const config::ControllerSpec& spec = s.controller(name);
  return start_node(
      "cdlab-controller",
      {"--controller", spec.kind, "--id", name, "--strength", std::to_string(spec.strength)},
      "cdlab-controller-" + name);
}

/// An ActuatorCommand reader with keep-all history (the topic's readers keep the last 4), so
/// the test sees every command the owning writer sent however late it takes them. The
/// ownership stays EXCLUSIVE (RxO: a shared reader would not match the command writers).
class CommandTap {
 public:
  explicit CommandTap(const dds::Participant& p)
      : sub_(p, dds::TopicTraits<cdlab_msg_ActuatorCommand>::name,
             dds::keep_all_reader_qos(dds::TopicKind::command)) {}
  /// Takes one sample into sample() (valid or an instance state change); false when none is
  /// there.
  bool take(dds_sample_info_t& info) { return sub_.take(info); }
  const cdlab_msg_ActuatorCommand& sample() const { return sub_.sample(); }
  dds_entity_t condition() const { return sub_.condition(); }

 private:
  dds::Subscription<cdlab_msg_ActuatorCommand> sub_;
};

class Harness {
 public:
  using Fill = std::function<void(cdlab_msg_Control&)>;

  explicit Harness(std::string run_id)
      : run_id_(std::move(run_id)),
        p_(CDLAB_TEST_DOMAIN, "cdlab"),
        control_(p_),
        status_(p_),
        models_(p_),
        model_writer_(p_),
        applied_(p_),
        profile_writer_(p_),
        profiles_(p_),
        commands_(p_),
        designs_(p_),
        command_ws_(p_) {
    command_ws_.attach(commands_.condition(), 1);
  }

  const std::string& run_id() const { return run_id_; }
  void set_run_id(std::string run_id) { run_id_ = std::move(run_id); }
  dds::Participant& participant() { return p_; }

  /// Waits until every named component sent a heartbeat (all are up and discovered), then
  /// gives discovery of the other endpoints a moment.
  bool wait_up(const std::vector<std::string>& components, std::chrono::milliseconds timeout) {
    for (const auto& c : components) {
      const bool ok = wait_status(
          [&](const StatusRecord& s) {
            return s.component == c && s.kind == cdlab_msg_STATUS_HEARTBEAT;
          },
          timeout);
      if (!ok) return false;
    }
    if (!control_.wait_for_readers(static_cast<std::uint32_t>(components.size()), timeout))
      return false;
    std::this_thread::sleep_for(300ms);
    return true;
  }

  /// Sends a Control of the current run with a new seq; returns the seq.
  unsigned long long send(cdlab_msg_ControlCommand command, const std::string& target,
                          const Fill& fill = {}) {
    auto& c = last_control_;
    dds::assign_string(c->run_id, run_id_);
    c->seq = ++seq_;
    c->command = command;
    dds::assign_string(c->target, target);
    dds::assign_string(c->scenario_toml, "");
    c->seed = 0;
    dds::assign_string(c->arm, "");
    dds::assign_string(c->constraint_set, "");
    c->disturbance_on = false;
    c->noise_on = false;
    c->at_sample = 0;
    c->until_sample = 0;
    dds::assign_string(c->controller, "");
    if (fill) fill(*c);
    control_.write(c);
    return c->seq;
  }
  /// Writes the last Control again, same (run, seq): a duplicate on the wire.
  void send_again() { control_.write(last_control_); }

  unsigned long long reset(const std::string& toml, std::uint64_t seed, const std::string& arm,
                           const std::string& cs, bool disturbance_on, bool noise_on) {
    return send(cdlab_msg_CONTROL_RESET, "*", [&](cdlab_msg_Control& c) {
      dds::assign_string(c.scenario_toml, toml);
      c.seed = seed;
      dds::assign_string(c.arm, arm);
      dds::assign_string(c.constraint_set, cs);
      c.disturbance_on = disturbance_on;
      c.noise_on = noise_on;
    });
  }
  unsigned long long reset(const std::string& toml, std::uint64_t seed,
                           const plant::ArmSetup& setup) {
    return reset(toml, seed, setup.arm, setup.constraint_set, setup.disturbance_on, setup.noise_on);
  }

  unsigned long long activate(const std::string& target, unsigned long long at) {
    return send(cdlab_msg_CONTROL_ACTIVATE, target,
                [&](cdlab_msg_Control& c) { c.at_sample = at; });
  }
  unsigned long long deactivate(const std::string& target, unsigned long long at) {
    return send(cdlab_msg_CONTROL_DEACTIVATE, target,
                [&](cdlab_msg_Control& c) { c.at_sample = at; });
  }
  unsigned long long identify(const std::string& target, unsigned long long at) {
    return send(cdlab_msg_CONTROL_IDENTIFY, target,
                [&](cdlab_msg_Control& c) { c.at_sample = at; });
  }
  /// START plant: Profiles k < until_sample (0: no end).
  unsigned long long start_plant(unsigned long long until_sample = 0) {
    return send(cdlab_msg_CONTROL_START, "plant",
                [&](cdlab_msg_Control& c) { c.until_sample = until_sample; });
  }
  unsigned long long pause_plant(unsigned long long at) {
    return send(cdlab_msg_CONTROL_PAUSE, "plant", [&](cdlab_msg_Control& c) { c.at_sample = at; });
  }

  /// Reads Status into the log until `pred` holds for a record (already logged ones count).
  /// Only records from index `from` of log() on are considered.
  bool wait_status(const std::function<bool(const StatusRecord&)>& pred,
                   std::chrono::milliseconds timeout, std::size_t from = 0) {
    const auto deadline = Clock::now() + timeout;
    std::size_t checked = from;
    for (;;) {
      pump();
      for (; checked < log_.size(); ++checked)
        if (pred(log_[checked])) {
          found_ = log_[checked];
          return true;
        }
      if (Clock::now() >= deadline) return false;
      std::this_thread::sleep_for(2ms);
    }
  }

  /// Waits for the answer (READY or FAULT) of `component` to Control `seq`.
  std::optional<StatusRecord> answer(const std::string& component, unsigned long long seq,
                                     std::chrono::milliseconds timeout = 10s) {
    auto all = answers(component, seq, 1, timeout);
    if (all.empty()) return std::nullopt;
    return all.front();
  }
  /// Every answer of `component` to `seq` once `count` arrived (or the timeout passed).
  std::vector<StatusRecord> answers(const std::string& component, unsigned long long seq,
                                    std::size_t count, std::chrono::milliseconds timeout = 10s) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      pump();
      std::vector<StatusRecord> out;
      for (const auto& s : log_)
        if (s.component == component && s.control_seq == seq &&
            (s.kind == cdlab_msg_STATUS_READY || s.kind == cdlab_msg_STATUS_FAULT))
          out.push_back(s);
      if (out.size() >= count || Clock::now() >= deadline) return out;
      std::this_thread::sleep_for(2ms);
    }
  }
  /// Waits for READY of every component in `who` to `seq`; fails the test otherwise.
  ::testing::AssertionResult all_ready(const std::vector<std::string>& who,
                                       unsigned long long seq) {
    for (const auto& c : who) {
      const auto r = answer(c, seq);
      if (!r) return ::testing::AssertionFailure() << c << " did not answer\n" << dump_log();
      if (r->kind != cdlab_msg_STATUS_READY)
        return ::testing::AssertionFailure() << c << ": " << r->detail;
    }
    return ::testing::AssertionSuccess();
  }

  const StatusRecord& found() const { return found_; }
  /// FAULT records of the log (after pumping what arrived).
  std::vector<StatusRecord> faults() {
    pump();
    std::vector<StatusRecord> out;
    for (const auto& s : log_)
      if (s.kind == cdlab_msg_STATUS_FAULT) out.push_back(s);
    return out;
  }
  const std::vector<StatusRecord>& log() const { return log_; }
  std::size_t log_size() {
    pump();
    return log_.size();
  }
  std::string dump_log() const {
    std::string out;
    for (const auto& s : log_)
      if (s.kind != cdlab_msg_STATUS_HEARTBEAT || !s.detail.empty())
        out += s.component + " kind=" + std::to_string(s.kind) +
               " seq=" + std::to_string(s.control_seq) + " k=" + std::to_string(s.k) +
               " state=" + s.state + " " + s.detail + "\n";
    return out;
  }

  /// Takes whatever arrived on Status, AppliedInput, ActuatorCommand, Profile and
  /// ControllerDesign into the logs (data of other runs is left out).
  void pump() {
    while (status_.take()) {
      const cdlab_msg_Status& st = status_.sample();
      StatusRecord r;
      r.component = str(st.component_id);
      r.run_id = str(st.run_id);
      r.state = str(st.state);
      r.detail = str(st.detail);
      r.kind = st.kind;
      r.control_seq = st.control_seq;
      r.k = st.k;
      log_.push_back(std::move(r));
    }
    while (applied_.take()) {
      const cdlab_msg_AppliedInput& in = applied_.sample();
      if (str(in.run_id) != run_id_) continue;
      AppliedRecord a;
      a.k = in.k;
      a.controller_id = str(in.controller_id);
      a.u = dds::view(in.u);
      a.flags = in.flags;
      applied_log_.push_back(std::move(a));
    }
    dds_sample_info_t info;
    while (commands_.take(info)) {
      const cdlab_msg_ActuatorCommand& cmd = commands_.sample();
      // An invalid sample carries the key only: an instance state change (unregister).
      if (str(cmd.run_id) != run_id_) continue;
      command_instance_state_ = info.instance_state;
      if (!info.valid_data) continue;
      CommandRecord c;
      c.k = cmd.k;
      c.controller_id = str(cmd.controller_id);
      c.u = dds::view(cmd.u);
      command_log_.push_back(std::move(c));
    }
    while (profiles_.take()) {
      const cdlab_msg_Profile& y = profiles_.sample();
      if (str(y.run_id) != run_id_) continue;
      profile_log_.push_back({y.k, y.repeat});
    }
    while (designs_.take()) {
      const cdlab_msg_ControllerDesign& msg = designs_.sample();
      if (str(msg.run_id) != run_id_) continue;
      DesignRecord d;
      d.component = str(msg.component_id);
      d.kind = str(msg.kind);
      d.model_version = msg.model_version;
      d.unchanged = msg.unchanged;
      d.report = dds::from_message(msg);
      design_log_.push_back(std::move(d));
    }
  }

  /// The first ControllerDesign of `component` (from index `from` of the design log on)
  /// that satisfies `pred`.
  std::optional<DesignRecord> wait_design(const std::string& component,
                                          std::chrono::milliseconds timeout,
                                          const std::function<bool(const DesignRecord&)>& pred = {},
                                          std::size_t from = 0) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      pump();
      for (std::size_t i = from; i < design_log_.size(); ++i)
        if (design_log_[i].component == component && (!pred || pred(design_log_[i])))
          return design_log_[i];
      if (Clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(2ms);
    }
  }
  std::size_t design_count() {
    pump();
    return design_log_.size();
  }

  /// The latest ProcessModel of this run (waits up to `timeout`).
  std::optional<core::ProcessModel> wait_model(std::chrono::milliseconds timeout,
                                               Eigen::VectorXd* true_gains = nullptr) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      while (models_.take()) {
        const cdlab_msg_ProcessModel& m = models_.sample();
        if (str(m.run_id) != run_id_) continue;
        if (true_gains) *true_gains = dds::view(m.true_gains);
        return dds::from_message(m);
      }
      pump();
      std::this_thread::sleep_for(2ms);
    }
    return std::nullopt;
  }

  dds::Writer<cdlab_msg_ProcessModel>& model_writer() { return model_writer_; }
  const std::vector<AppliedRecord>& applied_log() const { return applied_log_; }
  const std::vector<CommandRecord>& command_log() const { return command_log_; }
  const std::vector<ProfileSeen>& profile_log() const { return profile_log_; }
  /// Forgets the data logs (AppliedInput, ActuatorCommand, Profile) for a new arm.
  void clear_data() {
    pump();
    applied_log_.clear();
    command_log_.clear();
    profile_log_.clear();
  }

  /// Waits until AppliedInput samples up to `k` arrived.
  bool wait_applied(unsigned long long k, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      pump();
      for (const auto& a : applied_log_)
        if (a.k >= k) return true;
      std::this_thread::sleep_for(2ms);
    }
    return false;
  }

  /// Waits until the command instance of the run is not alive any more: its last owner gave
  /// it up (unregister; the command writers dispose on unregister, the DDS default, so the
  /// state is NOT_ALIVE_DISPOSED or NOT_ALIVE_NO_WRITERS) and no other writer took it.
  bool wait_no_command_writer(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      pump();
      if (command_instance_state_ != DDS_IST_ALIVE) return true;
      if (Clock::now() >= deadline) return false;
      std::this_thread::sleep_for(2ms);
    }
  }
  dds_instance_state_t command_instance_state() const { return command_instance_state_; }

  /// A minimal lockstep plant in the test: publishes Profile k from a PlantSimulator set up
  /// as the in-process path sets it up, waits for the owner's command for k (re-publishing
  /// with repeat = true every 200 ms), applies it and advances. Runs `samples` samples;
  /// returns the inputs it applied per sample, or stops early (returned size < samples) after
  /// `silence` without a command. With `duplicate`, every Profile is published twice (the
  /// second with repeat = true) and both answers are awaited; answers to one k that differ
  /// count in mismatched_repeats(). Every command received is in command_log().
  std::vector<Eigen::VectorXd> run_plant(const config::Scenario& s, std::uint64_t seed,
                                         const plant::ArmSetup& setup, long samples,
                                         std::chrono::milliseconds silence = 3s,
                                         bool duplicate = false) {
    plant::PlantSimulator plant(plant::scenario_plant_settings(s, setup.constraint_set));
    plant::reset_for_arm(plant, s, seed, setup);
    dds::Sample<cdlab_msg_Profile> y;
    dds::assign_string(y->run_id, run_id_);
    Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Zero(s.plant.n);
    Eigen::VectorXd u(s.plant.n);
    std::vector<Eigen::VectorXd> applied;
    for (long k = 0; k < samples; ++k) {
      const auto kk = static_cast<unsigned long long>(k);
      y->k = kk;
      y->t = plant.time();
      dds::assign(y->y, plant.measure());
      dds::assign(y->y_clean, plant.noise_free_output());
      dds::assign(y->u_applied, plant.applied_input());
      dds::assign(y->limited, limited);
      y->repeat = false;
      pump();
      std::size_t scanned = command_log_.size();
      profile_writer_.write(y);
      if (duplicate) {
        y->repeat = true;
        profile_writer_.write(y);
      }
      int got = 0;
      const int wanted = duplicate ? 2 : 1;
      auto last_publish = Clock::now();
      const auto give_up = Clock::now() + silence;
      while (got < wanted) {
        command_ws_.wait(20ms);
        pump();
        for (; scanned < command_log_.size(); ++scanned) {
          const CommandRecord& c = command_log_[scanned];
          if (c.k != kk) continue;
          if (got == 0) {
            u = c.u;
            commands_from_.push_back(c.controller_id);
          } else if (!(c.u == u)) {
            ++mismatched_repeats_;
          }
          ++got;
        }
        if (got >= wanted) break;
        if (Clock::now() >= give_up) return applied;
        if (Clock::now() - last_publish >= 200ms) {
          y->repeat = true;
          profile_writer_.write(y);
          ++repeats_;
          last_publish = Clock::now();
        }
      }
      const auto& r = plant.apply(u);
      applied.push_back(plant.applied_input());
      for (Eigen::Index i = 0; i < limited.size(); ++i)
        limited(i) = r.info.limited.size() == limited.size() && r.info.limited(i);
      plant.advance();
    }
    return applied;
  }
  /// Publishes one Profile k of size n (zeros, u_applied = 1): a late sample of an earlier arm.
  void publish_stale_profile(unsigned long long k, int n) {
    dds::Sample<cdlab_msg_Profile> y;
    dds::assign_string(y->run_id, run_id_);
    y->k = k;
    y->t = 0.1 * static_cast<double>(k);
    dds::assign(y->y, Eigen::VectorXd::Constant(n, 0.5));
    dds::assign(y->y_clean, Eigen::VectorXd::Constant(n, 0.5));
    dds::assign(y->u_applied, Eigen::VectorXd::Ones(n));
    dds::assign(y->limited, Eigen::VectorX<bool>::Zero(n));
    y->repeat = false;
    profile_writer_.write(y);
  }
  int repeats() const { return repeats_; }
  int mismatched_repeats() const { return mismatched_repeats_; }
  /// The writer of the first command the test plant took for each sample, in order.
  const std::vector<std::string>& commands_from() const { return commands_from_; }

 private:
  std::string run_id_;
  dds::Participant p_;
  dds::Writer<cdlab_msg_Control> control_;
  dds::Subscription<cdlab_msg_Status> status_;
  dds::Subscription<cdlab_msg_ProcessModel> models_;
  dds::Writer<cdlab_msg_ProcessModel> model_writer_;
  dds::Subscription<cdlab_msg_AppliedInput> applied_;
  dds::Writer<cdlab_msg_Profile> profile_writer_;
  dds::Subscription<cdlab_msg_Profile> profiles_;
  CommandTap commands_;
  dds::Subscription<cdlab_msg_ControllerDesign> designs_;
  dds::WaitSet command_ws_;
  dds::Sample<cdlab_msg_Control> last_control_;
  std::vector<StatusRecord> log_;
  std::vector<AppliedRecord> applied_log_;
  std::vector<CommandRecord> command_log_;
  std::vector<ProfileSeen> profile_log_;
  std::vector<DesignRecord> design_log_;
  std::vector<std::string> commands_from_;
  dds_instance_state_t command_instance_state_ = DDS_IST_ALIVE;
  StatusRecord found_;
  unsigned long long seq_ = 0;
  int repeats_ = 0;
  int mismatched_repeats_ = 0;
};

/// Bit-for-bit equality of two vectors, with the first difference in the message.
inline ::testing::AssertionResult bit_equal(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << "sizes " << a.size() << " and " << b.size();
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!(a(i) == b(i)))
      return ::testing::AssertionFailure()
             << "entry " << i << ": " << a(i) << " vs " << b(i) << " (diff " << a(i) - b(i) << ")";
  return ::testing::AssertionSuccess();
}

/// Bit-for-bit equality of two design reports (names, values, texts, units).
inline ::testing::AssertionResult same_design(const core::DesignReport& a,
                                              const core::DesignReport& b) {
  if (a.facts.size() != b.facts.size())
    return ::testing::AssertionFailure()
           << a.facts.size() << " facts and " << b.facts.size() << " facts";
  for (std::size_t i = 0; i < a.facts.size(); ++i) {
    const auto& x = a.facts[i];
    const auto& y = b.facts[i];
    if (x.name != y.name || x.text != y.text || x.unit != y.unit || x.values != y.values)
      return ::testing::AssertionFailure()
             << "fact " << i << " (" << x.name << " / " << y.name << ") differs";
  }
  return ::testing::AssertionSuccess();
}

}  // namespace cdlab::testing
