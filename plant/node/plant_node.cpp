#include "plant_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace cdlab::plant_node {

namespace {

using Clock = std::chrono::steady_clock;
using dds::Answer;

constexpr const char* kHoldingDetail = "no live command writer; holding the last applied input";

std::string text_or_empty(const char* s) { return std::string(dds::text(s)); }

std::string_view cut(std::string_view id) { return plant::CommandGuard::cut(id); }

}  // namespace

PlantNode::PlantNode(const PlantNodeOptions& options)
    : dds::Component(options.id, options.dds),
      options_(options),
      profile_writer_(participant()),
      commands_(participant()),
      applied_writer_(participant()),
      refusal_writer_(participant()),
      life_(options.realtime),
      observed_(participant()) {
  if (!(options_.speed > 0.0)) throw std::invalid_argument("--speed must be > 0");
  if (options_.timeout_ms < 1) throw std::invalid_argument("--timeout-ms must be >= 1");
  attach(commands_.condition());
  count_published(profile_writer_);
  count_published(applied_writer_);
  count_published(refusal_writer_);
}

std::string PlantNode::state() const { return plant::to_string(life_.state()); }

std::optional<Answer> PlantNode::refused(plant::PlantVerb verb) const {
  plant::PlantLifecycle probe = life_;  // a copy: looks without moving
  if (auto r = probe.apply(verb)) return Answer::refuse(r->message());
  return std::nullopt;
}

std::optional<Answer> PlantNode::move(plant::PlantVerb verb) {
  if (auto r = life_.apply(verb)) return Answer::refuse(r->message());
  return std::nullopt;
}

void PlantNode::event(plant::PlantVerb verb) {
  if (auto r = life_.apply(verb)) throw std::logic_error("plant lifecycle: " + r->message());
}

void PlantNode::arm(config::Scenario scenario, std::uint64_t seed, const plant::ArmSetup& setup,
                    const std::string& run) {
  // Everything that can fail comes first: a refused RESET leaves the plant in its run.
  auto settings = plant::scenario_plant_settings(scenario, setup.constraint_set);
  auto plant = std::make_unique<plant::PlantSimulator>(std::move(settings));
  plant::reset_for_arm(*plant, scenario, seed, setup);

  // Committed: the previous arm is over.
  report_refusals();
  guard_.clear_tallies();  // the timeline is the accepted RESET's (on_reset)
  tally_run_ = run;
  refused_pending_ = false;
  arm_name_ = setup.arm;
  owned_ = false;
  pause_at_ = 0;
  pending_ = false;
  repeated_k_ = -1;
  until_ = 0;
  plant_ = std::move(plant);
  scenario_ = std::move(scenario);
  adopt_run(run);
  set_sample(0);
  const std::string& run_id = this->run_id();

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
  dds::reserve(commands_.sample().u, un);
  pending_u_ = Eigen::VectorXd::Zero(n);
  no_limits_ = Eigen::Array<bool, Eigen::Dynamic, 1>::Constant(n, false);
  pending_who_.reserve(64);
  last_who_.reserve(64);
  last_who_.clear();
  const double ts = plant_->settings().ts;
  period_ = std::chrono::nanoseconds(static_cast<long long>(ts / options_.speed * 1e9));
  if (period_.count() < 1) period_ = std::chrono::nanoseconds(1);
  event(plant::PlantVerb::reset);
}

void PlantNode::start(unsigned long long until_sample) {
  if (auto r = life_.apply(plant::PlantVerb::start)) throw std::logic_error(r->message());
  until_ = until_sample;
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
  if (timeline_ && !repeat) timeline_->mark(dds::TimelineEvent::profile_write, profile_->k);
  profile_writer_.write(profile_);
  if (timeline_ && !repeat) timeline_->mark(dds::TimelineEvent::profile_written, profile_->k);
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
  if (timeline_) timeline_->mark(dds::TimelineEvent::applied_write, applied_->k);
  applied_writer_.write(applied_);
  if (timeline_) timeline_->mark(dds::TimelineEvent::applied_written, applied_->k);
  if (until_ > 0 && applied_->k + 1 >= until_) {
    // The arm's last sample is applied: nothing past it is produced (the orchestrator owns
    // the end).
    event(plant::PlantVerb::finish);
    report_refusals();
    status(cdlab_msg_STATUS_HEARTBEAT, "finished",
           "arm finished after sample " + std::to_string(applied_->k));
    return;
  }
  try {
    p.advance();
  } catch (const std::exception& e) {
    // The integrator cannot go on (e.g. CVODE failed): one FAULT and a heartbeat "fault", then
    // no Profile until RESET, so repeated Profiles neither repeat the error nor look like
    // progress.
    event(plant::PlantVerb::fail);
    const std::string why = "integration from sample " + std::to_string(p.sample()) +
                            " failed: " + e.what() + "; the plant stopped (RESET to go on)";
    fault(why);
    status(cdlab_msg_STATUS_HEARTBEAT, "fault", why);
    return;
  }
  if (timeline_) timeline_->mark(dds::TimelineEvent::integrated, applied_->k);
  set_sample(static_cast<unsigned long long>(p.sample()));
  // Profile k + 1 carries the input held on [t_k, t_k+1) and its limit mask.
  profile_->limited._length = applied_->limited._length;
  std::copy_n(applied_->limited._buffer, applied_->limited._length, profile_->limited._buffer);
  if (lockstep_clock() && pause_at_ > 0 &&
      static_cast<unsigned long long>(p.sample()) >= pause_at_) {
    // Profile k is published on resume.
    if (life_.state() != plant::PlantState::paused) event(plant::PlantVerb::reach_pause);
    status(cdlab_msg_STATUS_HEARTBEAT, "paused",
           "paused before sample " + std::to_string(p.sample()));
    return;
  }
  publish_profile(false);
}

void PlantNode::step_with(const Eigen::Ref<const Eigen::VectorXd>& command,
                          const char* controller_id, unsigned long long command_k) {
  const auto& r = plant_->apply(command);
  if (timeline_) timeline_->mark(dds::TimelineEvent::limits_done, command_k);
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
    fault(why);
    if (last_who_.empty()) last_who_ = controller_id;
    finish_step(flags, why.c_str());
    return;
  }
  note_source(controller_id);
  last_who_ = controller_id;
  dds::assign(applied_->command, command);
  finish_step(flags, "");
}

void PlantNode::step_held(std::uint32_t flags, const char* reason) {
  dds::assign(applied_->limited, no_limits_);
  applied_->command._length = 0;  // no command: the held input is applied
  finish_step(flags, reason);
}

bool PlantNode::take_command() {
  dds_sample_info_t info;
  while (commands_.take(info)) {
    // Compared as views: a std::string of the id would allocate on every sample (ids > 15 chars).
    if (std::string_view(run_id()) != dds::text(last_command().run_id)) continue;  // another run
    owned_ = info.instance_state == DDS_IST_ALIVE;
    if (info.valid_data) return true;
  }
  return false;
}

void PlantNode::update_holding() {
  const bool none = !owned_ || commands_.reader().alive_writers() == 0;
  if (none && life_.state() == plant::PlantState::running) {
    event(plant::PlantVerb::lose_writer);
    status(cdlab_msg_STATUS_HEARTBEAT, "holding", kHoldingDetail);
  } else if (!none) {
    regain_writer();
  }
}

void PlantNode::regain_writer() {
  if (life_.state() == plant::PlantState::holding) event(plant::PlantVerb::regain_writer);
}

// ------------------------------------------------------------------------------ commands

void PlantNode::drop_commands() {
  while (take_command()) {
  }
}

void PlantNode::lockstep_commands() {
  while (lockstep_clock() && take_command()) {
    const auto k = static_cast<unsigned long long>(plant_->sample());
    const auto kc = last_command().k;
    const char* who = last_command().controller_id != nullptr ? last_command().controller_id : "";
    switch (guard_.judge_lockstep(who, kc, k, repeated_k_)) {
      case plant::LockstepVerdict::apply:
        regain_writer();
        if (timeline_) {
          timeline_->mark_at(dds::TimelineEvent::plant_wake, kc, wake_ns_);
          timeline_->mark(dds::TimelineEvent::command_taken, kc);
        }
        step_with(dds::view(last_command().u), who, kc);
        break;
      case plant::LockstepVerdict::hold_refused:
        refuse_source(who, kc);
        regain_writer();
        dds::assign(applied_->limited, no_limits_);
        applied_->command._length = 0;
        finish_step(cdlab_msg_APPLIED_REJECTED, refused_reason_.c_str());
        break;
      case plant::LockstepVerdict::duplicate:
        break;
      case plant::LockstepVerdict::count_refused:
        refuse_source(who, kc);
        break;
      case plant::LockstepVerdict::stale:
      case plant::LockstepVerdict::future:
        fault(std::string(kc < k ? "stale" : "future") + " command for sample " +
              std::to_string(kc) + " while at " + std::to_string(k) + " from " + who +
              "; ignored, waiting for " + std::to_string(k));
        break;
    }
  }
}

void PlantNode::lockstep_timeout() {
  if (!life_.lockstep()) return;  // paused: Profile K waits for RESUME
  if (Clock::now() - last_profile_ < std::chrono::milliseconds(options_.timeout_ms)) return;
  update_holding();
  publish_profile(true);
}

void PlantNode::realtime_commands() {
  const Eigen::Index n = pending_u_.size();
  while (take_command()) {
    const auto u = dds::view(last_command().u);
    const char* who = last_command().controller_id != nullptr ? last_command().controller_id : "";
    if (!guard_.allows(who, static_cast<unsigned long long>(plant_->sample()))) {
      refuse_source(who, last_command().k);
      refused_pending_ = true;
      continue;
    }
    int bad = -1;
    const plant::RejectReason why =
        plant::ActuatorLimiter::check_command(u, static_cast<int>(n), bad);
    if (why != plant::RejectReason::none) {
      // Only valid commands may become "the latest"; the bad one is reported and dropped.
      std::string detail = plant::to_string(why);
      if (why == plant::RejectReason::wrong_length)
        detail +=
            " (" + std::to_string(u.size()) + " values for " + std::to_string(n) + " actuators)";
      else
        detail += " at actuator " + std::to_string(bad);
      fault("rejected command for sample " + std::to_string(last_command().k) + " from " + who +
            ": " + detail + "; keeping the latest valid command");
      continue;
    }
    pending_u_ = u;
    pending_k_ = last_command().k;
    pending_who_ = who;
    pending_ = true;
  }
}

void PlantNode::paced_ticks() {
  auto now = Clock::now();
  while (now >= next_tick_ && life_.paced()) {
    if (life_.pacing() == plant::PlantPacing::open_loop) {
      step_held(cdlab_msg_APPLIED_OPEN_LOOP, "open loop: holding the applied input");
    } else {
      update_holding();
      if (pending_) {
        pending_ = false;
        refused_pending_ = false;
        step_with(pending_u_, pending_who_.c_str(), pending_k_);
      } else if (refused_pending_) {
        refused_pending_ = false;
        step_held(cdlab_msg_APPLIED_REJECTED, refused_reason_.c_str());
      } else if (life_.state() == plant::PlantState::holding) {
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

// ------------------------------------------------------------------------------ guard

void PlantNode::observe_controls() {
  while (observed_.take()) {
    const cdlab_msg_Control& c = observed_.sample();
    plant::GuardSwitch verb;
    switch (c.command) {
      case cdlab_msg_CONTROL_IDENTIFY:
        verb = plant::GuardSwitch::identify;
        break;
      case cdlab_msg_CONTROL_ACTIVATE:
        verb = plant::GuardSwitch::activate;
        break;
      case cdlab_msg_CONTROL_DEACTIVATE:
        verb = plant::GuardSwitch::deactivate;
        break;
      default:
        // RESET too: only one the plant accepted begins a timeline (on_reset). The orchestrator
        // sends the switches after the RESET's answers, so none comes before its RESET here.
        continue;
    }
    guarded("Control", [&] {
      (void)guard_.observe(verb, dds::text(c.run_id), c.seq, dds::text(c.target), id(),
                           c.at_sample);
    });
  }
}

void PlantNode::refuse_source(const char* who, unsigned long long command_k) {
  const auto k = static_cast<unsigned long long>(plant_->sample());
  const bool first = guard_.refuse(who, k);
  reported_ = false;
  refused_reason_ = "refused command for sample " + std::to_string(command_k) + " from '" +
                    std::string(cut(who)) + "': the plant takes commands from " +
                    guard_.allowed_at(k) + " at sample " + std::to_string(k) +
                    "; holding the last applied input";
  if (first) {
    std::fprintf(stderr, "%s: %s\n", id().c_str(), refused_reason_.c_str());
    info("command guard: " + refused_reason_ + " (further ones are counted)");
  }
}

void PlantNode::report_refusals() {
  if (reported_) return;
  reported_ = true;
  const auto publish = [&](const std::string& who, unsigned long long count,
                           unsigned long long first_k, unsigned long long last_k) {
    dds::assign_string(refusal_->run_id, tally_run_);
    dds::assign_string(refusal_->arm, arm_name_);
    dds::assign_string(refusal_->source, who);
    refusal_->count = count;
    refusal_->first_k = first_k;
    refusal_->last_k = last_k;
    refusal_writer_.write(refusal_);
    // For people reading the log and the record's events; the orchestrator reads the topic.
    info("refused " + std::to_string(count) + " command(s) from '" + who + "' in arm " + arm_name_ +
         " (samples " + std::to_string(first_k) + ".." + std::to_string(last_k) + ")");
  };
  for (const auto& t : guard_.tallies()) publish(t.id, t.count, t.first_k, t.last_k);
  if (guard_.others() > 0) publish("(others)", guard_.others(), 0, 0);
}

void PlantNode::note_source(const char* who) {
  if (last_who_.empty() || last_who_ == who) return;
  info("sample " + std::to_string(plant_->sample()) + ": commands from '" + std::string(cut(who)) +
       "' (until now from '" + last_who_ + "')");
}

// ------------------------------------------------------------------------------ control

Answer PlantNode::on_reset(const cdlab_msg_Control& c) {
  // Parsed and built before anything changes: a RESET that cannot be used is refused and the
  // plant stays in its run and state (the Component puts the run id back).
  config::Scenario s = config::parse_scenario(text_or_empty(c.scenario_toml), "<control>");
  plant::ArmSetup setup;
  setup.arm = text_or_empty(c.arm);
  if (setup.arm.empty()) setup.arm = "identification";
  setup.constraint_set = text_or_empty(c.constraint_set);
  if (setup.constraint_set.empty()) setup.constraint_set = s.identification.constraint_set;
  setup.disturbance_on = c.disturbance_on;
  setup.noise_on = c.noise_on;
  if (run_id().size() > plant::CommandGuard::kMaxRunIdLength)
    return Answer::refuse("RESET refused: run id of " + std::to_string(run_id().size()) +
                          " characters (at most " +
                          std::to_string(plant::CommandGuard::kMaxRunIdLength) + ")");
  arm(std::move(s), c.seed, setup, run_id());
  guard_.begin(run_id(), c.seq);
  return Answer::ready("armed: run " + run_id() + ", arm " + setup.arm + ", " +
                       setup.constraint_set + ", seed " + std::to_string(c.seed) +
                       (setup.disturbance_on ? ", disturbance on" : "") +
                       (setup.noise_on ? ", noise on" : ""));
}

Answer PlantNode::on_start(const cdlab_msg_Control& c) {
  if (auto no = refused(plant::PlantVerb::start)) return *no;
  start(c.until_sample);
  return Answer::ready(
      std::string(options_.realtime ? "clock started (real time)" : "clock started (lockstep)") +
      (c.until_sample > 0 ? ", until sample " + std::to_string(c.until_sample) : std::string()));
}

Answer PlantNode::on_pause(const cdlab_msg_Control& c) {
  if (auto no = refused(plant::PlantVerb::pause)) return *no;
  const auto k = static_cast<unsigned long long>(plant_->sample());
  const bool published = life_.lockstep();  // Profile k is out (not held by a pause)
  if (c.at_sample < k || (c.at_sample == k && published))
    return Answer::refuse("PAUSE refused: sample " + std::to_string(c.at_sample) +
                          " has passed (at " + std::to_string(k) + ")");
  event(plant::PlantVerb::pause);
  pause_at_ = c.at_sample;
  return Answer::ready("will pause before sample " + std::to_string(c.at_sample));
}

Answer PlantNode::on_resume(const cdlab_msg_Control&) {
  const bool open_loop = life_.paced() && life_.pacing() == plant::PlantPacing::open_loop;
  const bool paused = life_.state() == plant::PlantState::paused;
  if (auto no = move(plant::PlantVerb::resume)) return *no;
  if (open_loop) {
    // Back to closed loop at the current sample; controllers answer this Profile.
    pending_ = false;
    next_tick_ = Clock::now() + period_;
    publish_profile(true);
    return Answer::ready("closed loop resumed at sample " + std::to_string(plant_->sample()));
  }
  pause_at_ = 0;
  if (paused) {
    publish_profile(false);
    return Answer::ready("resumed at sample " + std::to_string(plant_->sample()));
  }
  return Answer::ready("not paused; pending pause cleared");
}

Answer PlantNode::on_open_loop(const cdlab_msg_Control&) {
  const bool armed = life_.state() == plant::PlantState::armed;
  if (auto no = move(plant::PlantVerb::open_loop)) return *no;
  if (armed) publish_profile(false);
  next_tick_ = Clock::now() + period_;
  return Answer::ready("open loop from sample " + std::to_string(plant_->sample()));
}

Answer PlantNode::on_set_constraints(const cdlab_msg_Control& c) {
  if (auto no = refused(plant::PlantVerb::set_constraints)) return *no;
  const std::string name = text_or_empty(c.constraint_set);
  plant_->set_constraints(scenario_->constraint_set(name));
  return Answer::ready("constraint set " + name);
}

Answer PlantNode::end_arm(unsigned long long end) {
  const auto k = static_cast<unsigned long long>(plant_->sample());
  if (life_.state() == plant::PlantState::finished)
    return Answer::ready("finished already after sample " + std::to_string(applied_->k) +
                         " (STOP at sample " + std::to_string(end) + ")");
  event(plant::PlantVerb::stop_at);
  if (k < end) {
    // Sample end - 1 is not applied yet: the arm runs on to it, as START's until_sample would.
    if (until_ == 0 || end < until_) until_ = end;
    return Answer::ready("will finish after sample " + std::to_string(end - 1) + " (at sample " +
                         std::to_string(k) + ")");
  }
  // Samples end .. k - 1 were applied already: they are past the arm's end, and nothing more
  // is produced. The arm's state is kept (finished, not idle) until the next RESET.
  event(plant::PlantVerb::finish);
  pause_at_ = 0;
  pending_ = false;
  report_refusals();
  return Answer::ready("arm ended at sample " + std::to_string(end) + " (STOP at sample " +
                       std::to_string(end) + "); the plant was at sample " + std::to_string(k));
}

Answer PlantNode::on_stop(const cdlab_msg_Control& c) {
  // STOP with at_sample E: the orchestrator ends a running arm early (it settled).
  if (c.at_sample > 0 && (life_.clock_runs() || life_.state() == plant::PlantState::finished))
    return end_arm(c.at_sample);
  report_refusals();
  const plant::PlantState was = life_.state();
  event(plant::PlantVerb::stop);
  pause_at_ = 0;
  return Answer::ready(was != plant::PlantState::idle && was != plant::PlantState::fault
                           ? "stopped at sample " + std::to_string(plant_ ? plant_->sample() : 0)
                           : "idle");
}

// ------------------------------------------------------------------------------ loop

std::chrono::nanoseconds PlantNode::wait_budget() const {
  std::chrono::nanoseconds budget = std::chrono::milliseconds(100);
  const auto now = Clock::now();
  if (lockstep_clock()) {
    const auto due = last_profile_ + std::chrono::milliseconds(options_.timeout_ms);
    budget = std::min<std::chrono::nanoseconds>(budget, due - now);
  } else if (life_.paced()) {
    budget = std::min<std::chrono::nanoseconds>(budget, next_tick_ - now);
  }
  return std::max<std::chrono::nanoseconds>(budget, std::chrono::nanoseconds(0));
}

void PlantNode::on_wake() {
  if (timeline_) wake_ns_ = dds::SampleTimeline::now();
  // Before any command is taken: who may steer (Controls are written before the START or
  // RESUME that lets the commands come).
  observe_controls();
  if (lockstep_clock()) {
    lockstep_commands();
    lockstep_timeout();
  } else if (life_.paced() && life_.pacing() == plant::PlantPacing::realtime) {
    realtime_commands();
    paced_ticks();
  } else if (life_.paced()) {
    drop_commands();  // nobody steers the plant in open loop
    paced_ticks();
  } else {
    drop_commands();  // idle, armed, finished, fault
  }
}

}  // namespace cdlab::plant_node
