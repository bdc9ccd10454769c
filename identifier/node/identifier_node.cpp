// cdlab-identifier: the DDS node of the identifier (docs/PROTOCOL.md, DESIGN §4).
//
// It maps topics onto the pure library and computes nothing of its own: the bump plan, the
// identifier settings, the given model and the true gains come from cdlab_experiment, and the
// runner is driven sample by sample exactly as experiment::identify_in_process drives it, so a
// lockstep run over DDS publishes the model the in-process path computes, bit for bit.
//
//   RESET (targets me)   parse the scenario, forget everything. mode "given": publish the
//                        given model at once and Status DONE; mode "bump": build the bump
//                        plan (a plan that breaks the limits: FAULT naming alpha and the
//                        limit). Answer READY (or FAULT).
//   ACTIVATE / IDENTIFY  target = my id, at_sample K: answer every Profile k >= K of the run
//                        with the runner's command; a repeated Profile gets the cached command
//                        again (the runner does not step twice for one k).
//   ACTIVATE (other)     another command writer owns the commands from K: stop before K,
//                        unregister, no model.
//   runner done          identify, publish ProcessModel (version increasing per run), Status
//                        DONE with the JSON report, unregister the command instance.
//   no Profile for 10 s  while identifying: FAULT "plant stopped answering", no model.
//   SHUTDOWN             exit 0.

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/convert.hpp"
#include "cdlab/dds/node.hpp"
#include "cdlab/experiment/setup.hpp"
#include "cdlab/identifier/bump_test_runner.hpp"
#include "cdlab/identifier/identify.hpp"

namespace {

using namespace cdlab;
using Clock = std::chrono::steady_clock;

constexpr std::int32_t kOwnershipStrength = 30;
constexpr auto kPlantSilence = std::chrono::seconds(10);

std::string text(const char* s) { return s != nullptr ? s : ""; }
bool same(const std::string& a, const char* b) { return a == (b != nullptr ? b : ""); }

nlohmann::json json_vector(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

/// The report of Status DONE: the model, the truth when known and the sign counts.
std::string report_json(const core::ProcessModel& m, const Eigen::VectorXd& truth,
                        const ident::IdentificationReport& rep, const std::string& mode) {
  nlohmann::json j;
  j["mode"] = mode;
  j["version"] = m.version;
  j["params"] = json_vector(m.parameters);
  j["gains"] = json_vector(m.gains);
  j["true_gains"] = json_vector(truth);
  j["ci_radius"] = json_vector(m.gain_radius);
  nlohmann::json conf = nlohmann::json::array();
  for (bool c : m.confident) conf.push_back(c);
  j["confident"] = conf;
  j["tau"] = m.tau;
  j["theta"] = m.theta;
  j["noise_variance"] = m.noise_variance;
  j["unsure"] = rep.unsure;
  j["misidentified"] = rep.misidentified;
  j["misidentified_unsure"] = rep.misidentified_unsure;
  return j.dump();
}

class IdentifierNode : public dds::Node {
 public:
  IdentifierNode(const std::string& id, const dds::DdsOptions& options)
      : Node(id, options),
        profile_topic_(participant()),
        command_topic_(participant()),
        model_topic_(participant()),
        profiles_(participant(), profile_topic_),
        commands_(participant(), command_topic_, kOwnershipStrength),
        models_(participant(), model_topic_) {
    waitset().attach(profiles_.condition(), dds::kTokenData);
    dds::assign_string(command_->controller_id, id);
  }

  int run() {
    install_signal_handlers();
    while (!stop_requested()) {
      waitset().wait(std::chrono::milliseconds(100));
      while (control().take_valid(control_sample_)) on_control(*control_sample_);
      while (profiles_.take_valid(profile_sample_)) on_profile(*profile_sample_);
      check_silence();
      heartbeat_if_due(state());
    }
    release_commands();
    return 0;
  }

 private:
  const std::string& state() const {
    static const std::string fault = "fault", identifying = "identifying", armed = "armed",
                             idle = "idle";
    if (fault_) return fault;
    if (active_) return identifying;
    if (runner_ && !runner_->done()) return armed;
    return idle;
  }

  void on_control(const cdlab_msg_Control& c) {
    const std::string target = text(c.target);
    if (c.command == cdlab_msg_CONTROL_RESET) {
      if (targets_me(c)) on_reset(c);
      return;
    }
    if (c.command == cdlab_msg_CONTROL_SHUTDOWN) {
      if (targets_me(c)) {
        release_commands();
        status(cdlab_msg_STATUS_READY, "idle", "shutting down", c.seq);
        request_stop();
      }
      return;
    }
    if (!run_id().empty() && !same(run_id(), c.run_id)) return;  // another run's command
    const bool mine = target == component();
    if ((c.command == cdlab_msg_CONTROL_ACTIVATE || c.command == cdlab_msg_CONTROL_IDENTIFY) &&
        mine) {
      activate(c);
      return;
    }
    if (c.command == cdlab_msg_CONTROL_ACTIVATE && target != "plant" && target != "orchestrator" &&
        target != "*" && !mine) {
      // Another command writer takes over at K: answer only k < K.
      if (active_) stop_at_ = c.at_sample;
      if (active_ && answered_ && answered_k_ + 1 >= c.at_sample)
        abort("another writer (" + target + ") took over");
      return;
    }
    if (c.command == cdlab_msg_CONTROL_DEACTIVATE && mine) {
      if (active_) stop_at_ = c.at_sample;
      if (active_ && answered_ && answered_k_ + 1 >= c.at_sample) abort("deactivated");
      status(cdlab_msg_STATUS_READY, state(), "", c.seq);
      return;
    }
    if (targets_me(c)) status(cdlab_msg_STATUS_READY, state(), "nothing to do", c.seq);
  }

  void on_reset(const cdlab_msg_Control& c) {
    release_commands();
    const std::string run = text(c.run_id);
    if (run != run_id()) version_ = 0;
    set_run_id(run);
    set_sample(0);
    dds::assign_string(command_->run_id, run);
    scenario_.reset();
    runner_.reset();
    active_ = false;
    answered_ = false;
    // Profiles of the previous arm (same run id) may still arrive: after a RESET of everyone
    // the plant restarts at k = 0, so the samples count from there.
    synced_ = text(c.target) == component();
    stop_at_.reset();
    fault_ = false;
    try {
      scenario_ = config::parse_scenario(text(c.scenario_toml), "<control>");
    } catch (const std::exception& e) {
      fault_ = true;
      fault(std::string("scenario: ") + e.what(), c.seq);
      return;
    }
    const config::Scenario& s = *scenario_;
    try {
      truth_ = experiment::true_gains(s);
    } catch (const std::exception&) {
      truth_.resize(0);
    }
    if (s.identification.mode == "given") {
      try {
        core::ProcessModel m = experiment::given_model(s);
        m.version = ++version_;
        ident::GainEstimate est;
        est.gains = m.gains;
        est.radius = m.gain_radius;
        est.confident = m.confident;
        ident::IdentificationReport rep;
        try {
          rep = ident::make_report(est, truth_.size() == m.gains.size()
                                            ? std::optional<Eigen::VectorXd>(truth_)
                                            : std::nullopt);
        } catch (const std::exception&) {
          rep = ident::make_report(est);
        }
        publish(m);
        status(cdlab_msg_STATUS_DONE, "idle", report_json(m, truth_, rep, "given"));
      } catch (const std::exception& e) {
        fault_ = true;
        fault(std::string("given model: ") + e.what(), c.seq);
        return;
      }
      status(cdlab_msg_STATUS_READY, state(), "given model published", c.seq);
      return;
    }
    try {
      runner_.emplace(experiment::bump_plan(s));
      y_.resize(s.plant.n);
    } catch (const std::exception& e) {
      runner_.reset();
      fault_ = true;
      fault(std::string("bump plan: ") + e.what(), c.seq);
      return;
    }
    status(cdlab_msg_STATUS_READY, state(),
           "bump plan: " + std::to_string(runner_->plan().tests) + " tests, " +
               std::to_string(runner_->samples_to_done()) + " samples",
           c.seq);
  }

  void activate(const cdlab_msg_Control& c) {
    if (!runner_ || runner_->done()) {
      fault(scenario_ && scenario_->identification.mode == "given"
                ? "nothing to identify: identification.mode = \"given\""
                : "not armed: no usable RESET (or the plan already ran)",
            c.seq);
      return;
    }
    active_ = true;
    activate_at_ = c.at_sample;
    stop_at_.reset();
    last_profile_ = Clock::now();
    status(cdlab_msg_STATUS_READY, state(),
           "identifying from sample " + std::to_string(c.at_sample), c.seq);
  }

  void on_profile(const cdlab_msg_Profile& p) {
    if (!same(run_id(), p.run_id)) return;
    if (!synced_) {
      if (p.k != 0) return;
      synced_ = true;
    }
    if (!active_) return;
    last_profile_ = Clock::now();
    if (answered_ && p.k == answered_k_) {
      commands_.write(command_);  // repeat: same command, no second step
      return;
    }
    if (p.k < activate_at_) return;
    if (stop_at_ && p.k >= *stop_at_) {
      abort("another writer took over at sample " + std::to_string(*stop_at_));
      return;
    }
    set_sample(p.k);
    try {
      dds::copy_to(p.y, y_);
      const Eigen::VectorXd& u = runner_->on_sample(static_cast<std::int64_t>(p.k), p.t, y_);
      command_->k = p.k;
      dds::assign(command_->u, u);
      commands_.write(command_);
      registered_ = true;
      answered_ = true;
      answered_k_ = p.k;
    } catch (const std::exception& e) {
      fault_ = true;
      fault(std::string("bump test at sample ") + std::to_string(p.k) + ": " + e.what());
      stop();
      return;
    }
    if (runner_->done())
      finish();
    else if (stop_at_ && p.k + 1 >= *stop_at_)
      abort("another writer took over at sample " + std::to_string(*stop_at_));
  }

  /// The plan is done: the same identify() call as experiment::identify_in_process.
  void finish() {
    const config::Scenario& s = *scenario_;
    std::optional<Eigen::VectorXd> c_true;
    if (s.plant.structure != core::StructureKind::general) c_true = s.plant.parameters;
    try {
      const std::uint32_t version = version_ + 1;
      const ident::IdentificationResult r = ident::identify(
          runner_->data(), s.plant.n, experiment::identifier_settings(s), c_true, version);
      if (r.status != ident::IdentifyStatus::ok) {
        fault_ = true;
        fault(std::string("identification failed (") + ident::to_string(r.status) +
              "): " + r.message);
      } else {
        version_ = version;
        publish(r.model);
        status(cdlab_msg_STATUS_DONE, "idle", report_json(r.model, truth_, r.report, "bump"), 0,
               answered_k_);
      }
    } catch (const std::exception& e) {
      fault_ = true;
      fault(std::string("identification failed: ") + e.what());
    }
    stop();
  }

  void publish(const core::ProcessModel& m) {
    dds::to_message(m, *model_sample_);
    dds::assign_string(model_sample_->run_id, run_id());
    if (truth_.size() == m.gains.size())
      dds::assign(model_sample_->true_gains, truth_);
    else
      model_sample_->true_gains._length = 0;
    models_.write(model_sample_);
  }

  void check_silence() {
    if (!active_ || Clock::now() - last_profile_ < kPlantSilence) return;
    fault_ = true;
    fault("plant stopped answering: no Profile for 10 s" +
          (answered_ ? " after sample " + std::to_string(answered_k_) : std::string()));
    stop();
  }

  /// Ends the identification without a model (not a fault: another writer took over).
  void abort(const std::string& why) {
    status(cdlab_msg_STATUS_INFO, "idle", "identification stopped without a model: " + why);
    stop();
  }

  void stop() {
    active_ = false;
    stop_at_.reset();
    release_commands();
  }

  void release_commands() {
    if (!registered_) return;
    try {
      commands_.unregister(*command_);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: unregister: %s\n", component().c_str(), e.what());
    }
    registered_ = false;
  }

  dds::Topic<cdlab_msg_Profile> profile_topic_;
  dds::Topic<cdlab_msg_ActuatorCommand> command_topic_;
  dds::Topic<cdlab_msg_ProcessModel> model_topic_;
  dds::Reader<cdlab_msg_Profile> profiles_;
  dds::Writer<cdlab_msg_ActuatorCommand> commands_;
  dds::Writer<cdlab_msg_ProcessModel> models_;
  dds::Sample<cdlab_msg_Control> control_sample_;
  dds::Sample<cdlab_msg_Profile> profile_sample_;
  dds::Sample<cdlab_msg_ActuatorCommand> command_;
  dds::Sample<cdlab_msg_ProcessModel> model_sample_;

  std::optional<config::Scenario> scenario_;
  std::optional<ident::BumpTestRunner> runner_;
  Eigen::VectorXd truth_;
  Eigen::VectorXd y_;
  std::uint32_t version_ = 0;  // last model version published in this run
  bool active_ = false;
  bool fault_ = false;
  bool registered_ = false;  // the command instance was written and not unregistered
  bool answered_ = false;
  bool synced_ = false;  // a Profile of the current arm has been seen (see on_reset)
  unsigned long long answered_k_ = 0;
  unsigned long long activate_at_ = 0;
  std::optional<unsigned long long> stop_at_;
  Clock::time_point last_profile_{};
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cdlab-identifier: bump tests on the plant, least squares, 95% intervals, model"};
  cdlab::dds::DdsOptions dds;
  std::string id = "identifier";
  cdlab::dds::add_dds_options(app, dds);
  app.add_option("--id", id, "component id on Status and ActuatorCommand")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    IdentifierNode node(id, dds);
    return node.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cdlab-identifier: %s\n", e.what());
    return 1;
  }
}
