// The DDS node around any core::ControllerCore (docs/PROTOCOL.md, docs/SDK.md).
//
// The node computes nothing of its own: the core comes from config::build_controller (the
// same call the in-process experiment makes) and is driven in the order the in-process
// experiment uses (set_constraints, set_model, start(u_applied of the first owned sample),
// then step per sample), so a lockstep run over DDS gives the in-process numbers bit for bit.
//
//   RESET          parse the scenario, build a fresh core for [controllers.ID] with the arm's
//                  constraint set, design on the run's model when it is known; standby.
//                  An oracle arm (the RESET's arm has model = "true") designs at once on
//                  config::true_model of the RESET's scenario and keeps it for the whole arm;
//                  the next RESET of an identified arm goes back to the run's model.
//                  After a RESET of everyone, Profiles count from k = 0 on (older ones of the
//                  same run belong to the previous arm); a RESET of this node alone (a
//                  restarted controller joining a running plant) takes samples as they come.
//   ProcessModel   every new model (run, version) of the current run: set_model and a
//                  ControllerDesign sample; a model equal in content to the one in force is
//                  reported unchanged, not redesigned (no restart mid-run). An unusable one:
//                  Status FAULT, the previous design stays. In an oracle arm it is only kept
//                  for the arms after it.
//   ACTIVATE K     own the commands from sample K on (dds::CommandWriter's timeline).
//   DEACTIVATE K   own none from K on; the instance is given up right after K - 1.
//   Profile k      remembered always (hot standby); when owned and not yet answered: step
//                  (start first when k - 1 was not answered by this node) and write
//                  ActuatorCommand{k}; a repeat of an answered k gets the same command again.
//   SET_CONSTRAINTS  the core's set_constraints.
//   STOP           own nothing, give up the instance; standby.
// Per sample nothing is allocated here: Samples and Eigen vectors are sized at RESET.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "cdlab/config/controllers.hpp"
#include "cdlab/config/scenario.hpp"
#include "cdlab/config/scenario_reference.hpp"
#include "cdlab/config/true_model.hpp"
#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/command_writer.hpp"
#include "cdlab/dds/component.hpp"
#include "cdlab/dds/convert.hpp"
#include "cdlab/dds/sample_timeline.hpp"
#include "cdlab/sdk/controller_node.hpp"

namespace cdlab::sdk {
namespace {

using dds::Answer;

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

class ControllerNode : public dds::Component {
 public:
  ControllerNode(const core::ControllerRegistry& registry, std::string kind, const std::string& id,
                 std::int32_t strength, const dds::DdsOptions& options,
                 dds::SampleTimeline* timeline = nullptr)
      : Component(id, options),
        timeline_(timeline),
        registry_(registry),
        kind_(std::move(kind)),
        models_(participant()),
        designs_(participant()),
        profiles_(participant()),
        commands_(participant(), id, strength) {
    attach(profiles_.condition());
    attach(models_.condition());
    count_published(commands_.writer());
    count_published(designs_);
    dds::assign_string(design_->component_id, id);
    dds::assign_string(design_->kind, kind_);
  }

 protected:
  std::string state() const override {
    if (!core_) return "idle";
    return commands_.owns_from(seen_ ? seen_k_ : 0) ? "active" : "standby";
  }

  Answer on_reset(const cdlab_msg_Control& c) override {
    // Parsed and built before anything changes: a RESET the controller refuses leaves it in
    // its run and state (the Component puts the run id back).
    config::Scenario s =
        config::parse_scenario(std::string(dds::text(c.scenario_toml)), "<control>");
    const config::ControllerSpec& spec = s.controller(id());
    if (spec.kind != kind_)
      return Answer::refuse("controllers." + id() + ".kind is \"" + spec.kind +
                            "\" but this node serves \"" + kind_ + "\"");
    std::string cs(dds::text(c.constraint_set));
    if (cs.empty()) cs = s.identification.constraint_set;
    auto core = config::build_controller(registry_, s, id(), cs);

    // Committed: forget the previous arm.
    in_force_.reset();
    oracle_ = false;  // until this RESET's arm says otherwise
    scenario_.reset();
    seen_ = false;
    warned_ = false;
    // See the header: after a RESET of everyone the plant restarts at k = 0.
    synced_ = dds::text(c.target) == id();
    commands_.reset(run_id(), 0);
    core_ = std::move(core);
    // Echoed in every ControllerDesign: kept only when it is a name a scenario could have.
    const std::string_view arm = dds::text(c.arm);
    arm_ = arm.size() <= config::limits::kMaxNameLength ? std::string(arm) : std::string();
    for (const auto& a : s.run.arms)
      if (a.name == arm_) oracle_ = a.model == "true";
    const int n = s.plant.n;
    y_.setZero(n);
    u_applied_.setZero(n);
    u_next_.setZero(n);
    limited_.setZero(n);
    commands_.reset(run_id(), n);
    if (oracle_) {
      // The plant's own model, from the scenario just parsed and validated: the same bits the
      // in-process experiment designs on (docs/DESIGN.md "Oracle arms").
      apply_model(config::true_model(s));
      scenario_ = std::move(s);
      if (!in_force_) return Answer::refuse("the true model of arm " + arm_ + " is unusable");
      return Answer::ready("standby, designed for the true model (arm " + arm_ + ")");
    }
    scenario_ = std::move(s);
    // The run's model, if it came already (it is transient-local and may precede the RESET).
    if (latest_ && latest_run_ == run_id()) apply_model(*latest_);
    return Answer::ready(core_->has_model() ? "standby, designed" : "standby, waiting for a model");
  }

  Answer on_activate(const cdlab_msg_Control& c) override {
    if (!core_) return Answer::refuse("ACTIVATE: no usable RESET");
    commands_.activate(c.at_sample);
    answer();  // the remembered Profile may already be one we own
    return Answer::ready("active from sample " + std::to_string(c.at_sample) +
                         (core_->has_model() ? "" : " (no model yet)"));
  }

  Answer on_deactivate(const cdlab_msg_Control& c) override {
    commands_.deactivate(c.at_sample);
    return Answer::ready("owns no sample from " + std::to_string(c.at_sample) + " on");
  }

  Answer on_set_constraints(const cdlab_msg_Control& c) override {
    if (!core_ || !scenario_) return Answer::refuse("SET_CONSTRAINTS: no usable RESET");
    const std::string name(dds::text(c.constraint_set));
    core_->set_constraints(scenario_->constraint_set(name));
    return Answer::ready("constraint set " + name);
  }

  Answer on_stop(const cdlab_msg_Control&) override {
    commands_.stop();
    return Answer::ready("standby");
  }

  void on_shutdown() override { commands_.release(); }

  void on_wake() override {
    if (timeline_) wake_ns_ = dds::SampleTimeline::now();
    while (models_.take()) guarded("ProcessModel", [&] { on_model(models_.sample()); });
    while (profiles_.take()) {
      if (timeline_) taken_ns_ = dds::SampleTimeline::now();
      on_profile(profiles_.sample());
    }
  }

 private:
  void on_model(const cdlab_msg_ProcessModel& msg) {
    const std::string run(dds::text(msg.run_id));
    const bool current = run == run_id();
    // A repeat of the model we have (in an oracle arm the identified one is only kept).
    if (current && latest_run_ == run &&
        (oracle_ ? latest_ && latest_->version == msg.version
                 : in_force_ && in_force_->version == msg.version))
      return;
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
    if (current && core_ && !oracle_) apply_model(m);
  }

  void apply_model(const core::ProcessModel& m) {
    if (in_force_ && same_content(*in_force_, m)) {
      in_force_->version = m.version;
      publish_design(true);
      return;
    }
    try {
      core_->set_model(m);
    } catch (const std::exception& e) {
      fault("set_model(version " + std::to_string(m.version) + "): " + e.what() +
            (core_->has_model() ? "; the previous design stays" : ""));
      return;
    }
    in_force_ = m;
    need_start_ = true;  // a running core takes the new design over from the applied input
    publish_design(false);
  }

  void publish_design(bool unchanged) {
    dds::assign_string(design_->run_id, run_id());
    design_->model_version = in_force_ ? in_force_->version : 0;
    design_->unchanged = unchanged;
    dds::assign_string(design_->arm, arm_);
    dds::assign_string(design_->model, oracle_ ? "true" : "identified");
    dds::to_message(core_->design_report(), *design_);
    designs_.write(design_);
  }

  void on_profile(const cdlab_msg_Profile& p) {
    if (!core_ || dds::text(p.run_id) != run_id()) return;
    if (!synced_) {
      if (p.k != 0) return;
      synced_ = true;
    }
    if (!seen_ || p.k != seen_k_) {
      // A new sample (or the repeat of one we missed): remember it, active or not.
      const bool ok = guarded("Profile", [&] {
        dds::copy_to(p.y, y_);
        if (p.u_applied._length == 0)
          u_applied_.setZero();
        else
          dds::copy_to(p.u_applied, u_applied_);
        if (p.limited._length == 0)
          limited_.setZero();
        else
          dds::copy_to(p.limited, limited_);
      });
      if (!ok) return;
      seen_ = true;
      seen_k_ = p.k;
      set_sample(p.k);
      if (timeline_) {
        timeline_->mark_at(dds::TimelineEvent::controller_wake, p.k, wake_ns_);
        timeline_->mark_at(dds::TimelineEvent::profile_taken, p.k, taken_ns_);
      }
    }
    answer();
  }

  /// Answers the remembered sample when it is ours: a new one is stepped, an answered one
  /// gets the same command again.
  void answer() {
    if (!seen_ || !commands_.owns(seen_k_)) return;
    if (commands_.answered(seen_k_)) {
      commands_.resend();
      return;
    }
    if (!core_->has_model()) {
      if (!warned_) {
        warned_ = true;
        fault("active at sample " + std::to_string(seen_k_) + " without a usable model");
      }
      return;
    }
    const bool ok = guarded("step", [&] {
      if (need_start_ || !commands_.answered_previous(seen_k_)) {
        core_->start(u_applied_);
        need_start_ = false;
      }
      core_->step(y_, u_applied_, limited_, u_next_);
    });
    if (!ok) return;
    if (timeline_) timeline_->mark(dds::TimelineEvent::step_done, seen_k_);
    commands_.write(seen_k_, u_next_);
    if (timeline_) timeline_->mark(dds::TimelineEvent::command_written, seen_k_);
  }

  dds::SampleTimeline* timeline_;  // --timeline (bench_timeline); null when off
  std::int64_t wake_ns_ = 0, taken_ns_ = 0;
  const core::ControllerRegistry& registry_;
  std::string kind_;
  std::optional<config::Scenario> scenario_;
  std::unique_ptr<core::ControllerCore> core_;

  // In: the models.
  dds::Subscription<cdlab_msg_ProcessModel> models_;
  std::optional<core::ProcessModel> latest_;  // latest usable model received, any run
  std::string latest_run_;
  std::optional<core::ProcessModel> in_force_;  // the model the core is designed for
  std::string arm_;                             // the arm of the last RESET
  bool oracle_ = false;  // that arm designs for the true model, not the identified one
  // Out: the designs.
  dds::Writer<cdlab_msg_ControllerDesign> designs_;
  dds::Sample<cdlab_msg_ControllerDesign> design_;
  // In: the plant's Profiles; the last one is remembered (hot standby).
  dds::Subscription<cdlab_msg_Profile> profiles_;
  bool seen_ = false;
  bool synced_ = false;
  unsigned long long seen_k_ = 0;
  Eigen::VectorXd y_, u_applied_, u_next_;
  Eigen::VectorX<bool> limited_;
  // Out: the commands.
  dds::CommandWriter commands_;
  bool need_start_ = true;
  bool warned_ = false;
};

/// --check-scenario: builds [controllers.ID] of the file with this kind, as RESET would.
int check_scenario(const core::ControllerRegistry& registry, const std::string& kind,
                   const std::string& id, const std::string& path, const std::string& program) {
  try {
    const config::Scenario s = config::load_scenario(path);
    const config::ControllerSpec& spec = s.controller(id);
    if (spec.kind != kind) {
      std::fprintf(stderr, "%s: controllers.%s.kind is \"%s\" but this program serves \"%s\"\n",
                   program.c_str(), id.c_str(), spec.kind.c_str(), kind.c_str());
      return 2;
    }
    bool used = false;
    for (const auto& arm : s.run.arms)
      for (const auto& c : s.arm_controllers(arm))
        if (c == id) {
          (void)config::build_controller(registry, s, id, arm.constraint_set);
          used = true;
        }
    if (!used) (void)config::build_controller(registry, s, id, s.identification.constraint_set);
    std::printf("%s: controllers.%s is valid\n", s.origin.c_str(), id.c_str());
    return 0;
  } catch (const config::ScenarioError& e) {
    std::fprintf(stderr, "%s: scenario error: %s\n", program.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
    return 2;
  }
}

}  // namespace

int run_controller_node(int argc, char** argv, const core::ControllerRegistry& registry,
                        const std::string& program) {
  const auto kinds = registry.kinds();
  if (kinds.empty()) {
    std::fprintf(stderr, "%s: no controller kind registered\n", program.c_str());
    return 2;
  }
  CLI::App app{program + ": a cdlab controller as a DDS node (docs/PROTOCOL.md)"};
  dds::DdsOptions dds;
  std::string kind = kinds.size() == 1 ? kinds.front() : "";
  std::string id;
  int strength = 10;
  std::string check_path;
  std::string timeline_path;
  if (kinds.size() > 1)
    app.add_option("--controller", kind, "controller kind to serve")
        ->required()
        ->check(CLI::IsMember(kinds));
  app.add_option("--id", id, "component id: the scenario's [controllers.ID] (default: the kind)");
  app.add_option("--strength", strength, "ownership strength of the command writer")
      ->check(CLI::Range(1, 29))
      ->capture_default_str();
  app.add_option("--check-scenario", check_path,
                 "validate [controllers.ID] of this scenario file with this controller and exit");
  bool settings_schema = false, settings_doc = false;
  app.add_flag("--settings-schema", settings_schema,
               "print the JSON Schema of its [controllers.ID] table (its declared settings) and "
               "exit");
  app.add_flag("--settings-doc", settings_doc,
               "print the reference of its settings (Markdown, as docs/SCENARIO.md) and exit");
  app.add_option("--timeline", timeline_path,
                 "benchmarking aid: write the instants of each lockstep sample (CLOCK_MONOTONIC) "
                 "to this file at exit (bench_timeline, bench/README.md)");
  dds::add_dds_options(app, dds, "controller");
  if (const auto rc = dds::parse_command_line(app, argc, argv, program, &dds)) return *rc;
  if (id.empty()) id = kind;
  if (settings_schema || settings_doc) {
    const auto* entry = registry.find(kind);
    if (settings_schema) std::cout << config::controller_table_schema(*entry).dump(2) << "\n";
    if (settings_doc) std::cout << config::controller_settings_markdown(*entry);
    std::cout.flush();
    return std::cout.good() ? 0 : 1;
  }
  if (!check_path.empty()) return check_scenario(registry, kind, id, check_path, program);
  std::optional<dds::TimelineRecorder> timeline;
  if (!timeline_path.empty()) {
    try {
      timeline.emplace(timeline_path, "controller");
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
      return 2;
    }
  }
  try {
    ControllerNode node(registry, kind, id, strength, dds,
                        timeline ? &timeline->timeline() : nullptr);
    const int rc = node.run();
    if (timeline) timeline->flush();
    return rc;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
    return 1;
  }
}

}  // namespace cdlab::sdk
