#include "plant_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace cdlab::plant_node {

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kHoldingDetail = "no live command writer; holding the last applied input";
// Wake at least this often so heartbeats (500 ms) stay on time.
constexpr auto kMaxWait = std::chrono::milliseconds(100);
// Consecutive failing loop iterations on DDS calls before the node gives up.
constexpr int kMaxDdsErrors = 20;

const char* text_or_empty(const char* s) { return s != nullptr ? s : ""; }

const char* command_name(cdlab_msg_ControlCommand c) {
  switch (c) {
    case cdlab_msg_CONTROL_RESET:
      return "RESET";
    case cdlab_msg_CONTROL_IDENTIFY:
      return "IDENTIFY";
    case cdlab_msg_CONTROL_ACTIVATE:
      return "ACTIVATE";
    case cdlab_msg_CONTROL_DEACTIVATE:
      return "DEACTIVATE";
    case cdlab_msg_CONTROL_OPEN_LOOP:
      return "OPEN_LOOP";
    case cdlab_msg_CONTROL_SET_CONSTRAINTS:
      return "SET_CONSTRAINTS";
    case cdlab_msg_CONTROL_SHUTDOWN:
      return "SHUTDOWN";
  }
  return "UNKNOWN";
}

}  // namespace

PlantNode::PlantNode(const PlantNodeOptions& options)
    : dds::Node(options.id, options.dds),
      options_(options),
      profile_topic_(participant()),
      command_topic_(participant()),
      applied_topic_(participant()),
      profile_writer_(participant(), profile_topic_),
      command_reader_(participant(), command_topic_),
      applied_writer_(participant(), applied_topic_) {
  if (!(options_.speed > 0.0)) throw std::invalid_argument("--speed must be > 0");
  if (options_.timeout_ms < 1) throw std::invalid_argument("--timeout-ms must be >= 1");
  waitset().attach(command_reader_.condition(), dds::kTokenData);
}

std::string PlantNode::state_word() const {
  switch (mode_) {
    case Mode::idle:
      return "idle";
    case Mode::armed:
      return "armed";
    case Mode::lockstep:
    case Mode::realtime:
    case Mode::open_loop:
      return holding_ ? "holding" : "running";
  }
  return "idle";
}

void PlantNode::arm(config::Scenario scenario, std::uint64_t seed,
                    const experiment::ArmSetup& setup, const std::string& run_id) {
  // Whatever happens below, the previous run is over.
  mode_ = Mode::idle;
  holding_ = false;
  paused_ = false;
  pause_at_ = 0;
  pending_ = false;
  repeated_k_ = -1;
  auto settings = experiment::plant_settings(scenario, setup.constraint_set);
  auto plant = std::make_unique<plant::PlantSimulator>(std::move(settings));
  experiment::reset_plant(*plant, scenario, seed, setup);
  plant_ = std::move(plant);
  scenario_ = std::move(scenario);
  set_run_id(run_id);
  set_sample(0);

  // Size every per-sample buffer once for this run.
  const int n = plant_->settings().n;
  const auto un = static_cast<std::uint32_t>(n);
  dds::assign_string(profile_->run_id, run_id);
  dds::reserve(profile_->y, un);
  dds::reserve(profile_->y_clean, un);
  dds::reserve(profile_->u_applied, un);
  dds::reserve(profile_->limited, un);
  dds::assign_string(applied_->run_id, run_id);
  dds::reserve(applied_->u, un);
  dds::reserve(applied_->limited, un);
  dds::reserve(applied_->command, un);
  dds::assign_string(applied_->reason, "");
  dds::reserve(command_->u, un);
  pending_u_ = Eigen::VectorXd::Zero(n);
  no_limits_ = Eigen::Array<bool, Eigen::Dynamic, 1>::Constant(n, false);
  pending_who_.reserve(64);
  last_who_.reserve(64);
  last_who_.clear();
  const double ts = plant_->settings().ts;
  period_ = std::chrono::nanoseconds(static_cast<long long>(ts / options_.speed * 1e9));
  if (period_.count() < 1) period_ = std::chrono::nanoseconds(1);
  mode_ = Mode::armed;
}

void PlantNode::start() {
  if (!plant_ || mode_ == Mode::idle) throw std::logic_error("plant is not armed: RESET first");
  mode_ = options_.realtime ? Mode::realtime : Mode::lockstep;
  next_tick_ = Clock::now() + period_;
  publish_profile(false);
}

void PlantNode::publish_profile(bool repeat) {
  const auto& p = *plant_;
  profile_->k = static_cast<unsigned long long>(p.sample());
  profile_->t = p.time();
  dds::assign(profile_->y, p.measure());
  dds::assign(profile_->y_clean, p.noise_free_output());
  dds::assign(profile_->u_applied, p.applied_input());
  if (p.sample() == 0) dds::assign(profile_->limited, no_limits_);
  // For k > 0, `limited` was set by finish_step for the input just applied.
  profile_->repeat = repeat;
  profile_writer_.write(profile_);
  last_profile_ = Clock::now();
  if (repeat) repeated_k_ = static_cast<long long>(p.sample());
}

void PlantNode::finish_step(std::uint32_t flags, const char* reason) {
  auto& p = *plant_;
  applied_->k = static_cast<unsigned long long>(p.sample());
  applied_->t = p.time();
  dds::assign_string(applied_->controller_id, last_who_);
  dds::assign(applied_->u, p.applied_input());
  applied_->flags = flags;
  dds::assign_string(applied_->reason, reason);
  applied_writer_.write(applied_);
  p.advance();
  set_sample(static_cast<unsigned long long>(p.sample()));
  // Profile k + 1 carries the input held on [t_k, t_k+1) and its limit mask.
  profile_->limited._length = applied_->limited._length;
  std::copy_n(applied_->limited._buffer, applied_->limited._length, profile_->limited._buffer);
  if (mode_ == Mode::lockstep && pause_at_ > 0 &&
      static_cast<unsigned long long>(p.sample()) >= pause_at_) {
    paused_ = true;  // Profile k is published on resume
    status(cdlab_msg_STATUS_HEARTBEAT, "paused", "paused before sample " + std::to_string(p.sample()),
           0, static_cast<unsigned long long>(p.sample()));
    return;
  }
  publish_profile(false);
}

void PlantNode::step_with(const Eigen::Ref<const Eigen::VectorXd>& command,
                          const char* controller_id, unsigned long long command_k) {
  const auto& r = plant_->apply(command);
  std::uint32_t flags = 0;
  if (r.info.minmax_clipped) flags |= cdlab_msg_APPLIED_MINMAX_CLIPPED;
  if (r.info.bending_enforced) flags |= cdlab_msg_APPLIED_BENDING_ENFORCED;
  dds::assign(applied_->limited, r.info.limited);
  if (r.status == plant::LimitStatus::rejected) {
    flags |= cdlab_msg_APPLIED_REJECTED;
    applied_->command._length = 0;  // none of it is applied, only the held input
    // The held input stays attributed to whoever produced it; the reason names the culprit.
    std::string why = "rejected command for sample " + std::to_string(command_k) + " from " +
                      controller_id + ": " + plant::to_string(r.info.reason);
    if (r.info.reason == plant::RejectReason::wrong_length) {
      why += " (" + std::to_string(command.size()) + " values for " +
             std::to_string(plant_->settings().n) + " actuators)";
    } else {
      why += " at actuator " + std::to_string(r.info.bad_index);
    }
    why += "; holding the last valid input";
    safe_fault(why);
    if (last_who_.empty()) last_who_ = controller_id;
    finish_step(flags, why.c_str());
    return;
  }
  last_who_ = controller_id;
  dds::assign(applied_->command, command);
  finish_step(flags, "");
}

void PlantNode::step_held(std::uint32_t flags, const char* reason) {
  dds::assign(applied_->limited, no_limits_);
  applied_->command._length = 0;  // no command: the held input is applied
  finish_step(flags, reason);
}

void PlantNode::safe_fault(const std::string& detail) {
  std::fprintf(stderr, "%s: fault: %s\n", component().c_str(), detail.c_str());
  fault(detail);
}

void PlantNode::update_holding() {
  const bool none = command_reader_.alive_writers() == 0;
  if (none && !holding_) {
    holding_ = true;
    status(cdlab_msg_STATUS_HEARTBEAT, "holding", kHoldingDetail, 0,
           static_cast<unsigned long long>(plant_->sample()));
  } else if (!none) {
    holding_ = false;
  }
}

// ------------------------------------------------------------------------------ commands

void PlantNode::drop_commands() {
  while (command_reader_.take_valid(command_)) {
  }
}

void PlantNode::lockstep_commands() {
  while (mode_ == Mode::lockstep && command_reader_.take_valid(command_)) {
    if (run_id() != text_or_empty(command_->run_id)) continue;  // another run's data
    const auto k = static_cast<unsigned long long>(plant_->sample());
    const auto kc = command_->k;
    const char* who = text_or_empty(command_->controller_id);
    if (kc == k) {
      holding_ = false;
      step_with(dds::view(command_->u), who, kc);
      continue;
    }
    // A controller that answered k re-sends it when Profile k is repeated; if the first copy
    // already moved the plant on, the second is a harmless duplicate, not a fault.
    if (kc + 1 == k && repeated_k_ == static_cast<long long>(kc)) continue;
    safe_fault(std::string(kc < k ? "stale" : "future") + " command for sample " +
               std::to_string(kc) + " while at " + std::to_string(k) + " from " + who +
               "; ignored, waiting for " + std::to_string(k));
  }
}

void PlantNode::lockstep_timeout() {
  if (paused_) return;
  if (Clock::now() - last_profile_ < std::chrono::milliseconds(options_.timeout_ms)) return;
  update_holding();
  publish_profile(true);
}

void PlantNode::realtime_commands() {
  const Eigen::Index n = pending_u_.size();
  while (command_reader_.take_valid(command_)) {
    if (run_id() != text_or_empty(command_->run_id)) continue;
    const auto u = dds::view(command_->u);
    const char* who = text_or_empty(command_->controller_id);
    if (u.size() != n || !u.allFinite()) {
      // Only valid commands may become "the latest"; the bad one is reported and dropped.
      std::string why;
      if (u.size() != n) {
        why = "wrong_length (" + std::to_string(u.size()) + " values for " + std::to_string(n) +
              " actuators)";
      } else {
        Eigen::Index i = 0;
        while (std::isfinite(u(i))) ++i;
        why = std::string(std::isnan(u(i)) ? "not_a_number" : "infinite") + " at actuator " +
              std::to_string(i);
      }
      safe_fault("rejected command for sample " + std::to_string(command_->k) + " from " + who +
                 ": " + why + "; keeping the latest valid command");
      continue;
    }
    pending_u_ = u;
    pending_k_ = command_->k;
    pending_who_ = who;
    pending_ = true;
  }
}

void PlantNode::paced_ticks() {
  auto now = Clock::now();
  while (now >= next_tick_ && (mode_ == Mode::realtime || mode_ == Mode::open_loop)) {
    if (mode_ == Mode::open_loop) {
      holding_ = false;
      step_held(cdlab_msg_APPLIED_OPEN_LOOP, "open loop: holding the applied input");
    } else {
      update_holding();
      if (pending_) {
        pending_ = false;
        step_with(pending_u_, pending_who_.c_str(), pending_k_);
      } else if (holding_) {
        step_held(cdlab_msg_APPLIED_HELD_NO_OWNER, kHoldingDetail);
      } else {
        step_held(0, "no new command: holding the last applied input");
      }
    }
    next_tick_ += period_;
    now = Clock::now();
    // After a stall of many periods, resume the pace from now instead of racing to catch up.
    if (now - next_tick_ > 10 * period_) next_tick_ = now + period_;
  }
}

// ------------------------------------------------------------------------------ control

void PlantNode::answer(bool ok, const std::string& detail, unsigned long long seq) {
  last_answer_ok_ = ok;
  last_answer_detail_ = detail;
  const auto k = plant_ ? static_cast<unsigned long long>(plant_->sample()) : 0ull;
  if (ok) {
    status(cdlab_msg_STATUS_READY, state_word(), detail, seq, k);
  } else {
    std::fprintf(stderr, "%s: refused: %s\n", component().c_str(), detail.c_str());
    status(cdlab_msg_STATUS_FAULT, "fault", detail, seq, k);
  }
}

void PlantNode::handle_controls() {
  while (control().take_valid(control_)) {
    if (!targets_me(*control_)) continue;
    handle_control(*control_);
    if (stop_requested()) return;
  }
}

void PlantNode::on_reset(const cdlab_msg_Control& c) {
  const std::string run = text_or_empty(c.run_id);
  try {
    config::Scenario s = config::parse_scenario(text_or_empty(c.scenario_toml), "<control>");
    experiment::ArmSetup setup;
    setup.arm = text_or_empty(c.arm);
    if (setup.arm.empty()) setup.arm = "identification";
    setup.constraint_set = text_or_empty(c.constraint_set);
    if (setup.constraint_set.empty()) setup.constraint_set = s.identification.constraint_set;
    setup.disturbance_on = c.disturbance_on;
    setup.noise_on = c.noise_on;
    arm(std::move(s), c.seed, setup, run);
    answer(true,
           "armed: run " + run + ", arm " + setup.arm + ", " + setup.constraint_set + ", seed " +
               std::to_string(c.seed) + (setup.disturbance_on ? ", disturbance on" : "") +
               (setup.noise_on ? ", noise on" : ""),
           c.seq);
  } catch (const config::ScenarioError& e) {
    mode_ = Mode::idle;
    set_run_id(run);
    answer(false, std::string("RESET refused: scenario ") + e.what(), c.seq);
  } catch (const std::exception& e) {
    mode_ = Mode::idle;
    set_run_id(run);
    answer(false, std::string("RESET refused: ") + e.what(), c.seq);
  }
}

void PlantNode::handle_control(const cdlab_msg_Control& c) {
  const std::string run = text_or_empty(c.run_id);
  const std::string target = text_or_empty(c.target);
  const bool exactly_me = target == component();
  if (c.command == cdlab_msg_CONTROL_SHUTDOWN) {
    answer(true, "shutting down", c.seq);
    request_stop();
    return;
  }
  // A repeated command (same run, same seq) is answered again but not executed twice; an
  // older one is ignored.
  if (run == last_control_run_ && c.seq <= last_control_seq_) {
    if (c.seq == last_control_seq_) answer(last_answer_ok_, last_answer_detail_, c.seq);
    return;
  }
  last_control_run_ = run;
  last_control_seq_ = c.seq;

  if (c.command == cdlab_msg_CONTROL_RESET) {
    on_reset(c);
    return;
  }
  if (c.command == cdlab_msg_CONTROL_IDENTIFY || c.command == cdlab_msg_CONTROL_DEACTIVATE ||
      (c.command == cdlab_msg_CONTROL_ACTIVATE && !exactly_me)) {
    // Addressed to every component; nothing for the plant to do.
    if (exactly_me) {
      answer(false, std::string(command_name(c.command)) + " is not a plant command", c.seq);
    } else {
      answer(true, std::string(command_name(c.command)) + ": nothing to do for the plant", c.seq);
    }
    return;
  }
  if (mode_ == Mode::idle || !plant_) {
    answer(false,
           std::string(command_name(c.command)) + " refused: plant is not armed (RESET first)",
           c.seq);
    return;
  }
  if (run != run_id()) {
    answer(false,
           std::string(command_name(c.command)) + " refused: it is for run " + run +
               ", the plant is armed for run " + run_id(),
           c.seq);
    return;
  }
  switch (c.command) {
    case cdlab_msg_CONTROL_ACTIVATE:
      if (mode_ == Mode::armed) {
        start();
        answer(true, options_.realtime ? "clock started (real time)" : "clock started (lockstep)",
               c.seq);
      } else if (mode_ == Mode::open_loop) {
        // Back to closed loop at the current sample; controllers answer this Profile.
        mode_ = options_.realtime ? Mode::realtime : Mode::lockstep;
        pending_ = false;
        next_tick_ = Clock::now() + period_;
        publish_profile(true);
        answer(true, "closed loop resumed at sample " + std::to_string(plant_->sample()), c.seq);
      } else if (mode_ == Mode::lockstep && c.at_sample > 0) {
        // Pause before Profile at_sample (live swap): refused when that sample has passed.
        const auto k = static_cast<unsigned long long>(plant_->sample());
        if (c.at_sample <= k) {
          answer(false, "pause refused: sample " + std::to_string(c.at_sample) +
                            " has passed (at " + std::to_string(k) + ")", c.seq);
        } else {
          pause_at_ = c.at_sample;
          answer(true, "will pause before sample " + std::to_string(c.at_sample), c.seq);
        }
      } else if (mode_ == Mode::lockstep && paused_) {
        paused_ = false;
        pause_at_ = 0;
        publish_profile(false);
        answer(true, "resumed at sample " + std::to_string(plant_->sample()), c.seq);
      } else {
        pause_at_ = 0;
        answer(true, "already running", c.seq);
      }
      return;
    case cdlab_msg_CONTROL_OPEN_LOOP:
      if (mode_ == Mode::armed) {
        mode_ = Mode::open_loop;
        publish_profile(false);
      }
      mode_ = Mode::open_loop;
      holding_ = false;
      next_tick_ = Clock::now() + period_;
      answer(true, "open loop from sample " + std::to_string(plant_->sample()), c.seq);
      return;
    case cdlab_msg_CONTROL_SET_CONSTRAINTS:
      try {
        const std::string name = text_or_empty(c.constraint_set);
        plant_->set_constraints(scenario_->constraint_set(name));
        answer(true, "constraint set " + name, c.seq);
      } catch (const std::exception& e) {
        answer(false, std::string("SET_CONSTRAINTS refused: ") + e.what(), c.seq);
      }
      return;
    default:
      answer(false, std::string(command_name(c.command)) + " is not handled by the plant", c.seq);
      return;
  }
}

// ------------------------------------------------------------------------------ loop

std::chrono::nanoseconds PlantNode::wait_budget() const {
  std::chrono::nanoseconds budget = kMaxWait;
  const auto now = Clock::now();
  if (mode_ == Mode::lockstep) {
    const auto due = last_profile_ + std::chrono::milliseconds(options_.timeout_ms);
    budget = std::min<std::chrono::nanoseconds>(budget, due - now);
  } else if (mode_ == Mode::realtime || mode_ == Mode::open_loop) {
    budget = std::min<std::chrono::nanoseconds>(budget, next_tick_ - now);
  }
  return std::max<std::chrono::nanoseconds>(budget, std::chrono::nanoseconds(0));
}

int PlantNode::run() {
  install_signal_handlers();
  while (!stop_requested()) {
    try {
      waitset().wait(wait_budget());
      handle_controls();
      if (stop_requested()) break;
      switch (mode_) {
        case Mode::idle:
        case Mode::armed:
          drop_commands();
          break;
        case Mode::lockstep:
          lockstep_commands();
          lockstep_timeout();
          break;
        case Mode::realtime:
          realtime_commands();
          paced_ticks();
          break;
        case Mode::open_loop:
          drop_commands();  // nobody steers the plant in open loop
          paced_ticks();
          break;
      }
      heartbeat_if_due(state_word());
      consecutive_dds_errors_ = 0;
    } catch (const dds::DdsError& e) {
      // A DDS call failed: report it and go on; give up only if DDS keeps failing.
      std::fprintf(stderr, "%s: DDS error: %s\n", component().c_str(), e.what());
      if (++consecutive_dds_errors_ >= kMaxDdsErrors) {
        std::fprintf(stderr, "%s: DDS keeps failing (%d times in a row); exiting\n",
                     component().c_str(), consecutive_dds_errors_);
        return 1;
      }
      try {
        fault(std::string("DDS error: ") + e.what());
      } catch (const std::exception&) {
      }
    } catch (const std::exception& e) {
      try {
        safe_fault(e.what());
      } catch (const dds::DdsError& e2) {
        std::fprintf(stderr, "%s: cannot publish a fault: %s; exiting\n", component().c_str(),
                     e2.what());
        return 1;
      }
    }
  }
  return 0;
}

}  // namespace cdlab::plant_node
