#include "phase_runner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "cdlab/core/text_format.hpp"
#include "cdlab/experiment/verdict.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "cdlab/record/json_codecs.hpp"
#include "cdlab/run/arm_watch.hpp"
#include "reader_census.hpp"

namespace cdlab::orchestrator {
using core::general;
using core::join;
using core::seconds;

namespace {

/// How long the best-effort STOP after an error waits for answers (at most answer_timeout).
constexpr core::Timeout kAbortStopTimeout{2000};

/// How long a run listens for another run on its domain and partition before it starts
/// anything. Status is transient-local, so another run's comes with discovery (on one host
/// within this window; discover() keeps checking while it waits for the components).
constexpr core::Timeout kListenForOthers{300};
/// Another orchestrator counts while its heartbeats (every 500 ms) keep coming.
constexpr core::Timeout kOtherRunFresh{1500};
/// A Status writer's history (up to 16 old samples, whose states are over) comes in a burst
/// after its first sample; its state counts once that has passed.
constexpr core::Timeout kHistorySettle{200};

/// The state words of a component taking part in a run (docs/PROTOCOL.md); idle, standby and
/// fault are not.
bool busy(const std::string& state) {
  static const char* const words[] = {"armed",    "running",     "holding", "paused",
                                      "finished", "identifying", "active"};
  return std::find(std::begin(words), std::end(words), state) != std::end(words);
}

/// RESET of every component for the phase `setup` describes.
Command reset_command(const plant::ArmSetup& setup) {
  return {.verb = cdlab_msg_CONTROL_RESET,
          .target = "*",
          .arm = setup.arm,
          .constraint_set = setup.constraint_set,
          .disturbance_on = setup.disturbance_on,
          .noise_on = setup.noise_on};
}

}  // namespace

PhaseRunner::PhaseRunner(const config::Scenario& s, RunLoop& loop, SwapCoordinator& swaps)
    : s_(s), loop_(loop), swaps_(swaps) {}

void PhaseRunner::tick(std::chrono::milliseconds wait) {
  loop_.pump(wait);
  swaps_.process_requests();
}

void PhaseRunner::check_alone() const {
  const RunOptions& o = loop_.options();
  const std::string where =
      "domain " + std::to_string(o.dds.domain) + ", partition " + o.dds.partition;
  const std::string advice =
      "; refusing to start (use another --partition or --domain, or "
      "wait until that run ends)";
  const auto now = Clock::now();
  for (const auto& [run, other] : loop_.control().other_runs())
    if ((other.state == "starting" || other.state == "running") &&
        now - other.first_seen > kHistorySettle && now - other.last_seen < kOtherRunFresh)
      throw std::runtime_error("another run is on " + where + ": the orchestrator of run " + run +
                               " is " + other.state + advice);
  const std::string& mine = loop_.control().run_id();
  for (const auto& [name, p] : loop_.control().peers())
    if (p.alive && !p.run_id.empty() && p.run_id != mine && busy(p.state) &&
        now - p.first_seen > kHistorySettle)
      throw std::runtime_error("another run is on " + where + ": component " + name +
                               " is in run " + p.run_id + " (state " + p.state + ")" + advice);
}

bool PhaseRunner::settling() const {
  const auto now = Clock::now();
  for (const auto& [name, p] : loop_.control().peers())
    if (now - p.first_seen <= kHistorySettle) return true;
  for (const auto& [run, other] : loop_.control().other_runs())
    if (now - other.first_seen <= kHistorySettle) return true;
  return false;
}

void PhaseRunner::listen() {
  const auto start = Clock::now();
  for (;;) {
    tick(std::chrono::milliseconds(20));
    check_alone();
    const auto spent = Clock::now() - start;
    if (spent >= kListenForOthers && (!settling() || spent > 3 * kListenForOthers)) break;
  }
}

void PhaseRunner::discover() {
  const RunOptions& o = loop_.options();
  const auto deadline = Clock::now() + o.discovery_timeout;
  for (;;) {
    tick(std::chrono::milliseconds(100));
    check_alone();
    std::vector<std::string> missing;
    for (const auto& c : loop_.components())
      if (loop_.control().peer(c) == nullptr) missing.push_back(c);
    // A component found last may still be replaying its history: judge its latest state.
    // And the first Control must reach everyone: its Status coming says only that one
    // direction matched.
    if (missing.empty() && !settling() && loop_.control().reaches(loop_.components())) break;
    if (Clock::now() > deadline)
      throw std::runtime_error(
          missing.empty()
              ? "the Control writer did not match a reader of every component (" +
                    join(loop_.components()) + ") within " + seconds(o.discovery_timeout) +
                    " (--discovery-timeout)"
              : "component(s) " + join(missing) + " never appeared on domain " +
                    std::to_string(o.dds.domain) + ", partition " + o.dds.partition + " within " +
                    seconds(o.discovery_timeout) + " (--discovery-timeout)");
  }
  loop_.watch_heartbeats();
  loop_.control().set_state("running", "components up: " + join(loop_.components()));
}

void PhaseRunner::wait_readers() {
  const RunOptions& o = loop_.options();
  const int wanted = o.wait_readers.value_or(s_.run.wait_readers);
  if (wanted <= 0) return;
  const core::Timeout timeout = o.wait_readers_timeout.value_or(
      core::Timeout(static_cast<long long>(std::llround(s_.run.wait_readers_timeout * 1000.0))));
  const ReaderCensus census(loop_.participant());
  const std::string profile = dds::TopicTraits<cdlab_msg_Profile>::name;
  const std::string applied = dds::TopicTraits<cdlab_msg_AppliedInput>::name;
  std::fprintf(stderr,
               "cdlab: waiting for %d reader(s) of %s and %s outside the run (at most %s)\n",
               wanted, profile.c_str(), applied.c_str(), seconds(timeout).c_str());
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    tick(std::chrono::milliseconds(50));
    check_alone();
    // The run's own readers: the orchestrator's and those of every participant that wrote
    // the Status of a component of the run. A participant not known yet would count as an
    // observer, so every component's must be.
    std::set<Guid> own;
    bool all_known = true;
    for (const auto& c : loop_.components()) {
      const Peer* p = loop_.control().peer(c);
      if (p == nullptr || p->participant == Guid{}) {
        all_known = false;
        continue;
      }
      own.insert(p->participant);
    }
    const std::uint32_t on_profile = all_known ? census.foreign_readers(profile, own) : 0;
    const std::uint32_t on_applied = all_known ? census.foreign_readers(applied, own) : 0;
    // Seen here is not matched at the plant: each participant discovers the observer on its
    // own. The gate opens once the plant's Status says its writers matched every reader this
    // orchestrator knows of (Status.published[].readers).
    const auto plant_matched = [&](const std::string& topic) -> std::uint32_t {
      const Peer* p = loop_.control().peer("plant");
      if (p == nullptr) return 0;
      for (const auto& c : p->published)
        if (c.topic == topic) return c.readers;
      return 0;
    };
    const std::uint32_t all_profile = census.all_readers(profile);
    const std::uint32_t all_applied = census.all_readers(applied);
    const bool plant_caught_up =
        plant_matched(profile) >= all_profile && plant_matched(applied) >= all_applied;
    if (all_known && on_profile >= static_cast<std::uint32_t>(wanted) &&
        on_applied >= static_cast<std::uint32_t>(wanted) && plant_caught_up) {
      const std::string line = std::to_string(on_profile) + " reader(s) of " + profile + ", " +
                               std::to_string(on_applied) + " of " + applied + " outside the run";
      std::fprintf(stderr, "cdlab: start gate open: %s\n", line.c_str());
      loop_.event("observers", line);
      return;
    }
    if (Clock::now() > deadline)
      throw std::runtime_error(
          "start gate: " + std::to_string(on_profile) + " reader(s) of " + profile + " and " +
          std::to_string(on_applied) + " of " + applied + " outside the run's components on " +
          "domain " + std::to_string(o.dds.domain) + ", partition " + o.dds.partition + " after " +
          seconds(timeout) + "; " + std::to_string(wanted) +
          " wanted (--wait-readers, run.wait_readers; --wait-readers-timeout)" +
          (plant_caught_up ? std::string()
                           : "; the plant matched " + std::to_string(plant_matched(profile)) +
                                 " of the " + std::to_string(all_profile) + " readers of " +
                                 profile + " seen, " + std::to_string(plant_matched(applied)) +
                                 " of " + std::to_string(all_applied) + " of " + applied));
  }
}

void PhaseRunner::record_published(const std::string& phase) {
  // The plant's latest Status of this run: once it finished (or answered STOP) its counts
  // are final for the phase.
  const Peer* p = loop_.control().peer("plant");
  if (p == nullptr) return;
  for (const auto& c : p->published) loop_.record_published(phase, "plant", c.topic, c.count);
}

void PhaseRunner::identify(experiment::ExperimentResult& res) {
  const RunOptions& o = loop_.options();
  const plant::ArmSetup setup = plant::identification_setup(s_);
  const bool bump = s_.identification.mode != "given";
  loop_.samples().begin_phase(setup.arm);
  loop_.control().clear_notices();
  loop_.event("phase", "identification (" + s_.identification.mode + ")");
  loop_.call(reset_command(setup), loop_.components(), "RESET for identification");
  if (bump) {
    loop_.call({.verb = cdlab_msg_CONTROL_IDENTIFY, .target = "identifier", .at_sample = 0},
               {"identifier"}, "IDENTIFY at sample 0");
    loop_.call({.verb = cdlab_msg_CONTROL_START, .target = "plant", .until_sample = 0}, {"plant"},
               "START for identification");
  }
  const auto started = Clock::now();
  while (!loop_.control().done("identifier") || !loop_.designs().model()) {
    tick(std::chrono::milliseconds(100));
    if (const auto f = loop_.control().fault_of("identifier"))
      throw std::runtime_error("component identifier: " + *f);
    const auto now = Clock::now();
    if (bump && now - loop_.samples().last_progress() > o.progress_timeout)
      throw std::runtime_error("component plant or identifier made no progress for " +
                               seconds(o.progress_timeout) +
                               " during identification (last sample " +
                               std::to_string(loop_.samples().last_k()) + ", --progress-timeout)");
    if (!bump && now - started > o.progress_timeout)
      throw std::runtime_error("component identifier published no model within " +
                               seconds(o.progress_timeout) + " (--progress-timeout)");
  }
  if (bump)
    loop_.call({.verb = cdlab_msg_CONTROL_STOP, .target = "plant"}, {"plant"},
               "STOP after identification");
  record_published(setup.arm);
  res.model = *loop_.designs().model();
  if (loop_.designs().true_gains().size() == res.model.gains.size())
    res.true_gains = loop_.designs().true_gains();
  loop_.record().result_model(res.model, res.true_gains);
}

void PhaseRunner::collect_designs(experiment::ExperimentResult& res) {
  const RunOptions& o = loop_.options();
  const unsigned long version = loop_.designs().model()->version;
  const auto deadline = Clock::now() + o.design_timeout;
  for (;;) {
    std::vector<std::string> missing;
    for (const auto& [name, spec] : s_.controllers) {
      const ReceivedDesign* d = loop_.designs().design(name);
      if (d == nullptr || d->model != "identified" || d->model_version < version)
        missing.push_back(name);
    }
    if (missing.empty()) break;
    for (const auto& name : missing)
      if (const auto f = loop_.control().fault_of(name))
        throw std::runtime_error("component " + name + " has no design for the model: " + *f);
    if (Clock::now() > deadline)
      throw std::runtime_error(
          "component(s) " + join(missing) + " published no ControllerDesign for model version " +
          std::to_string(version) + " within " + seconds(o.design_timeout) + " (--design-timeout)");
    tick(std::chrono::milliseconds(50));
  }
  for (const auto& [name, spec] : s_.controllers) {
    const ReceivedDesign& d = *loop_.designs().design(name);
    res.designs[name] = d.report;
    loop_.record().design(name, "", d.kind, d.model, d.model_version, d.report);
    const nlohmann::json j = {{"controller", name},
                              {"kind", d.kind},
                              {"model", d.model},
                              {"model_version", d.model_version},
                              {"facts", design_facts_json(d.report)}};
    loop_.event("design", j.dump());
  }
}

void PhaseRunner::collect_arm_designs(const config::ArmSpec& arm,
                                      experiment::ExperimentResult& res) {
  const RunOptions& o = loop_.options();
  const auto names = s_.arm_controllers(arm);
  // This arm's design for the true model: an earlier oracle arm's (another constraint set) or
  // the identified one must not pass for it.
  const auto ours = [&](const ReceivedDesign* d) {
    return d != nullptr && d->model == "true" && d->arm == arm.name;
  };
  const auto deadline = Clock::now() + o.design_timeout;
  for (;;) {
    std::vector<std::string> missing;
    for (const auto& name : names)
      if (!ours(loop_.designs().design(name))) missing.push_back(name);
    if (missing.empty()) break;
    for (const auto& name : missing)
      if (const auto f = loop_.control().fault_of(name))
        throw std::runtime_error("component " + name + " has no design for the true model of arm " +
                                 arm.name + ": " + *f);
    if (Clock::now() > deadline)
      throw std::runtime_error("component(s) " + join(missing) +
                               " published no ControllerDesign for the true model of arm " +
                               arm.name + " within " + seconds(o.design_timeout) +
                               " (--design-timeout)");
    tick(std::chrono::milliseconds(20));
  }
  for (const auto& name : names) {
    const ReceivedDesign& d = *loop_.designs().design(name);
    res.arm_designs[arm.name][name] = d.report;
    loop_.record().design(name, arm.name, d.kind, d.model, d.model_version, d.report);
    const nlohmann::json j = {{"controller", name},
                              {"kind", d.kind},
                              {"arm", arm.name},
                              {"model", d.model},
                              {"model_version", d.model_version},
                              {"facts", design_facts_json(d.report)}};
    loop_.record_event(arm.name, 0, 0.0, "design", j.dump());
  }
}

void PhaseRunner::run_arm(std::size_t index, experiment::ExperimentResult& res) {
  const RunOptions& o = loop_.options();
  const config::ArmSpec& arm = s_.run.arms.at(index);
  const plant::ArmSetup setup = plant::arm_setup(s_, arm);
  // At most: the arm ends earlier when its recorder sees it settled (docs/DESIGN.md "Steady
  // state"); the plant's START says the maximum.
  const long long samples = config::arm_samples(s_);
  std::fprintf(stderr, "cdlab: %s: arm %s (%s at %s)\n", s_.name.c_str(), arm.name.c_str(),
               arm.controller.c_str(), arm.constraint_set.c_str());
  swaps_.begin_arm(index);
  loop_.control().clear_notices();
  loop_.record_event(arm.name, 0, 0.0, "phase",
                     "arm " + arm.name + ": " + arm.controller + " at " + arm.constraint_set);
  // A controller lost to a failover in an earlier arm cannot run another one.
  for (const auto& gone : loop_.failovers())
    if (gone == arm.controller || gone == arm.standby)
      throw std::runtime_error("component " + gone + " died in an earlier arm (failover); arm " +
                               arm.name + " needs it");
  loop_.call(reset_command(setup), present(), "RESET for arm " + arm.name);
  if (arm.model == "true") collect_arm_designs(arm, res);
  experiment::ArmRecorder recorder(arm.name, arm.controller, s_.constraint_set(arm.constraint_set),
                                   plant::scenario_disturbance(s_, o.seed),
                                   experiment::settle_rule(s_), true);
  loop_.record().arm(static_cast<int>(index), arm.name, arm.controller, arm.constraint_set,
                     arm.model, recorder.disturbance());
  loop_.call({.verb = cdlab_msg_CONTROL_ACTIVATE, .target = arm.controller, .at_sample = 0},
             {arm.controller}, "ACTIVATE at sample 0 of arm " + arm.name);
  const std::size_t failovers_before = loop_.failovers().size();
  const std::size_t refusals_before = loop_.refusals().size();
  if (!arm.standby.empty()) {
    // The hot standby steps every sample like the owner (same core, same Profiles) and writes
    // with a lower strength: DDS drops its commands until the owner's liveliness lapses.
    loop_.call({.verb = cdlab_msg_CONTROL_ACTIVATE, .target = arm.standby, .at_sample = 0},
               {arm.standby}, "ACTIVATE (hot standby) at sample 0 of arm " + arm.name);
    loop_.cover(arm.controller, arm.standby);
  }
  struct Uncover {
    RunLoop& loop;
    ~Uncover() { loop.cover({}, {}); }
  } uncover{loop_};
  loop_.samples().begin_arm(arm.name, samples, recorder);
  // The joiner feeds `recorder` only while this arm runs (also when it ends by an error).
  struct EndArm {
    SampleJoiner& joiner;
    ~EndArm() { joiner.end_arm(); }
  } end_arm{loop_.samples()};
  swaps_.schedule();
  const auto start = loop_.send({.verb = cdlab_msg_CONTROL_START,
                                 .target = "plant",
                                 .until_sample = static_cast<unsigned long long>(samples)});
  swaps_.plant_started();
  loop_.await(start, {"plant"}, "START of arm " + arm.name);
  loop_.samples().note_progress();
  SampleJoiner& joiner = loop_.samples();
  const run::ArmWatch watch(o.progress_timeout, o.silence_timeout);
  while (!joiner.complete()) {
    tick(std::chrono::milliseconds(100));
    // An operator's pause holds the plant on purpose: no progress is expected meanwhile.
    if (swaps_.paused()) joiner.note_progress();
    const auto verdict = watch.judge(Clock::now(), joiner.last_progress(),
                                     joiner.last_applied_progress(), joiner.repeats());
    if (verdict == run::ArmWatch::Verdict::no_progress)
      throw std::runtime_error(
          "component plant made no progress for " + seconds(o.progress_timeout) + " in arm " +
          arm.name + " (last sample " + std::to_string(joiner.last_k()) + ", --progress-timeout)");
    // The plant re-publishes a sample nobody answered; that for silence_timeout means the
    // controller in charge is gone.
    if (verdict == run::ArmWatch::Verdict::silent) {
      const long long k = std::max(joiner.last_k(), 0LL);
      throw std::runtime_error("component " + swaps_.in_charge(k) +
                               " stopped answering the plant in arm " + arm.name + " (sample " +
                               std::to_string(k) + ", no command for " +
                               seconds(o.silence_timeout) + ", --silence-timeout)");
    }
  }
  if (joiner.ended_early()) {
    end_plant_arm(arm, joiner.joined());
  } else {
    wait_plant_state("finished", "the end of arm " + arm.name);
  }
  record_published(arm.name);
  std::fprintf(stderr, "cdlab: %s: arm %s %s after %s time units (%lld samples)\n", s_.name.c_str(),
               arm.name.c_str(), recorder.settled() ? "settled" : "did NOT settle",
               general(static_cast<double>(recorder.samples()) * s_.plant.sample_time, 6).c_str(),
               recorder.samples());
  // The plant's refusal tallies come just before its "finished"; give them a moment more.
  tick(std::chrono::milliseconds(50));
  for (std::size_t i = failovers_before; i < loop_.failovers().size(); ++i) {
    const std::string line =
        loop_.failovers()[i] +
        (loop_.options().attach ? " is gone (its Status lost liveliness)" : " died") +
        "; hot standby " + arm.standby + " took over and the arm ran to its end";
    const long long k = loop_.failover_samples()[i];
    recorder.event({static_cast<long>(k),
                    static_cast<double>(k) * s_.plant.sample_time,
                    "failover",
                    line,
                    {}});
    loop_.record().arm_event(arm.name, recorder.events().back());
    summary_.push_back("arm " + arm.name + ": failover: " + line);
  }
  for (std::size_t i = refusals_before; i < loop_.refusals().size(); ++i) {
    const RefusedCommands& r = loop_.refusals()[i];
    const std::string line = "plant refused " + std::to_string(r.count) + " command(s) from '" +
                             r.controller + "' (none applied)";
    recorder.event({static_cast<long>(r.first_k),
                    static_cast<double>(r.first_k) * s_.plant.sample_time,
                    "refused",
                    line,
                    {}});
    loop_.record().arm_event(arm.name, recorder.events().back());
    summary_.push_back("arm " + arm.name + ": " + line);
  }
  swaps_.end_arm();
  loop_.samples().end_arm();
  res.arms.push_back(recorder.metrics());
  res.arms.back().model = arm.model;
  loop_.record().arm_end(arm.name, recorder.samples(), res.arms.back());
  experiment::require_finite(res.arms.back());  // as run_in_process: NaN fails, naming the arm
  res.records.push_back(std::move(recorder));
}

void PhaseRunner::end_plant_arm(const config::ArmSpec& arm, long long end) {
  // The plant runs ahead of the joiner: it has produced samples past `end` already. STOP at
  // `end` makes it "finished" where it is; those samples stay in the record, marked by the
  // event below, and entered no metric.
  const auto stop = loop_.send({.verb = cdlab_msg_CONTROL_STOP,
                                .target = "plant",
                                .at_sample = static_cast<unsigned long long>(end)});
  const std::string what =
      "STOP at sample " + std::to_string(end) + " (arm " + arm.name + " settled)";
  const Reply r = loop_.await_reply(stop, "plant", what);
  if (!r.ready) throw std::runtime_error("component plant refused " + what + ": " + r.detail);
  const double t = static_cast<double>(end) * s_.plant.sample_time;
  loop_.record_event(arm.name, end, t, "settled",
                     "arm " + arm.name + " settled: it ends at sample " + std::to_string(end) +
                         " (t = " + general(t, 6) +
                         "); samples from there on are not part of it. Plant: " + r.detail);
}

std::vector<std::string> PhaseRunner::present() const {
  std::vector<std::string> out;
  const auto& gone = loop_.failovers();
  for (const auto& c : loop_.components())
    if (std::find(gone.begin(), gone.end(), c) == gone.end()) out.push_back(c);
  return out;
}

void PhaseRunner::wait_plant_state(const std::string& word, const std::string& what) {
  const RunOptions& o = loop_.options();
  const auto deadline = Clock::now() + o.progress_timeout;
  for (;;) {
    const Peer* p = loop_.control().peer("plant");
    if (p != nullptr && p->state == word) return;
    if (Clock::now() > deadline)
      throw std::runtime_error("component plant is not \"" + word + "\" after " + what +
                               " within " + seconds(o.progress_timeout) +
                               " (state: " + (p != nullptr ? p->state : std::string("unknown")) +
                               ", --progress-timeout)");
    tick(std::chrono::milliseconds(20));
  }
}

void PhaseRunner::finish() {
  const RunOptions& o = loop_.options();
  loop_.samples().begin_phase("end");
  // Requests that came during the last arm are answered (the arms are over).
  swaps_.process_requests();
  const auto stop = loop_.send({.verb = cdlab_msg_CONTROL_STOP, .target = "*"});
  std::map<std::string, Reply> replies;
  const auto missing = loop_.collect(stop, present(), o.answer_timeout, replies);
  for (const auto& [name, r] : replies)
    if (!r.ready) {
      std::fprintf(stderr, "cdlab: warning: component %s refused STOP: %s\n", name.c_str(),
                   r.detail.c_str());
      loop_.event("fault", name + " refused STOP: " + r.detail);
    }
  if (!missing.empty()) {
    std::fprintf(stderr, "cdlab: warning: no answer to STOP from %s within %s\n",
                 join(missing).c_str(), seconds(o.answer_timeout).c_str());
    loop_.event("fault", "no answer to STOP from " + join(missing));
  }
  loop_.stop_supervising();
  if (loop_.has_children() && o.shutdown_components) {
    loop_.send({.verb = cdlab_msg_CONTROL_SHUTDOWN, .target = "*"});
    const auto stopped = loop_.wait_children_exit(o.answer_timeout);
    if (!stopped.empty())
      std::fprintf(stderr, "cdlab: warning: %s did not exit after SHUTDOWN; stopped\n",
                   join(stopped).c_str());
  }
  // Identification's tallies (the plant reports them on STOP) come with no arm summary.
  for (const auto& r : loop_.refusals())
    if (r.arm == "identification")
      summary_.push_back("identification: plant refused " + std::to_string(r.count) +
                         " command(s) from '" + r.controller + "' (none applied)");
  for (const auto& line : summary_) std::fprintf(stderr, "cdlab: summary: %s\n", line.c_str());
  if (summary_.empty()) std::fprintf(stderr, "cdlab: summary: no failover, no refused command\n");
  loop_.event("phase", "finished");
  loop_.control().set_state("finished", "all arms done");
}

void PhaseRunner::abort(const std::string& why) noexcept {
  try {
    loop_.stop_supervising();
    // Recorded first: its time is when the failure was seen, not when the cleanup ended.
    loop_.event("phase", "failed: " + why);
    loop_.control().set_state("failed", why);
    const auto stop = loop_.send({.verb = cdlab_msg_CONTROL_STOP, .target = "*"});
    // A component that is gone would only make the wait last its whole timeout.
    const auto lost = loop_.lost_components();
    std::vector<std::string> there;
    for (const auto& c : loop_.components())
      if (std::find(lost.begin(), lost.end(), c) == lost.end()) there.push_back(c);
    std::map<std::string, Reply> replies;
    (void)loop_.collect(stop, there, std::min(loop_.options().answer_timeout, kAbortStopTimeout),
                        replies);
  } catch (...) {
    // Best effort: the error that brought us here is the one to report.
  }
}

}  // namespace cdlab::orchestrator
