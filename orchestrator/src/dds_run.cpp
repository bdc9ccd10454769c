#include "cdlab/orchestrator/dds_run.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>

#include "cdlab/dds/convert.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"
#include "cdlab/experiment/metrics.hpp"
#include "cdlab/experiment/setup.hpp"
#include "cdlab/orchestrator/child_process.hpp"
#include "cdlab/orchestrator/run_record.hpp"

namespace cdlab::orchestrator {
namespace {

using namespace cdlab::dds;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

std::atomic<bool> g_interrupted{false};
std::atomic<dds_entity_t> g_guard{0};

void on_signal(int) {
  g_interrupted.store(true);
  const dds_entity_t g = g_guard.load();
  if (g > 0) (void)dds_set_guardcondition(g, true);
}

std::string str(const char* s) { return s ? s : ""; }

struct ComponentState {
  Clock::time_point last_seen{};
  std::string state;
  bool seen = false;
};

struct PendingSample {
  std::optional<double> t;
  Eigen::VectorXd y_clean;
  bool have_profile = false;
  bool have_applied = false;
  Eigen::VectorXd command, applied;
  std::string controller;
};

class Orchestrator {
 public:
  Orchestrator(const config::Scenario& s, const RunOptions& o)
      : s_(s),
        o_(o),
        run_id_(s.name + "-" + std::to_string(o.seed) + "-" + std::to_string(::getpid())),
        p_(o.dds.domain, o.dds.partition, o.dds.network),
        control_topic_(p_),
        status_topic_(p_),
        profile_topic_(p_),
        applied_topic_(p_),
        model_topic_(p_),
        control_w_(p_, control_topic_),
        control_r_(p_, control_topic_),
        status_w_(p_, status_topic_),
        status_r_(p_, status_topic_),
        profile_r_(p_, profile_topic_),
        applied_r_(p_, applied_topic_),
        model_r_(p_, model_topic_),
        ws_(p_) {
    ws_.attach(control_r_.condition(), 1);
    ws_.attach(status_r_.condition(), 2);
    ws_.attach(profile_r_.condition(), 3);
    ws_.attach(applied_r_.condition(), 4);
    ws_.attach(model_r_.condition(), 5);
    g_guard.store(ws_.guard());
    fs::create_directories(o.out_dir);
    record_ = std::make_unique<RunRecord>((fs::path(o.out_dir) / "run.sqlite").string());
    record_->run(run_id_, s.name, o.seed, o.dds.domain, o.dds.partition, s.source);
    // Announce the run at once (Status is transient-local), so `cdlab swap` can queue a swap
    // for a later arm even before the components are up.
    heartbeat_status("starting", "waiting for the components");
  }

  ~Orchestrator() { g_guard.store(0); }

  void start_children() {
    if (o_.attach) return;
    const fs::path logs = fs::path(o_.out_dir) / "logs";
    fs::create_directories(logs);
    const std::map<std::string, std::string> exe = {
        {"plant", "cdlab-plant"}, {"identifier", "cdlab-identifier"}, {"svd", "cdlab-svd"},
        {"qpf", "cdlab-qpf"}};
    for (const auto& c : o_.components) {
      const std::string path = (fs::path(o_.bin_dir) / exe.at(c)).string();
      if (!fs::exists(path))
        throw std::runtime_error("component " + exe.at(c) + " not found at " + path +
                                 " (build it, or pass --bin-dir)");
      std::vector<std::string> argv{path, "--domain", std::to_string(o_.dds.domain),
                                    "--partition", o_.dds.partition};
      if (!o_.dds.network.config.empty()) {
        argv.insert(argv.end(), {"--dds-config", o_.dds.network.config});
      } else {
        argv.insert(argv.end(), {"--dds-interface", o_.dds.network.interface});
        for (const auto& peer : o_.dds.network.peers) argv.insert(argv.end(), {"--dds-peer", peer});
        if (o_.dds.network.multicast) argv.push_back("--dds-multicast");
      }
      children_.emplace_back(exe.at(c), argv, (logs / (c + ".log")).string());
    }
  }

  experiment::ExperimentResult run() {
    start_children();
    wait_for_components();
    experiment::ExperimentResult res;
    res.scenario = s_.name;
    res.seed = o_.seed;
    res.true_gains = experiment::true_gains(s_);
    identify(res);
    for (const auto& arm : s_.run.arms) run_arm(arm, res);
    if (!o_.attach && o_.shutdown_components) {
      send(cdlab_msg_CONTROL_SHUTDOWN, "*", "", "");
      for (auto& c : children_) c.wait(std::chrono::seconds(5));
    }
    return res;
  }

 private:
  // ---------------------------------------------------------------- control
  unsigned long long send(cdlab_msg_ControlCommand cmd, const std::string& target,
                          const std::string& arm, const std::string& cs, bool disturbance = false,
                          bool noise = false, unsigned long long at_sample = 0) {
    Sample<cdlab_msg_Control> c;
    assign_string(c->run_id, run_id_);
    c->seq = ++seq_;
    c->command = cmd;
    assign_string(c->target, target);
    assign_string(c->scenario_toml, cmd == cdlab_msg_CONTROL_RESET ? s_.source : "");
    c->seed = o_.seed;
    assign_string(c->arm, arm);
    assign_string(c->constraint_set, cs);
    c->disturbance_on = disturbance;
    c->noise_on = noise;
    c->at_sample = at_sample;
    control_w_.write(c);
    return c->seq;
  }

  void wait_ready(unsigned long long seq, const std::vector<std::string>& who,
                  const std::string& what) {
    std::set<std::string> missing(who.begin(), who.end());
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    while (!missing.empty()) {
      pump(std::chrono::milliseconds(50));
      for (auto it = missing.begin(); it != missing.end();) {
        auto r = ready_.find({*it, seq});
        if (r != ready_.end()) {
          if (!r->second.empty())
            throw std::runtime_error("component " + *it + " refused " + what + ": " + r->second);
          it = missing.erase(it);
        } else {
          ++it;
        }
      }
      if (Clock::now() > deadline) {
        std::string names;
        for (const auto& m : missing) names += (names.empty() ? "" : ", ") + m;
        throw std::runtime_error("no answer to " + what + " from component(s) " + names);
      }
    }
  }

  // ---------------------------------------------------------------- event pump
  void check_children() {
    for (auto& c : children_)
      if (!c.running()) {
        const auto code = c.exit_code();
        throw std::runtime_error("component " + c.name() + " died (exit code " +
                                 std::to_string(code.value_or(-1)) + "); its log is in " +
                                 (fs::path(o_.out_dir) / "logs").string());
      }
    if (o_.attach && waiting_for_heartbeats_) {
      for (const auto& name : o_.components) {
        const auto& st = components_[name];
        if (st.seen && Clock::now() - st.last_seen > std::chrono::seconds(5))
          throw std::runtime_error("component " + name + " stopped sending heartbeats");
      }
    }
  }

  void pump(std::chrono::milliseconds timeout) {
    if (g_interrupted.load()) throw std::runtime_error("interrupted");
    ws_.wait(timeout);
    if (g_interrupted.load()) throw std::runtime_error("interrupted");
    drain_status();
    drain_models();
    drain_profiles();
    drain_applied();
    drain_control();
    check_children();
  }

  void drain_status() {
    while (status_r_.take_valid(status_)) {
      const std::string comp = str(status_->component);
      auto& c = components_[comp];
      c.seen = true;
      c.last_seen = Clock::now();
      c.state = str(status_->state);
      const bool ours = str(status_->run_id) == run_id_;
      if (!ours) continue;
      const auto seq = status_->control_seq;
      const std::string detail = str(status_->detail);
      switch (status_->kind) {
        case cdlab_msg_STATUS_READY:
          if (seq) ready_[{comp, seq}] = "";
          break;
        case cdlab_msg_STATUS_FAULT:
          if (seq) ready_[{comp, seq}] = detail.empty() ? "fault" : detail;
          faults_.push_back({comp, detail});
          record_->event(arm_, last_k_, last_t_, "fault", comp + ": " + detail);
          break;
        case cdlab_msg_STATUS_INFO:
          info_[comp] = detail;
          break;
        case cdlab_msg_STATUS_DONE:
          done_[comp] = detail;
          break;
        default:
          break;
      }
    }
  }

  void drain_models() {
    while (model_r_.take_valid(model_msg_)) {
      if (str(model_msg_->run_id) != run_id_) continue;
      try {
        model_ = from_message(*model_msg_);
        true_gains_msg_ = Eigen::VectorXd(view(model_msg_->true_gains));
        record_->model(model_msg_->version, summary_model_json());
      } catch (const std::exception& e) {
        throw std::runtime_error("component identifier published an unusable model: " +
                                 std::string(e.what()));
      }
    }
  }

  std::string summary_model_json() const {
    nlohmann::json j;
    j["params"] = std::vector<double>(model_->parameters.data(),
                                      model_->parameters.data() + model_->parameters.size());
    j["gains"] = std::vector<double>(model_->gains.data(), model_->gains.data() + model_->gains.size());
    j["ci_radius"] = std::vector<double>(model_->gain_radius.data(),
                                         model_->gain_radius.data() + model_->gain_radius.size());
    j["confident"] = model_->confident;
    j["tau"] = model_->tau;
    j["theta"] = model_->theta;
    return j.dump();
  }

  void drain_profiles() {
    while (profile_r_.take_valid(profile_)) {
      if (str(profile_->run_id) != run_id_) continue;
      const long long k = static_cast<long long>(profile_->k);
      last_progress_ = Clock::now();
      if (profile_->repeat) {
        ++repeats_;
        continue;
      }
      // The plant runs on past the arm's last sample until the next RESET reaches it; those
      // samples belong to no arm.
      if (in_arm_ && k >= samples_) continue;
      last_k_ = k;
      last_t_ = profile_->t;
      record_->profile(arm_, k, profile_->t, view(profile_->y), view(profile_->y_clean));
      if (recorder_ && k < samples_) {
        auto& p = pending_[k];
        p.t = profile_->t;
        p.y_clean = view(profile_->y_clean);
        p.have_profile = true;
        flush_pending();
      }
    }
  }

  void drain_applied() {
    while (applied_r_.take_valid(applied_msg_)) {
      if (str(applied_msg_->run_id) != run_id_) continue;
      const long long k = static_cast<long long>(applied_msg_->k);
      const Eigen::VectorXd u = view(applied_msg_->u);
      const Eigen::VectorXd cmd = view(applied_msg_->command);
      Eigen::VectorX<bool> limited(static_cast<Eigen::Index>(applied_msg_->limited._length));
      for (std::uint32_t i = 0; i < applied_msg_->limited._length; ++i) limited(i) = applied_msg_->limited._buffer[i];
      const std::string ctrl = str(applied_msg_->controller_id);
      if (in_arm_ && k >= samples_) continue;
      record_->applied(arm_, k, applied_msg_->t, ctrl, cmd, u, limited, applied_msg_->flags,
                       str(applied_msg_->reason));
      if (k > applied_k_) {
        applied_k_ = k;
        last_applied_progress_ = Clock::now();
        repeats_ = 0;
      }
      if (recorder_ && k < samples_) {
        auto& p = pending_[k];
        p.applied = u;
        p.command = cmd.size() == u.size() ? cmd : u;
        p.controller = ctrl;
        p.have_applied = true;
        flush_pending();
      }
    }
  }

  void flush_pending() {
    for (auto it = pending_.find(next_k_); it != pending_.end() && it->second.have_profile &&
                                           it->second.have_applied;
         it = pending_.find(next_k_)) {
      auto& p = it->second;
      recorder_->add(next_k_, *p.t, p.y_clean, p.command, p.applied);
      // A swap takes effect at its sample: check who actually drove the plant there.
      auto sw = swap_at_.find(next_k_);
      if (sw != swap_at_.end()) {
        const bool ok = p.controller == sw->second;
        const std::string detail = "to " + sw->second + " at k = " + std::to_string(next_k_) +
                                   ": sample applied from " + p.controller +
                                   (ok ? "" : " (NOT the incoming controller)");
        recorder_->event({static_cast<long>(next_k_), *p.t, "swap", detail});
        record_->event(arm_, next_k_, *p.t, "swap-applied", detail);
      }
      pending_.erase(it);
      ++next_k_;
    }
  }

  void drain_control() {
    while (control_r_.take_valid(control_in_)) {
      if (str(control_in_->target) != "orchestrator") continue;
      if (control_in_->command != cdlab_msg_CONTROL_ACTIVATE) continue;
      // Handled by the phase loops (process_swap_requests), not here: the hand-over waits for
      // answers, which pumps events again.
      swap_requests_.push_back({control_in_->seq, str(control_in_->controller),
                                str(control_in_->arm),
                                static_cast<long long>(control_in_->at_sample)});
    }
  }

  void process_swap_requests() {
    while (!swap_requests_.empty()) {
      const SwapRequest r = swap_requests_.front();
      swap_requests_.erase(swap_requests_.begin());
      const std::string answer = swap_request(r.to, r.arm, r.at);
      Sample<cdlab_msg_Status> st;
      assign_string(st->component, "orchestrator");
      assign_string(st->run_id, run_id_);
      st->kind = cdlab_msg_STATUS_INFO;
      st->control_seq = r.seq;
      st->k = static_cast<unsigned long long>(std::max(last_k_, 0ll));
      assign_string(st->state, "swap");
      assign_string(st->detail, answer);
      status_w_.write(st);
    }
  }

  /// The answer of `who` to Control `seq`: "" for READY, the detail for FAULT.
  std::string wait_answer(unsigned long long seq, const std::string& who, const std::string& what) {
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    for (;;) {
      const auto r = ready_.find({who, seq});
      if (r != ready_.end()) return r->second;
      if (Clock::now() > deadline) throw std::runtime_error("no answer to " + what + " from component " + who);
      pump(std::chrono::milliseconds(20));
    }
  }

  // A live swap request (cdlab swap). For the running arm it takes effect at `at` (or
  // swap_lead samples ahead); for a later arm it is kept and sent before that arm starts, so
  // it lands at a defined sample whatever the timing.
  std::string swap_request(const std::string& to, const std::string& arm, long long at) {
    if (to != "svd" && to != "qpf") return "refused: cannot swap to \"" + to + "\" (svd or qpf)";
    const std::string where = arm.empty() ? arm_ : arm;
    int current = -1, requested = -1;
    for (std::size_t i = 0; i < s_.run.arms.size(); ++i) {
      if (s_.run.arms[i].name == arm_) current = static_cast<int>(i);
      if (s_.run.arms[i].name == where) requested = static_cast<int>(i);
    }
    if (requested < 0) return "refused: no arm \"" + where + "\" in scenario " + s_.name;
    if (requested < current) return "refused: arm " + where + " is over (running: " + arm_ + ")";
    // A later arm, or this one before its plant starts: the swap is sent with the arm's
    // scheduled swaps, before the start.
    const bool later = requested > current || !plant_running_;
    const long long samples = std::lround(s_.run.duration / s_.plant.sample_time);
    if (at < 0 || at >= samples)
      return "refused: sample " + std::to_string(at) + " is outside the arm (0.." +
             std::to_string(samples - 1) + ")";
    if (later) {
      const long long K = at > 0 ? at : o_.swap_lead;
      pending_swaps_[where].push_back({K, to});
      record_->event(where, K, K * s_.plant.sample_time, "swap-requested", "to " + to + " (pending)");
      return "swap to " + to + " at sample " + std::to_string(K) + " of arm " + where + " (pending)";
    }
    // Hand-over at a defined sample whatever the timing: the plant pauses before Profile K
    // until both controllers have acknowledged the change, then resumes.
    const std::string outgoing = active_controller_now();
    for (int attempt = 0; attempt < 5; ++attempt) {
      const long long K = at > 0 ? at : std::max(last_k_, 0ll) + o_.swap_lead;
      const auto pause = send(cdlab_msg_CONTROL_ACTIVATE, "plant", arm_, "", false, false,
                              static_cast<unsigned long long>(K));
      const std::string refused = wait_answer(pause, "plant", "pause before sample " + std::to_string(K));
      if (!refused.empty()) {
        if (at > 0) return "refused: sample " + std::to_string(K) + " has passed (arm " + arm_ + ")";
        continue;  // the plant was faster: choose a later sample
      }
      const auto a = send(cdlab_msg_CONTROL_ACTIVATE, to, arm_, "", false, false,
                          static_cast<unsigned long long>(K));
      wait_ready(a, {to}, "swap to " + to);
      if (outgoing != to) {
        const auto d = send(cdlab_msg_CONTROL_DEACTIVATE, outgoing, arm_, "", false, false,
                            static_cast<unsigned long long>(K));
        wait_ready(d, {outgoing}, "hand-over by " + outgoing);
      }
      swap_at_[K] = to;
      record_->event(arm_, K, K * s_.plant.sample_time, "swap-requested", "to " + to);
      const auto resume = send(cdlab_msg_CONTROL_ACTIVATE, "plant", arm_, "");
      wait_ready(resume, {"plant"}, "resume after the swap");
      return "swap to " + to + " at sample " + std::to_string(K) + " of arm " + arm_;
    }
    return "refused: the plant kept passing the chosen sample";
  }

  std::string active_controller_now() const {
    std::string who = current_controller_;
    for (const auto& [k, to] : swap_at_)
      if (k <= last_k_ + 1) who = to;
    return who;
  }

  // ---------------------------------------------------------------- phases
  void wait_for_components() {
    const auto deadline = Clock::now() + o_.discovery_timeout;
    for (;;) {
      pump(std::chrono::milliseconds(100));
      process_swap_requests();
      std::string missing;
      for (const auto& c : o_.components)
        if (!components_[c].seen) missing += (missing.empty() ? "" : ", ") + c;
      if (missing.empty()) break;
      if (Clock::now() > deadline)
        throw std::runtime_error("component(s) " + missing + " never appeared on domain " +
                                 std::to_string(o_.dds.domain) + ", partition " +
                                 o_.dds.partition);
    }
    waiting_for_heartbeats_ = true;
    heartbeat_status("running", "components up: plant, identifier, svd, qpf");
  }

  void heartbeat_status(const std::string& state, const std::string& detail) {
    Sample<cdlab_msg_Status> st;
    assign_string(st->component, "orchestrator");
    assign_string(st->run_id, run_id_);
    st->kind = cdlab_msg_STATUS_HEARTBEAT;
    assign_string(st->state, state);
    assign_string(st->detail, detail);
    status_w_.write(st);
  }

  void identify(experiment::ExperimentResult& res) {
    arm_ = "identification";
    const auto setup = experiment::identification_setup(s_);
    record_->event(arm_, 0, 0, "phase", "identification (" + s_.identification.mode + ")");
    const auto seq = send(cdlab_msg_CONTROL_RESET, "*", setup.arm, setup.constraint_set,
                          setup.disturbance_on, setup.noise_on);
    wait_ready(seq, o_.components, "reset for identification");
    if (s_.identification.mode == "bump") {
      const auto a = send(cdlab_msg_CONTROL_ACTIVATE, "identifier", arm_, "");
      wait_ready(a, {"identifier"}, "activate identifier");
      send(cdlab_msg_CONTROL_ACTIVATE, "plant", arm_, "");
    }
    last_progress_ = Clock::now();
    while (!done_.count("identifier") || !model_) {
      pump(std::chrono::milliseconds(100));
      process_swap_requests();
      for (const auto& f : faults_)
        if (f.first == "identifier") throw std::runtime_error("component identifier: " + f.second);
      if (Clock::now() - last_progress_ > std::chrono::seconds(30))
        throw std::runtime_error(s_.identification.mode == "bump"
                                     ? "component plant or identifier made no progress for 30 s "
                                       "during identification (last sample " +
                                           std::to_string(last_k_) + ")"
                                     : "component identifier published no model");
    }
    res.model = *model_;
    if (true_gains_msg_.size() == res.model.gains.size()) res.true_gains = true_gains_msg_;
    // The SVD controller designs on the model and reports the design.
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while (!design_reported()) {
      pump(std::chrono::milliseconds(50));
      for (const auto& f : faults_)
        if (f.first == "svd") throw std::runtime_error("component svd: " + f.second);
      if (Clock::now() > deadline)
        throw std::runtime_error("component svd reported no design for the model");
    }
    const auto j = nlohmann::json::parse(info_["svd"]);
    res.svd.lambda = j.value("lambda", std::vector<double>{});
    res.svd.mu = j.value("mu", std::vector<double>{});
    res.svd.mu_total = j.value("mu_total", 0.0);
    res.svd.controlled_directions = j.value("controlled_directions", 0);
    record_->event(arm_, last_k_, last_t_, "design", info_["svd"]);
  }

  std::string active_controller(const config::ArmSpec& arm) const {
    std::string who = arm.controller;
    for (const auto& [k, to] : swap_at_)
      if (k <= last_k_) who = to;
    return who;
  }

  bool design_reported() {
    const auto it = info_.find("svd");
    if (it == info_.end()) return false;
    try {
      return nlohmann::json::parse(it->second).contains("mu_total");
    } catch (const std::exception&) {
      return false;
    }
  }

  void run_arm(const config::ArmSpec& arm, experiment::ExperimentResult& res) {
    arm_ = arm.name;
    in_arm_ = true;
    current_controller_ = arm.controller;
    faults_.clear();
    const auto setup = experiment::arm_setup(s_, arm);
    samples_ = std::lround(s_.run.duration / s_.plant.sample_time);
    record_->event(arm_, 0, 0, "phase", "arm " + arm.name + ": " + arm.controller + " at " +
                                            arm.constraint_set);
    std::fprintf(stderr, "cdlab: %s: arm %s (%s at %s)\n", s_.name.c_str(), arm.name.c_str(),
                 arm.controller.c_str(), arm.constraint_set.c_str());
    recorder_.reset();
    pending_.clear();
    swap_at_.clear();
    next_k_ = 0;
    last_k_ = -1;
    applied_k_ = -1;
    const auto seq = send(cdlab_msg_CONTROL_RESET, "*", setup.arm, setup.constraint_set,
                          setup.disturbance_on, setup.noise_on);
    wait_ready(seq, o_.components, "reset for arm " + arm.name);
    recorder_ = std::make_unique<experiment::ArmRecorder>(
        arm.name, arm.controller, s_.constraint_set(arm.constraint_set),
        experiment::disturbance(s_, o_.seed), s_.run.duration, s_.run.settle_window, true);
    const auto a = send(cdlab_msg_CONTROL_ACTIVATE, arm.controller, arm_, "", false, false, 0);
    wait_ready(a, {arm.controller}, "activate " + arm.controller);
    std::vector<std::pair<long long, std::string>> swaps;
    for (const auto& sw : arm.swaps) swaps.emplace_back(std::lround(sw.at / s_.plant.sample_time), sw.to);
    for (const auto& p : pending_swaps_[arm.name]) swaps.push_back(p);
    std::sort(swaps.begin(), swaps.end());
    for (const auto& [K, to] : swaps) {
      const config::SwapSpec sw{K * s_.plant.sample_time, to};
      const auto q = send(cdlab_msg_CONTROL_ACTIVATE, sw.to, arm_, "", false, false,
                          static_cast<unsigned long long>(K));
      wait_ready(q, {sw.to}, "scheduled swap to " + sw.to);
      swap_at_[K] = sw.to;
      record_->event(arm_, K, sw.at, "swap-scheduled", "to " + sw.to);
    }
    send(cdlab_msg_CONTROL_ACTIVATE, "plant", arm_, "");
    plant_running_ = true;
    last_progress_ = last_applied_progress_ = Clock::now();
    while (next_k_ < samples_) {
      pump(std::chrono::milliseconds(100));
      process_swap_requests();
      if (Clock::now() - last_progress_ > std::chrono::seconds(30))
        throw std::runtime_error("component plant made no progress for 30 s in arm " + arm.name +
                                 " (last sample " + std::to_string(last_k_) + ")");
      // The plant re-publishes a sample nobody answered; ten seconds of that means the
      // controller in charge is gone.
      if (repeats_ > 0 && Clock::now() - last_applied_progress_ > std::chrono::seconds(10))
        throw std::runtime_error("component " + active_controller(arm) +
                                 " stopped answering the plant in arm " + arm.name + " (sample " +
                                 std::to_string(last_k_) + ")");
    }
    repeats_ = 0;
    plant_running_ = false;
    res.arms.push_back(recorder_->metrics());
    res.records.push_back(std::move(*recorder_));
    recorder_.reset();
  }

  const config::Scenario& s_;
  RunOptions o_;
  std::string run_id_;
  Participant p_;
  Topic<cdlab_msg_Control> control_topic_;
  Topic<cdlab_msg_Status> status_topic_;
  Topic<cdlab_msg_Profile> profile_topic_;
  Topic<cdlab_msg_AppliedInput> applied_topic_;
  Topic<cdlab_msg_ProcessModel> model_topic_;
  Writer<cdlab_msg_Control> control_w_;
  Reader<cdlab_msg_Control> control_r_;
  Writer<cdlab_msg_Status> status_w_;
  Reader<cdlab_msg_Status> status_r_;
  Reader<cdlab_msg_Profile> profile_r_;
  Reader<cdlab_msg_AppliedInput> applied_r_;
  Reader<cdlab_msg_ProcessModel> model_r_;
  WaitSet ws_;
  std::vector<ChildProcess> children_;
  std::unique_ptr<RunRecord> record_;

  Sample<cdlab_msg_Status> status_;
  Sample<cdlab_msg_Profile> profile_;
  Sample<cdlab_msg_AppliedInput> applied_msg_;
  Sample<cdlab_msg_ProcessModel> model_msg_;
  Sample<cdlab_msg_Control> control_in_;

  unsigned long long seq_ = 0;
  std::map<std::string, ComponentState> components_;
  std::map<std::pair<std::string, unsigned long long>, std::string> ready_;  // "" = ready
  std::vector<std::pair<std::string, std::string>> faults_;
  std::map<std::string, std::string> info_, done_;
  std::optional<core::ProcessModel> model_;
  Eigen::VectorXd true_gains_msg_;
  bool waiting_for_heartbeats_ = false;

  std::string arm_ = "startup";
  bool in_arm_ = false;  ///< a closed-loop arm (fixed length) rather than identification
  long long samples_ = 0;
  long long last_k_ = -1;
  long long applied_k_ = -1;
  double last_t_ = 0;
  long long next_k_ = 0;
  int repeats_ = 0;
  Clock::time_point last_progress_{};
  Clock::time_point last_applied_progress_{};
  std::unique_ptr<experiment::ArmRecorder> recorder_;
  std::map<long long, PendingSample> pending_;
  std::map<long long, std::string> swap_at_;
  std::map<std::string, std::vector<std::pair<long long, std::string>>> pending_swaps_;
  struct SwapRequest {
    unsigned long long seq;
    std::string to, arm;
    long long at;
  };
  std::vector<SwapRequest> swap_requests_;
  bool plant_running_ = false;
  std::string current_controller_;
};

}  // namespace

experiment::ExperimentResult run_over_dds(const config::Scenario& s, const RunOptions& options) {
  g_interrupted.store(false);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_int {}, old_term {};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  struct Restore {
    struct sigaction i, t;
    ~Restore() {
      sigaction(SIGINT, &i, nullptr);
      sigaction(SIGTERM, &t, nullptr);
    }
  } restore{old_int, old_term};
  Orchestrator orch(s, options);
  return orch.run();
}

std::string request_swap(const dds::DdsOptions& o, const std::string& to, const std::string& arm,
                         unsigned long long at_sample, std::chrono::seconds timeout) {
  Participant p(o.domain, o.partition, o.network);
  Topic<cdlab_msg_Control> control_topic(p);
  Topic<cdlab_msg_Status> status_topic(p);
  Writer<cdlab_msg_Control> control_w(p, control_topic);
  Reader<cdlab_msg_Status> status_r(p, status_topic);
  const auto deadline = Clock::now() + timeout;
  Sample<cdlab_msg_Status> st;
  std::string run_id;
  // The orchestrator's Status is transient-local: its latest sample names the run.
  while (run_id.empty()) {
    while (status_r.take_valid(st))
      if (str(st->component) == "orchestrator") run_id = str(st->run_id);
    if (Clock::now() > deadline)
      throw std::runtime_error("no cdlab run found on domain " + std::to_string(o.domain) +
                               ", partition " + o.partition);
    dds_sleepfor(DDS_MSECS(20));
  }
  if (!control_w.wait_for_readers(1, std::chrono::seconds(5)))
    throw std::runtime_error("the orchestrator of run " + run_id + " does not read Control");
  Sample<cdlab_msg_Control> c;
  assign_string(c->run_id, run_id);
  // A sequence number of its own range, so the answer can be told from other Status.
  c->seq = (1ull << 40) + static_cast<unsigned long long>(::getpid());
  c->command = cdlab_msg_CONTROL_ACTIVATE;
  assign_string(c->target, "orchestrator");
  assign_string(c->controller, to);
  assign_string(c->arm, arm);
  c->at_sample = at_sample;
  control_w.write(c);
  while (Clock::now() < deadline) {
    while (status_r.take_valid(st))
      if (str(st->component) == "orchestrator" && st->control_seq == c->seq) {
        const std::string answer = str(st->detail);
        if (answer.rfind("refused", 0) == 0) throw std::runtime_error(answer);
        return answer;
      }
    dds_sleepfor(DDS_MSECS(20));
  }
  throw std::runtime_error("the orchestrator of run " + run_id + " did not answer the swap request");
}

}  // namespace cdlab::orchestrator
