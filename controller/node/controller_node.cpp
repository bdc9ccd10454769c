// cdlab-svd / cdlab-qpf: one generic DDS node around a core::ControllerCore (docs/PROTOCOL.md,
// DESIGN §5, §6). The two executables differ only in the core they build
// (CDLAB_CONTROLLER_KIND) and their default id and ownership strength.
//
// The node computes nothing of its own: the core comes from experiment::make_controller and
// is driven in the order experiment::run_in_process uses (start(u_applied of sample K) when it
// takes over at K, then step(y_k, u_applied_k, limited_k) per sample), so a lockstep run over
// DDS gives the in-process numbers bit for bit.
//
//   RESET (targets me)   parse the scenario, build a fresh core (QPF: the RESET's constraint
//                        set), re-apply the run's model when one is known, standby (the
//                        command instance is unregistered if it had been written).
//   ProcessModel         every new model (run, version) of the current run: set_model and
//                        Status INFO with the design as JSON; an unusable one: Status FAULT,
//                        the previous design stays. A model equal in content to the one in
//                        force is reported but not redesigned (no restart mid-run).
//   ACTIVATE target=me   at_sample K: answer every Profile k >= K; the first answered sample
//                        starts the core bumplessly from that Profile's u_applied.
//   ACTIVATE other       (not "plant" or "orchestrator", whose ACTIVATE is a swap request
//                        to the orchestrator): answer only k < K, unregister after K - 1.
//   DEACTIVATE me        the same as another writer's ACTIVATE.
//   Profile k (run)      remembered always (hot standby); when active and not yet answered:
//                        step and write ActuatorCommand{k}; a repeat of an answered k gets
//                        the same command again, without a second step.
//                        After a RESET of everyone, Profiles count from k = 0 on (older
//                        ones belong to the previous arm of the same run).
//   SET_CONSTRAINTS      QPF: set_constraints (weights reset); SVD: nothing to do.
//   SHUTDOWN             exit 0.
// Per sample nothing is allocated here: Samples and Eigen vectors are sized at RESET.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/convert.hpp"
#include "cdlab/dds/node.hpp"
#include "cdlab/experiment/setup.hpp"
#include "cdlab/qpf/qpf_controller.hpp"
#include "cdlab/svd/svd_controller.hpp"

#ifndef CDLAB_CONTROLLER_KIND
#error "CDLAB_CONTROLLER_KIND must name the core (\"svd\" or \"qpf\")"
#endif
#ifndef CDLAB_DEFAULT_STRENGTH
#error "CDLAB_DEFAULT_STRENGTH must give the default ownership strength"
#endif

namespace {

using namespace cdlab;

std::string text(const char* s) { return s != nullptr ? s : ""; }
bool same(const std::string& a, const char* b) { return a == (b != nullptr ? b : ""); }

/// Same content (all but the version): a re-published model needs no redesign.
bool same_content(const core::ProcessModel& a, const core::ProcessModel& b) {
  auto eq = [](const auto& x, const auto& y) {
    return x.rows() == y.rows() && x.cols() == y.cols() && (x.size() == 0 || x == y);
  };
  return a.structure == b.structure && a.n == b.n && eq(a.parameters, b.parameters) &&
         eq(a.parameter_covariance, b.parameter_covariance) && eq(a.gains, b.gains) &&
         eq(a.gain_radius, b.gain_radius) && a.confident == b.confident && eq(a.u, b.u) &&
         eq(a.v, b.v) && a.tau == b.tau && a.theta == b.theta &&
         a.noise_variance == b.noise_variance;
}

class ControllerNode : public dds::Node {
 public:
  ControllerNode(std::string kind, const std::string& id, std::int32_t strength,
                 const dds::DdsOptions& options)
      : Node(id, options),
        kind_(std::move(kind)),
        profile_topic_(participant()),
        command_topic_(participant()),
        model_topic_(participant()),
        profiles_(participant(), profile_topic_),
        models_(participant(), model_topic_),
        commands_(participant(), command_topic_, strength) {
    waitset().attach(profiles_.condition(), dds::kTokenData);
    waitset().attach(models_.condition(), dds::kTokenModel);
    dds::assign_string(command_->controller_id, id);
  }

  int run() {
    install_signal_handlers();
    while (!stop_requested()) {
      waitset().wait(std::chrono::milliseconds(100));
      while (control().take_valid(control_sample_)) on_control(*control_sample_);
      while (models_.take_valid(model_sample_)) on_model(*model_sample_);
      while (profiles_.take_valid(profile_sample_)) on_profile(*profile_sample_);
      heartbeat_if_due(state());
    }
    release();
    return 0;
  }

 private:
  const std::string& state() const {
    static const std::string fault = "fault", active = "active", standby = "standby";
    if (fault_) return fault;
    return from_ ? active : standby;
  }

  // ------------------------------------------------------------------ control

  void on_control(const cdlab_msg_Control& c) {
    const std::string target = text(c.target);
    const bool mine = target == component();
    switch (c.command) {
      case cdlab_msg_CONTROL_RESET:
        if (targets_me(c)) on_reset(c);
        return;
      case cdlab_msg_CONTROL_SHUTDOWN:
        if (targets_me(c)) {
          release();
          status(cdlab_msg_STATUS_READY, state(), "shutting down", c.seq);
          request_stop();
        }
        return;
      default:
        break;
    }
    if (!run_id().empty() && !same(run_id(), c.run_id)) return;  // another run's command
    switch (c.command) {
      case cdlab_msg_CONTROL_ACTIVATE:
        if (mine) {
          activate(c);
        } else if (target != "plant" && target != "orchestrator" && target != "*") {
          hand_over(c.at_sample);
        }
        return;
      case cdlab_msg_CONTROL_DEACTIVATE:
        if (mine) {
          hand_over(c.at_sample);
          status(cdlab_msg_STATUS_READY, state(), "", c.seq);
        }
        return;
      case cdlab_msg_CONTROL_SET_CONSTRAINTS:
        if (targets_me(c)) set_constraints(c);
        return;
      default:
        if (mine) status(cdlab_msg_STATUS_READY, state(), "nothing to do", c.seq);
        return;
    }
  }

  void on_reset(const cdlab_msg_Control& c) {
    release();
    const std::string run = text(c.run_id);
    in_force_.reset();  // the core is rebuilt: nothing is designed yet
    set_run_id(run);
    set_sample(0);
    dds::assign_string(command_->run_id, run);
    from_.reset();
    until_.reset();
    need_start_ = true;
    seen_ = false;
    // Profiles of the previous arm (same run id, the plant not yet reset) may still be queued
    // or in flight: after a RESET of everyone the plant restarts at k = 0, so wait for it.
    // A RESET of this node alone (a restarted controller joining a running plant) takes the
    // plant's samples as they come.
    synced_ = text(c.target) == component();
    answered_ = false;
    fault_ = false;
    core_.reset();
    scenario_.reset();
    try {
      scenario_ = config::parse_scenario(text(c.scenario_toml), "<control>");
      constraint_set_ = text(c.constraint_set);
      if (constraint_set_.empty()) constraint_set_ = scenario_->identification.constraint_set;
      core_ = experiment::make_controller(*scenario_, kind_, constraint_set_);
      const int n = scenario_->plant.n;
      y_.setZero(n);
      u_applied_.setZero(n);
      u_next_.setZero(n);
      limited_.setZero(n);
      dds::reserve(command_->u, static_cast<std::uint32_t>(n));
    } catch (const std::exception& e) {
      core_.reset();
      fault_ = true;
      fault(std::string("reset: ") + e.what(), c.seq);
      return;
    }
    // The run's model, if it came already (it is TRANSIENT_LOCAL and may precede the RESET).
    if (latest_ && latest_run_ == run) apply_model(*latest_);
    status(cdlab_msg_STATUS_READY, state(),
           core_->has_model() ? "standby, designed" : "standby, waiting for a model", c.seq);
  }

  void activate(const cdlab_msg_Control& c) {
    if (!core_) {
      fault("activate: no usable RESET", c.seq);
      return;
    }
    if (!from_ || until_) {
      from_ = c.at_sample;
      until_.reset();
      need_start_ = true;
    }
    status(cdlab_msg_STATUS_READY, "active",
           std::string("active from sample ") + std::to_string(*from_) +
               (core_->has_model() ? "" : " (no model yet)"),
           c.seq);
    answer();  // the remembered Profile may already be one we own
  }

  /// Another writer owns the commands from sample K: answer only k < K.
  void hand_over(unsigned long long at) {
    if (!from_) return;
    if (at <= *from_) {  // never took over
      from_.reset();
      until_.reset();
      release();
      return;
    }
    until_ = at;
    if (answered_ && answered_k_ + 1 >= at) stop();
  }

  void set_constraints(const cdlab_msg_Control& c) {
    const std::string name = text(c.constraint_set);
    auto* qpf = dynamic_cast<qpf::QpfController*>(core_.get());
    if (qpf == nullptr) {
      status(cdlab_msg_STATUS_READY, state(), "constraint set not used by " + kind_, c.seq);
      return;
    }
    try {
      qpf->set_constraints(scenario_->constraint_set(name));
      constraint_set_ = name;
    } catch (const std::exception& e) {
      fault(std::string("set constraints: ") + e.what(), c.seq);
      return;
    }
    status(cdlab_msg_STATUS_READY, state(), "constraint set " + name, c.seq);
  }

  // ------------------------------------------------------------------ models

  void on_model(const cdlab_msg_ProcessModel& msg) {
    const std::string run = text(msg.run_id);
    const bool current = run == run_id();
    if (current && in_force_ && in_force_->version == msg.version && latest_run_ == run) return;
    core::ProcessModel m;
    try {
      m = dds::from_message(msg);
    } catch (const std::exception& e) {
      if (current)
        fault("ProcessModel version " + std::to_string(msg.version) + " unusable: " + e.what() +
              (core_ && core_->has_model() ? "; the previous design stays" : ""));
      return;
    }
    latest_ = m;
    latest_run_ = run;
    if (current && core_) apply_model(m);
  }

  void apply_model(const core::ProcessModel& m) {
    if (in_force_ && same_content(*in_force_, m)) {
      in_force_->version = m.version;
      status(cdlab_msg_STATUS_INFO, state(), design_json(true));
      return;
    }
    try {
      core_->set_model(m);
    } catch (const std::exception& e) {
      fault("ProcessModel version " + std::to_string(m.version) + " unusable: " + e.what() +
            (core_->has_model() ? "; the previous design stays" : ""));
      return;
    }
    in_force_ = m;
    fault_ = false;
    need_start_ = true;  // a running core takes the new design over from the applied input
    status(cdlab_msg_STATUS_INFO, state(), design_json(false));
  }

  std::string design_json(bool unchanged) const {
    nlohmann::json j;
    j["controller"] = kind_;
    j["model_version"] = in_force_ ? in_force_->version : 0;
    j["unchanged"] = unchanged;
    if (const auto* s = dynamic_cast<const svd::SvdController*>(core_.get())) {
      const svd::SvdDesign& d = s->design();
      nlohmann::json lambda = nlohmann::json::array(), mu = nlohmann::json::array(),
                     status = nlohmann::json::array();
      for (const auto& dir : d.directions) {
        status.push_back(svd::to_string(dir.status));
        if (dir.status != svd::DirectionStatus::controlled) continue;
        lambda.push_back(dir.tuning.lambda);
        mu.push_back(dir.mu_peak);
      }
      j["lambda"] = lambda;
      j["mu"] = mu;
      j["mu_total"] = d.info.system_mu;
      j["controlled_directions"] = d.info.controlled_directions;
      j["direction_status"] = status;
      j["design_status"] = svd::to_string(d.info.status);
    } else if (const auto* q = dynamic_cast<const qpf::QpfController*>(core_.get())) {
      j["constraint_set"] = constraint_set_;
      j["alpha"] = q->alpha();
    }
    return j.dump();
  }

  // ------------------------------------------------------------------ samples

  void on_profile(const cdlab_msg_Profile& p) {
    if (!core_ || !same(run_id(), p.run_id)) return;
    if (!synced_) {
      if (p.k != 0) return;
      synced_ = true;
    }
    if (!seen_ || p.k != seen_k_) {
      // A new sample (or the repeat of one we missed): remember it, active or not.
      try {
        dds::copy_to(p.y, y_);
        if (p.u_applied._length == 0)
          u_applied_.setZero();
        else
          dds::copy_to(p.u_applied, u_applied_);
        if (p.limited._length == 0)
          limited_.setZero();
        else
          dds::copy_to(p.limited, limited_);
      } catch (const std::exception& e) {
        fault(std::string("Profile ") + std::to_string(p.k) + ": " + e.what());
        return;
      }
      seen_ = true;
      seen_k_ = p.k;
      set_sample(p.k);
    }
    answer();
  }

  /// Answers the remembered sample when it is ours: a new one is stepped, an answered one
  /// gets the same command again.
  void answer() {
    if (!seen_ || !from_ || seen_k_ < *from_) return;
    if (until_ && seen_k_ >= *until_) {
      stop();
      return;
    }
    if (answered_ && answered_k_ == seen_k_) {
      commands_.write(command_);
      return;
    }
    if (!core_->has_model()) {
      if (!fault_) {
        fault_ = true;
        fault("active at sample " + std::to_string(seen_k_) + " without a usable model");
      }
      return;
    }
    try {
      if (need_start_) {
        core_->start(u_applied_);
        need_start_ = false;
      }
      core_->step(y_, u_applied_, limited_, u_next_);
    } catch (const std::exception& e) {
      if (!fault_) {
        fault_ = true;
        fault("step at sample " + std::to_string(seen_k_) + ": " + e.what());
      }
      return;
    }
    fault_ = false;
    command_->k = seen_k_;
    dds::assign(command_->u, u_next_);
    commands_.write(command_);
    registered_ = true;
    answered_ = true;
    answered_k_ = seen_k_;
    if (until_ && seen_k_ + 1 >= *until_) stop();  // ownership passes at once
  }

  void stop() {
    from_.reset();
    until_.reset();
    need_start_ = true;
    release();
  }

  void release() {
    if (!registered_) return;
    try {
      commands_.unregister(*command_);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: unregister: %s\n", component().c_str(), e.what());
    }
    registered_ = false;
  }

  std::string kind_;
  dds::Topic<cdlab_msg_Profile> profile_topic_;
  dds::Topic<cdlab_msg_ActuatorCommand> command_topic_;
  dds::Topic<cdlab_msg_ProcessModel> model_topic_;
  dds::Reader<cdlab_msg_Profile> profiles_;
  dds::Reader<cdlab_msg_ProcessModel> models_;
  dds::Writer<cdlab_msg_ActuatorCommand> commands_;
  dds::Sample<cdlab_msg_Control> control_sample_;
  dds::Sample<cdlab_msg_Profile> profile_sample_;
  dds::Sample<cdlab_msg_ProcessModel> model_sample_;
  dds::Sample<cdlab_msg_ActuatorCommand> command_;

  std::optional<config::Scenario> scenario_;
  std::string constraint_set_;
  std::unique_ptr<core::ControllerCore> core_;
  std::optional<core::ProcessModel> latest_;  // latest usable model received, any run
  std::string latest_run_;
  std::optional<core::ProcessModel> in_force_;  // the model the core is designed for

  std::optional<unsigned long long> from_;   // active for k >= from_ ...
  std::optional<unsigned long long> until_;  // ... and k < until_
  bool need_start_ = true;
  bool seen_ = false;
  bool synced_ = false;  // a Profile of the current arm has been seen (see on_reset)
  unsigned long long seen_k_ = 0;
  bool answered_ = false;
  unsigned long long answered_k_ = 0;
  bool registered_ = false;
  bool fault_ = false;
  Eigen::VectorXd y_, u_applied_, u_next_;
  Eigen::VectorX<bool> limited_;
};

}  // namespace

int main(int argc, char** argv) {
  const std::string kind = CDLAB_CONTROLLER_KIND;
  CLI::App app{"cdlab-" + kind + ": the " + kind + " controller as a DDS node"};
  cdlab::dds::DdsOptions dds;
  std::string id = kind;
  int strength = CDLAB_DEFAULT_STRENGTH;
  cdlab::dds::add_dds_options(app, dds);
  app.add_option("--id", id, "component id on Status and ActuatorCommand")->capture_default_str();
  app.add_option("--strength", strength, "ownership strength of the command writer")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    ControllerNode node(kind, id, strength, dds);
    return node.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cdlab-%s: %s\n", kind.c_str(), e.what());
    return 1;
  }
}
