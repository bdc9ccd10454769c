#pragma once
// Test harness for the identifier and controller node tests: the test plays the orchestrator
// (Control out, Status in) over the typed DDS layer, records the data topics, and can play a
// minimal lockstep plant itself (PlantSimulator stepped in the test, docs/PROTOCOL.md
// "Lockstep") so a node can be tested without cdlab-plant.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/convert.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/experiment/setup.hpp"
#include "cdlab/orchestrator/child_process.hpp"
#include "cdlab/plant/plant_simulator.hpp"

namespace cdlab::testing {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

inline std::string str(const char* s) { return s != nullptr ? s : ""; }

inline std::string scenario_text(const std::string& name) {
  std::ifstream in(std::string(CDLAB_SOURCE_DIR) + "/scenarios/" + name + ".toml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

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

inline bool have_executable(const std::string& name) {
  return std::filesystem::exists(std::string(CDLAB_BIN_DIR) + "/" + name);
}

/// Starts a node of the build with the test's domain; its output goes to a log file beside
/// the binaries (named after the test domain).
inline std::unique_ptr<orchestrator::ChildProcess> start_node(
    const std::string& exe, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> argv{std::string(CDLAB_BIN_DIR) + "/" + exe, "--domain",
                                std::to_string(CDLAB_TEST_DOMAIN)};
  argv.insert(argv.end(), extra.begin(), extra.end());
  const std::string log = std::string(CDLAB_BIN_DIR) + "/" + exe + "-domain" +
                          std::to_string(CDLAB_TEST_DOMAIN) + ".log";
  std::filesystem::remove(log);
  return std::make_unique<orchestrator::ChildProcess>(exe, argv, log);
}

class Harness {
 public:
  explicit Harness(std::string run_id)
      : run_id_(std::move(run_id)),
        p_(CDLAB_TEST_DOMAIN, "cdlab"),
        control_topic_(p_),
        status_topic_(p_),
        model_topic_(p_),
        applied_topic_(p_),
        profile_topic_(p_),
        command_topic_(p_),
        control_(p_, control_topic_),
        status_(p_, status_topic_),
        models_(p_, model_topic_),
        model_writer_(p_, model_topic_),
        applied_(p_, applied_topic_),
        profile_writer_(p_, profile_topic_),
        commands_(p_, command_topic_) {}

  const std::string& run_id() const { return run_id_; }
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

  /// Sends a Control; returns its seq.
  unsigned long long send(cdlab_msg_ControlCommand command, const std::string& target,
                          const std::function<void(cdlab_msg_Control&)>& fill = {}) {
    dds::Sample<cdlab_msg_Control> c;
    dds::assign_string(c->run_id, run_id_);
    c->seq = ++seq_;
    c->command = command;
    dds::assign_string(c->target, target);
    dds::assign_string(c->scenario_toml, "");
    dds::assign_string(c->arm, "");
    dds::assign_string(c->constraint_set, "");
    if (fill) fill(*c);
    control_.write(c);
    return c->seq;
  }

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

  unsigned long long activate(const std::string& target, unsigned long long at) {
    return send(cdlab_msg_CONTROL_ACTIVATE, target,
                [&](cdlab_msg_Control& c) { c.at_sample = at; });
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
    if (!wait_status(
            [&](const StatusRecord& s) {
              return s.component == component && s.control_seq == seq &&
                     (s.kind == cdlab_msg_STATUS_READY || s.kind == cdlab_msg_STATUS_FAULT);
            },
            timeout))
      return std::nullopt;
    return found_;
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
  std::string dump_log() const {
    std::string out;
    for (const auto& s : log_)
      if (s.kind != cdlab_msg_STATUS_HEARTBEAT)
        out += s.component + " kind=" + std::to_string(s.kind) +
               " seq=" + std::to_string(s.control_seq) + " state=" + s.state + " " + s.detail +
               "\n";
    return out;
  }

  void pump() {
    while (status_.take_valid(status_sample_)) {
      StatusRecord r;
      r.component = str(status_sample_->component);
      r.run_id = str(status_sample_->run_id);
      r.state = str(status_sample_->state);
      r.detail = str(status_sample_->detail);
      r.kind = status_sample_->kind;
      r.control_seq = status_sample_->control_seq;
      r.k = status_sample_->k;
      log_.push_back(std::move(r));
    }
    while (applied_.take_valid(applied_sample_)) {
      if (str(applied_sample_->run_id) != run_id_) continue;
      AppliedRecord a;
      a.k = applied_sample_->k;
      a.controller_id = str(applied_sample_->controller_id);
      a.u = dds::view(applied_sample_->u);
      a.flags = applied_sample_->flags;
      applied_log_.push_back(std::move(a));
    }
  }

  /// The latest ProcessModel of this run (waits up to `timeout`).
  std::optional<core::ProcessModel> wait_model(std::chrono::milliseconds timeout,
                                               Eigen::VectorXd* true_gains = nullptr) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      while (models_.take_valid(model_sample_)) {
        if (str(model_sample_->run_id) != run_id_) continue;
        if (true_gains) *true_gains = dds::view(model_sample_->true_gains);
        return dds::from_message(*model_sample_);
      }
      pump();
      std::this_thread::sleep_for(2ms);
    }
    return std::nullopt;
  }

  dds::Writer<cdlab_msg_ProcessModel>& model_writer() { return model_writer_; }
  const std::vector<AppliedRecord>& applied_log() const { return applied_log_; }
  void clear_applied() {
    pump();
    applied_log_.clear();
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

  /// A minimal lockstep plant in the test: publishes Profile k from a PlantSimulator set up
  /// as the in-process path sets it up, waits for the owner's command for k (re-publishing
  /// with repeat = true every 200 ms), applies it and advances. Runs `samples` samples, or
  /// until `stop_when_done` says so; returns the commands it applied per sample, or stops
  /// early (returned size < samples) after `silence` without a command.
  /// With `duplicate`, every Profile is published twice (the second with repeat = true) and
  /// both answers are awaited; answers to one k that differ count in mismatched_repeats().
  std::vector<Eigen::VectorXd> run_plant(const config::Scenario& s, std::uint64_t seed,
                                         const experiment::ArmSetup& setup, long samples,
                                         std::chrono::milliseconds silence = 3s,
                                         bool duplicate = false) {
    plant::PlantSimulator plant(experiment::plant_settings(s, setup.constraint_set));
    experiment::reset_plant(plant, s, seed, setup);
    dds::WaitSet ws(p_);
    ws.attach(commands_.condition(), 1);
    dds::Sample<cdlab_msg_Profile> y;
    dds::Sample<cdlab_msg_ActuatorCommand> cmd;
    dds::assign_string(y->run_id, run_id_);
    Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Zero(s.plant.n);
    Eigen::VectorXd u(s.plant.n);
    std::vector<Eigen::VectorXd> applied;
    for (long k = 0; k < samples; ++k) {
      y->k = static_cast<unsigned long long>(k);
      y->t = plant.time();
      dds::assign(y->y, plant.measure());
      dds::assign(y->y_clean, plant.noise_free_output());
      dds::assign(y->u_applied, plant.applied_input());
      dds::assign(y->limited, limited);
      y->repeat = false;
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
        ws.wait(20ms);
        while (commands_.take_valid(cmd))
          if (cmd->k == static_cast<unsigned long long>(k) && str(cmd->run_id) == run_id_) {
            if (got == 0) {
              dds::copy_to(cmd->u, u);
              commands_from_.push_back(str(cmd->controller_id));
            } else if (!(dds::view(cmd->u) == u)) {
              ++mismatched_repeats_;
            }
            ++got;
          }
        pump();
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
  const std::vector<std::string>& commands_from() const { return commands_from_; }

 private:
  std::string run_id_;
  dds::Participant p_;
  dds::Topic<cdlab_msg_Control> control_topic_;
  dds::Topic<cdlab_msg_Status> status_topic_;
  dds::Topic<cdlab_msg_ProcessModel> model_topic_;
  dds::Topic<cdlab_msg_AppliedInput> applied_topic_;
  dds::Topic<cdlab_msg_Profile> profile_topic_;
  dds::Topic<cdlab_msg_ActuatorCommand> command_topic_;
  dds::Writer<cdlab_msg_Control> control_;
  dds::Reader<cdlab_msg_Status> status_;
  dds::Reader<cdlab_msg_ProcessModel> models_;
  dds::Writer<cdlab_msg_ProcessModel> model_writer_;
  dds::Reader<cdlab_msg_AppliedInput> applied_;
  dds::Writer<cdlab_msg_Profile> profile_writer_;
  dds::Reader<cdlab_msg_ActuatorCommand> commands_;
  dds::Sample<cdlab_msg_Status> status_sample_;
  dds::Sample<cdlab_msg_ProcessModel> model_sample_;
  dds::Sample<cdlab_msg_AppliedInput> applied_sample_;
  std::vector<StatusRecord> log_;
  std::vector<AppliedRecord> applied_log_;
  std::vector<std::string> commands_from_;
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

}  // namespace cdlab::testing
