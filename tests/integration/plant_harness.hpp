#pragma once
// Test harness for the real cdlab-plant executable: the test acts as orchestrator (Control
// writer, Status reader) and controller (ActuatorCommand writer, strength 20; Profile and
// AppliedInput readers) through the typed DDS layer. Each harness uses its own partition
// (pid-based) on the test's domain, so concurrent copies of a test never meet.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "cdlab/process/child_process.hpp"
#include "run_harness.hpp"

namespace plant_test {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string paper_5x5_text() { return cdlab::test::shipped_scenario("paper-5x5"); }

inline std::string plant_exe() { return std::string(CDLAB_BIN_DIR) + "/cdlab-plant"; }
inline std::string domain_arg() { return std::to_string(CDLAB_TEST_DOMAIN); }

/// Bitwise equality of two vectors (same length, same bits).
inline bool bits_equal(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

struct StatusRecord {
  cdlab_msg_StatusKind kind = cdlab_msg_STATUS_HEARTBEAT;
  std::string component, run_id, state, detail;
  unsigned long long control_seq = 0, k = 0;
};

struct ProfileRecord {
  unsigned long long k = 0;
  double t = 0;
  Eigen::VectorXd y, y_clean, u_applied;
  std::vector<bool> limited;
  bool repeat = false;
};

struct AppliedRecord {
  unsigned long long k = 0;
  double t = 0;
  std::string controller_id, reason;
  Eigen::VectorXd u, command;
  std::vector<bool> limited;
  unsigned flags = 0;
};

inline Eigen::VectorXd to_vector(const dds_sequence_double& s) { return cdlab::dds::view(s); }
inline std::vector<bool> to_bools(const dds_sequence_bool& s) {
  return std::vector<bool>(s._buffer, s._buffer + s._length);
}

class PlantHarness {
 public:
  /// Fills the verb-specific fields of a Control (at_sample, until_sample, ...).
  using Fill = std::function<void(cdlab_msg_Control&)>;

  /// Starts cdlab-plant with `extra` arguments and waits until every endpoint matched.
  explicit PlantHarness(const std::vector<std::string>& extra = {})
      : partition_("plant-test-" + std::to_string(::getpid())),
        p_(CDLAB_TEST_DOMAIN, partition_),
        control_writer_(p_),
        status_(p_),
        profile_(p_),
        applied_(p_),
        ws_status_(p_),
        ws_profile_(p_),
        ws_applied_(p_) {
    commands_.emplace(p_, 20);
    ws_status_.attach(status_.condition(), 1);
    ws_profile_.attach(profile_.condition(), 1);
    ws_applied_.attach(applied_.condition(), 1);
    std::vector<std::string> argv = {plant_exe(), "--domain", domain_arg(), "--partition",
                                     partition_};
    argv.insert(argv.end(), extra.begin(), extra.end());
    plant_.emplace("cdlab-plant", argv);
    if (!control_writer_.wait_for_readers(1, 20s) || !commands_->wait_for_readers(1, 20s) ||
        !profile_.reader().wait_for_writers(1, 20s) ||
        !applied_.reader().wait_for_writers(1, 20s) || !status_.reader().wait_for_writers(1, 20s))
      throw std::runtime_error("cdlab-plant endpoints never matched");
  }

  cdlab::dds::Participant& participant() { return p_; }
  const std::string& partition() const { return partition_; }
  cdlab::dds::Writer<cdlab_msg_ActuatorCommand>& commands() { return *commands_; }
  void drop_command_writer() { commands_.reset(); }
  cdlab::orchestrator::ChildProcess& process() { return *plant_; }

  /// Sends a Control command of run `run_id` with a new seq; returns the seq.
  unsigned long long send(cdlab_msg_ControlCommand command, const std::string& target,
                          const std::string& run_id, const Fill& fill = {}) {
    auto& c = last_control_;
    cdlab::dds::assign_string(c->run_id, run_id);
    c->seq = ++seq_;
    c->command = command;
    cdlab::dds::assign_string(c->target, target);
    cdlab::dds::assign_string(c->scenario_toml, "");
    c->seed = 0;
    cdlab::dds::assign_string(c->arm, "");
    cdlab::dds::assign_string(c->constraint_set, "");
    c->disturbance_on = false;
    c->noise_on = false;
    c->at_sample = 0;
    c->until_sample = 0;
    cdlab::dds::assign_string(c->controller, "");
    if (fill) fill(*c);
    control_writer_.write(c);
    return c->seq;
  }
  /// Writes the last Control again with the same seq (a duplicate on the wire).
  void send_again() { control_writer_.write(last_control_); }

  /// The plant's first READY/FAULT answering `seq`, or nullopt on timeout.
  std::optional<StatusRecord> answer(unsigned long long seq,
                                     std::chrono::milliseconds timeout = 10s) {
    auto all = answers(seq, 1, timeout);
    if (all.empty()) return std::nullopt;
    return all.front();
  }
  /// Every READY/FAULT answering `seq` once `count` of them arrived (or the timeout passed).
  std::vector<StatusRecord> answers(unsigned long long seq, std::size_t count,
                                    std::chrono::milliseconds timeout = 10s) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      poll_status();
      std::vector<StatusRecord> out;
      for (const auto& s : statuses_)
        if (s.control_seq == seq &&
            (s.kind == cdlab_msg_STATUS_READY || s.kind == cdlab_msg_STATUS_FAULT))
          out.push_back(s);
      if (out.size() >= count || Clock::now() >= deadline) return out;
      ws_status_.wait(20ms);
    }
  }

  std::optional<StatusRecord> reset(const std::string& run_id, std::uint64_t seed,
                                    const cdlab::plant::ArmSetup& setup,
                                    const std::string& scenario = paper_5x5_text()) {
    run_id_ = run_id;
    last_k_ = -1;
    last_command_.reset();
    return answer(send(cdlab_msg_CONTROL_RESET, "*", run_id, [&](cdlab_msg_Control& c) {
      cdlab::dds::assign_string(c.scenario_toml, scenario);
      c.seed = seed;
      cdlab::dds::assign_string(c.arm, setup.arm);
      cdlab::dds::assign_string(c.constraint_set, setup.constraint_set);
      c.disturbance_on = setup.disturbance_on;
      c.noise_on = setup.noise_on;
    }));
  }
  /// A Control of the current run; waits for its answer.
  std::optional<StatusRecord> control(cdlab_msg_ControlCommand command,
                                      const std::string& target = "plant", const Fill& fill = {}) {
    return answer(send(command, target, run_id_, fill));
  }
  /// START: the clock starts with Profile 0; until_sample 0 = no end.
  std::optional<StatusRecord> start(unsigned long long until_sample = 0) {
    return control(cdlab_msg_CONTROL_START, "plant",
                   [&](cdlab_msg_Control& c) { c.until_sample = until_sample; });
  }
  std::optional<StatusRecord> pause(unsigned long long at_sample) {
    return control(cdlab_msg_CONTROL_PAUSE, "plant",
                   [&](cdlab_msg_Control& c) { c.at_sample = at_sample; });
  }
  std::optional<StatusRecord> set_constraints(const std::string& name) {
    return control(cdlab_msg_CONTROL_SET_CONSTRAINTS, "plant", [&](cdlab_msg_Control& c) {
      cdlab::dds::assign_string(c.constraint_set, name);
    });
  }

  /// Collects every Status received so far.
  const std::vector<StatusRecord>& poll_status() {
    const cdlab_msg_Status& msg = status_.sample();
    while (status_.take()) {
      StatusRecord r;
      r.kind = msg.kind;
      r.component = msg.component_id ? msg.component_id : "";
      r.run_id = msg.run_id ? msg.run_id : "";
      r.state = msg.state ? msg.state : "";
      r.detail = msg.detail ? msg.detail : "";
      r.control_seq = msg.control_seq;
      r.k = msg.k;
      statuses_.push_back(r);
    }
    return statuses_;
  }
  /// FAULTs not answering a Control command (data-path faults), in arrival order.
  std::vector<StatusRecord> data_faults() {
    poll_status();
    std::vector<StatusRecord> out;
    for (const auto& s : statuses_)
      if (s.kind == cdlab_msg_STATUS_FAULT && s.control_seq == 0) out.push_back(s);
    return out;
  }
  /// Waits for a Status matching `pred`; only records from index `from` of the log count.
  template <class Pred>
  std::optional<StatusRecord> wait_status(Pred pred, std::chrono::milliseconds timeout,
                                          std::size_t from = 0) {
    const auto deadline = Clock::now() + timeout;
    std::size_t seen = from;
    for (;;) {
      poll_status();
      for (; seen < statuses_.size(); ++seen)
        if (pred(statuses_[seen])) return statuses_[seen];
      if (Clock::now() >= deadline) return std::nullopt;
      ws_status_.wait(20ms);
    }
  }
  /// Number of Status records received so far (an index for wait_status's `from`).
  std::size_t status_count() { return poll_status().size(); }

  std::optional<ProfileRecord> next_profile(std::chrono::milliseconds timeout = 10s) {
    const auto deadline = Clock::now() + timeout;
    while (!profile_.take()) {
      if (Clock::now() >= deadline) return std::nullopt;
      ws_profile_.wait(20ms);
    }
    const cdlab_msg_Profile& msg = profile_.sample();
    ProfileRecord r;
    r.k = msg.k;
    r.t = msg.t;
    r.y = to_vector(msg.y);
    r.y_clean = to_vector(msg.y_clean);
    r.u_applied = to_vector(msg.u_applied);
    r.limited = to_bools(msg.limited);
    r.repeat = msg.repeat;
    return r;
  }

  /// The Profile of sample k (re-sends the last command if the plant repeats the sample it
  /// answered). Repeats of k itself count in repeats().
  std::optional<ProfileRecord> profile(unsigned long long k,
                                       std::chrono::milliseconds timeout = 10s) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      auto p = next_profile(left);
      if (!p) return std::nullopt;
      if (p->repeat) ++repeats_;
      if (p->k == k && static_cast<long long>(k) > last_k_) {
        last_k_ = static_cast<long long>(k);
        return p;
      }
      if (p->repeat && last_command_ && p->k == (*last_command_)->k)
        commands_->write(*last_command_);
    }
  }

  std::optional<AppliedRecord> next_applied(std::chrono::milliseconds timeout = 10s) {
    const auto deadline = Clock::now() + timeout;
    while (!applied_.take()) {
      if (Clock::now() >= deadline) return std::nullopt;
      ws_applied_.wait(20ms);
    }
    const cdlab_msg_AppliedInput& msg = applied_.sample();
    AppliedRecord r;
    r.k = msg.k;
    r.t = msg.t;
    r.controller_id = msg.controller_id ? msg.controller_id : "";
    r.reason = msg.reason ? msg.reason : "";
    r.u = to_vector(msg.u);
    r.command = to_vector(msg.command);
    r.limited = to_bools(msg.limited);
    r.flags = msg.flags;
    return r;
  }

  /// Writes a command through `writer` (default: the harness's strength-20 writer).
  void command(unsigned long long k, const Eigen::VectorXd& u,
               const std::string& controller_id = "tester",
               cdlab::dds::Writer<cdlab_msg_ActuatorCommand>* writer = nullptr) {
    cdlab::dds::Sample<cdlab_msg_ActuatorCommand> c;
    cdlab::dds::assign_string(c->run_id, run_id_);
    c->k = k;
    cdlab::dds::assign_string(c->controller_id, controller_id);
    cdlab::dds::assign(c->u, u);
    (writer != nullptr ? *writer : *commands_).write(c);
    if (writer == nullptr) {
      last_command_.emplace();
      auto& last = **last_command_;
      cdlab::dds::assign_string(last.run_id, run_id_);
      last.k = k;
      cdlab::dds::assign_string(last.controller_id, controller_id);
      cdlab::dds::assign(last.u, u);
    }
  }

  /// Runs closed-loop samples `from` .. `to` - 1 with u = `gain` y (Profile k, command k,
  /// AppliedInput k); the Profiles are returned. Fails the test when one does not come.
  std::vector<ProfileRecord> closed_loop(unsigned long long from, unsigned long long to,
                                         double gain = -0.5) {
    std::vector<ProfileRecord> out;
    for (unsigned long long k = from; k < to; ++k) {
      auto p = profile(k);
      if (!p) {
        ADD_FAILURE() << "no Profile " << k;
        return out;
      }
      command(k, gain * p->y);
      const auto a = next_applied();
      if (!a || a->k != k) {
        ADD_FAILURE() << "no AppliedInput " << k;
        return out;
      }
      out.push_back(std::move(*p));
    }
    return out;
  }

  /// True when neither a Profile nor an AppliedInput arrives for `quiet`.
  ::testing::AssertionResult stays_quiet(std::chrono::milliseconds quiet) {
    const auto deadline = Clock::now() + quiet;
    while (Clock::now() < deadline) {
      if (profile_.take())
        return ::testing::AssertionFailure() << "Profile " << profile_.sample().k
                                             << (profile_.sample().repeat ? " (repeat)" : "");
      if (applied_.take())
        return ::testing::AssertionFailure() << "AppliedInput " << applied_.sample().k;
      ws_profile_.wait(10ms);
    }
    return ::testing::AssertionSuccess();
  }

  int repeats() const { return repeats_; }
  /// Run id of the commands and Controls (set by reset(); for a standalone plant, by hand).
  void set_run_id(const std::string& run_id) { run_id_ = run_id; }
  const std::string& run_id() const { return run_id_; }

 private:
  std::string partition_;
  cdlab::dds::Participant p_;
  cdlab::dds::Writer<cdlab_msg_Control> control_writer_;
  cdlab::dds::Subscription<cdlab_msg_Status> status_;
  cdlab::dds::Subscription<cdlab_msg_Profile> profile_;
  cdlab::dds::Subscription<cdlab_msg_AppliedInput> applied_;
  std::optional<cdlab::dds::Writer<cdlab_msg_ActuatorCommand>> commands_;
  cdlab::dds::WaitSet ws_status_, ws_profile_, ws_applied_;
  cdlab::dds::Sample<cdlab_msg_Control> last_control_;
  std::optional<cdlab::dds::Sample<cdlab_msg_ActuatorCommand>> last_command_;
  std::vector<StatusRecord> statuses_;
  std::string run_id_ = "test";
  unsigned long long seq_ = 0;
  long long last_k_ = -1;
  int repeats_ = 0;
  // Declared last: destroyed first, so the plant stops before our endpoints go away.
  std::optional<cdlab::orchestrator::ChildProcess> plant_;
};

}  // namespace plant_test
