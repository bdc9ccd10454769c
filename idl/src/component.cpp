#include "cdlab/dds/component.hpp"

#include "cdlab/dds/signals.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <optional>
#include <stdexcept>

#include "cdlab/dds/error.hpp"

namespace cdlab::dds {
namespace {

constexpr auto kHeartbeatPeriod = std::chrono::milliseconds(500);
constexpr auto kMaxWait = std::chrono::milliseconds(100);
constexpr int kMaxDdsErrors = 20;
constexpr dds_attach_t kControlToken = 1;
constexpr std::string_view kOrchestrator = "orchestrator";

}  // namespace

const char* verb_name(cdlab_msg_ControlCommand verb) {
  // One line a verb.
  // clang-format off
  switch (verb) {
    case cdlab_msg_CONTROL_RESET: return "RESET";
    case cdlab_msg_CONTROL_IDENTIFY: return "IDENTIFY";
    case cdlab_msg_CONTROL_ACTIVATE: return "ACTIVATE";
    case cdlab_msg_CONTROL_DEACTIVATE: return "DEACTIVATE";
    case cdlab_msg_CONTROL_OPEN_LOOP: return "OPEN_LOOP";
    case cdlab_msg_CONTROL_SET_CONSTRAINTS: return "SET_CONSTRAINTS";
    case cdlab_msg_CONTROL_SHUTDOWN: return "SHUTDOWN";
    case cdlab_msg_CONTROL_START: return "START";
    case cdlab_msg_CONTROL_PAUSE: return "PAUSE";
    case cdlab_msg_CONTROL_RESUME: return "RESUME";
    case cdlab_msg_CONTROL_STOP: return "STOP";
    case cdlab_msg_CONTROL_SWAP: return "SWAP";
  }
  // clang-format on
  return "UNKNOWN";
}

Component::Component(std::string id, const DdsOptions& options)
    : id_(std::move(id)),
      liveliness_grace_(options.liveliness_grace_ms),
      participant_(options.domain, options.partition, options.network),
      controls_(participant_),
      status_writer_(participant_),
      status_topic_(participant_),
      statuses_(participant_, status_topic_),
      waitset_(participant_) {
  statuses_condition_ = Entity(dds_create_readcondition(statuses_.reader(), DDS_ANY_STATE),
                               "dds_create_readcondition");
  waitset_.attach(controls_.condition(), kControlToken);
  attach(statuses_condition_.get());
  assign_string(status_sample_->component_id, id_);
  stop_control_->command = cdlab_msg_CONTROL_STOP;
  assign_string(stop_control_->target, id_);
}

Component::~Component() { StopSignals::clear_wake_guard(waitset_.guard()); }

bool Component::stop_requested() { return StopSignals::requested(); }
void Component::request_stop() { StopSignals::request(); }

void Component::attach(dds_entity_t condition) { waitset_.attach(condition, next_token_++); }

void Component::status(cdlab_msg_StatusKind kind, const std::string& state,
                       const std::string& detail, unsigned long long control_seq,
                       const std::string* run_id) {
  assign_string(status_sample_->run_id, run_id != nullptr ? *run_id : run_id_);
  status_sample_->kind = kind;
  status_sample_->control_seq = control_seq;
  status_sample_->k = k_;
  assign_string(status_sample_->state, state);
  assign_string(status_sample_->detail, detail);
  fill_published();
  status_writer_.write(status_sample_);
  last_heartbeat_ = std::chrono::steady_clock::now();
}

void Component::count_published(const char* topic, const std::uint64_t& counter,
                                dds_entity_t writer) {
  if (counted_size_ == counted_.size())
    throw std::logic_error(std::string("count_published(") + topic + "): more than " +
                           std::to_string(kMaxPublished) + " writers counted");
  if (std::strlen(topic) > 64)
    throw std::logic_error(std::string("count_published: topic name longer than 64: ") + topic);
  auto& seq = status_sample_->published;
  reserve(seq, static_cast<std::uint32_t>(kMaxPublished));
  std::snprintf(seq._buffer[counted_size_].topic, sizeof seq._buffer[counted_size_].topic, "%s",
                topic);
  counted_[counted_size_++] = {&counter, counter, writer};
}

void Component::fill_published() {
  auto& seq = status_sample_->published;
  for (std::size_t i = 0; i < counted_size_; ++i) {
    seq._buffer[i].count = *counted_[i].counter - counted_[i].at_reset;
    dds_publication_matched_status_t st{};
    seq._buffer[i].readers =
        dds_get_publication_matched_status(counted_[i].writer, &st) == DDS_RETCODE_OK
            ? st.current_count
            : 0;
  }
  seq._length = static_cast<std::uint32_t>(counted_size_);
}

void Component::fault(const std::string& detail, unsigned long long control_seq) {
  std::fprintf(stderr, "%s: fault: %s\n", id_.c_str(), detail.c_str());
  status(cdlab_msg_STATUS_FAULT, "fault", detail, control_seq);
}

void Component::heartbeat_if_due() {
  if (std::chrono::steady_clock::now() - last_heartbeat_ >= kHeartbeatPeriod)
    status(cdlab_msg_STATUS_HEARTBEAT, state(), "");
}

void Component::answer(const Answer& a, const cdlab_msg_Control& c) {
  if (a.kind == Answer::Kind::refused) {
    std::fprintf(stderr, "%s: refused %s: %s\n", id_.c_str(), verb_name(c.command),
                 a.detail.c_str());
    status(cdlab_msg_STATUS_FAULT, "fault", a.detail, c.seq);
  } else {
    status(cdlab_msg_STATUS_READY, state(), a.detail, c.seq);
  }
}

Answer Component::dispatch(const cdlab_msg_Control& c) {
  // One line a verb.
  // clang-format off
  switch (c.command) {
    case cdlab_msg_CONTROL_RESET: return on_reset(c);
    case cdlab_msg_CONTROL_IDENTIFY: return on_identify(c);
    case cdlab_msg_CONTROL_ACTIVATE: return on_activate(c);
    case cdlab_msg_CONTROL_DEACTIVATE: return on_deactivate(c);
    case cdlab_msg_CONTROL_START: return on_start(c);
    case cdlab_msg_CONTROL_PAUSE: return on_pause(c);
    case cdlab_msg_CONTROL_RESUME: return on_resume(c);
    case cdlab_msg_CONTROL_OPEN_LOOP: return on_open_loop(c);
    case cdlab_msg_CONTROL_SET_CONSTRAINTS: return on_set_constraints(c);
    case cdlab_msg_CONTROL_STOP: return on_stop(c);
    case cdlab_msg_CONTROL_SHUTDOWN:
    case cdlab_msg_CONTROL_SWAP: break;
  }
  // clang-format on
  return Answer::unsupported();
}

void Component::handle_control(const cdlab_msg_Control& c) {
  const std::string_view target = text(c.target);
  const bool exactly_me = target == id_;
  if (!exactly_me && target != "*") return;
  const std::string_view run = text(c.run_id);
  if (c.command == cdlab_msg_CONTROL_SWAP) return;  // a request to the orchestrator
  // A repeated command is answered again but not executed twice; an older one is dropped.
  if (have_last_ && run == last_run_ && c.seq <= last_seq_) {
    if (c.seq == last_seq_) answer(last_answer_, c);
    return;
  }
  if (c.command == cdlab_msg_CONTROL_SHUTDOWN) {
    shut_down_ = true;
    on_shutdown();
    answer(Answer::ready("shutting down"), c);
    request_stop();
    return;
  }
  if (c.command != cdlab_msg_CONTROL_RESET && run != run_id_) {
    // Another run's command: refused when addressed to this component alone.
    if (exactly_me)
      answer(Answer::refuse(std::string(verb_name(c.command)) + " is for run " + std::string(run) +
                            "; " + id_ + " is in run " +
                            (run_id_.empty() ? "none (RESET first)" : run_id_)),
             c);
    return;
  }
  // A RESET the node refuses changes nothing (docs/PROTOCOL.md "Control handling"): what it
  // switches below is put back then, so a stranger's bad RESET cannot take us out of our run.
  struct Before {
    std::string run_id, last_run;
    unsigned long long k, last_seq;
    bool have_last, stopped, orchestrator_seen;
    dds_instance_handle_t run_writer;
    Answer last_answer;
    std::array<std::uint64_t, kMaxPublished> at_reset;
  };
  std::optional<Before> before;
  const bool reset = c.command == cdlab_msg_CONTROL_RESET;
  if (reset) {
    before.emplace(Before{run_id_,
                          last_run_,
                          k_,
                          last_seq_,
                          have_last_,
                          stopped_,
                          orchestrator_seen_,
                          run_writer_,
                          last_answer_,
                          {}});
    for (std::size_t i = 0; i < counted_size_; ++i) before->at_reset[i] = counted_[i].at_reset;
  }
  last_run_ = std::string(run);
  last_seq_ = c.seq;
  have_last_ = true;
  if (reset) {
    run_id_ = std::string(run);
    k_ = 0;
    stopped_ = false;
    for (std::size_t i = 0; i < counted_size_; ++i) counted_[i].at_reset = *counted_[i].counter;
    // The orchestrator's Status may have come before its RESET.
    orchestrator_seen_ = false;
    if (orchestrator_alive_ && orchestrator_run_ == run_id_) orchestrator_found();
  }
  Answer a;
  try {
    a = dispatch(c);
  } catch (const DdsError&) {
    throw;
  } catch (const std::exception& e) {
    a = Answer::refuse(std::string(verb_name(c.command)) + ": " + e.what());
  }
  if (a.kind == Answer::Kind::unsupported)
    a = exactly_me
            ? Answer::refuse(std::string(verb_name(c.command)) + " is not a command of " + id_)
            : Answer::ready(std::string(verb_name(c.command)) + ": nothing to do");
  if (reset && a.kind == Answer::Kind::refused) {
    // Back to the run we were in. The refusal answers the RESET's own run (its sender matches
    // answers by run and seq; our run's orchestrator must not take it for one of its seqs).
    const std::string refused_run = run_id_;
    run_id_ = before->run_id;
    last_run_ = before->last_run;
    k_ = before->k;
    last_seq_ = before->last_seq;
    have_last_ = before->have_last;
    stopped_ = before->stopped;
    orchestrator_seen_ = before->orchestrator_seen;
    run_writer_ = before->run_writer;
    last_answer_ = before->last_answer;
    for (std::size_t i = 0; i < counted_size_; ++i) counted_[i].at_reset = before->at_reset[i];
    std::fprintf(stderr, "%s: refused RESET of run %s: %s (still in run %s)\n", id_.c_str(),
                 refused_run.c_str(), a.detail.c_str(), run_id_.empty() ? "none" : run_id_.c_str());
    status(cdlab_msg_STATUS_FAULT, "fault", a.detail, c.seq, &refused_run);
    return;
  }
  last_answer_ = a;
  if (c.command == cdlab_msg_CONTROL_STOP && a.kind == Answer::Kind::ready) stopped_ = true;
  answer(a, c);
}

void Component::watch_orchestrator() {
  dds_sample_info_t info;
  for (;;) {
    void* buffer = status_in_.get();
    if (check(dds_take(statuses_.reader(), &buffer, &info, 1, 1), "dds_take") <= 0) break;
    const cdlab_msg_Status& st = *status_in_;
    // Invalid samples (instance state changes) carry the key, so this holds for both.
    if (text(st.component_id) != kOrchestrator) continue;
    orchestrator_alive_ = info.instance_state == DDS_IST_ALIVE;
    if (!info.valid_data) continue;
    orchestrator_run_.assign(text(st.run_id));
    orchestrator_writer_ = info.publication_handle;
    if (orchestrator_alive_ && !run_id_.empty() && orchestrator_run_ == run_id_)
      orchestrator_found();
  }
  // A lapse is a suspicion until it has lasted the grace without a regain (a starved
  // orchestrator comes back; a dead one does not).
  if (orchestrator_seen_ &&
      statuses_.lost(run_writer_, liveliness_grace_, std::chrono::steady_clock::now()))
    orchestrator_lost();
}

void Component::orchestrator_found() {
  orchestrator_seen_ = true;
  run_writer_ = orchestrator_writer_;
}

void Component::orchestrator_lost() {
  orchestrator_seen_ = false;
  statuses_.forget(run_writer_);
  if (stopped_) return;  // the run ended with its STOP; the orchestrator just exited
  stopped_ = true;
  assign_string(stop_control_->run_id, run_id_);
  Answer a;
  try {
    a = on_stop(*stop_control_);
  } catch (const DdsError&) {
    throw;
  } catch (const std::exception& e) {
    fault("STOP after the orchestrator of run " + run_id_ + " was lost: " + e.what());
    return;
  }
  std::fprintf(stderr, "%s: the orchestrator of run %s is gone; stopped (%s)\n", id_.c_str(),
               run_id_.c_str(), a.detail.c_str());
  info("the orchestrator of run " + run_id_ +
       " is gone (its Status lost liveliness): stopped as by STOP: " + a.detail);
}

void Component::handle_controls() {
  while (!stop_requested() && controls_.take()) handle_control(controls_.sample());
}

int Component::run() {
  const StopSignals signals;
  StopSignals::set_wake_guard(waitset_.guard());
  int dds_errors = 0;
  while (!stop_requested()) {
    try {
      const auto budget = std::clamp<std::chrono::nanoseconds>(
          wait_budget(), std::chrono::nanoseconds(0), kMaxWait);
      waitset_.wait(budget);
      handle_controls();
      if (stop_requested()) break;
      watch_orchestrator();
      guarded("loop", [&] { on_wake(); });
      heartbeat_if_due();
      dds_errors = 0;
    } catch (const DdsError& e) {
      std::fprintf(stderr, "%s: DDS error: %s\n", id_.c_str(), e.what());
      if (++dds_errors >= kMaxDdsErrors) {
        std::fprintf(stderr, "%s: DDS keeps failing (%d times in a row); exiting\n", id_.c_str(),
                     dds_errors);
        return 1;
      }
      try {
        fault(std::string("DDS error: ") + e.what());
      } catch (const std::exception&) {
      }
    }
  }
  if (!shut_down_) {
    shut_down_ = true;
    try {
      on_shutdown();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: shutdown: %s\n", id_.c_str(), e.what());
    }
  }
  return 0;
}

}  // namespace cdlab::dds
