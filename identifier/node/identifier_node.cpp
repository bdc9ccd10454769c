// cdlab-identifier: the DDS node of the identifier (docs/PROTOCOL.md, docs/DESIGN.md §4).
//
// It maps topics onto the pure library and computes nothing of its own: the bump plan, the
// identifier settings and the given model come from the identifier's scenario glue, and the
// runner is driven sample by sample exactly as the in-process experiment drives it, so a
// lockstep run over DDS publishes the model the in-process path computes, bit for bit.
//
//   RESET          parse the scenario, forget everything. mode "given": publish the given
//                  model at once and Status DONE; mode "bump": build the bump plan (a plan
//                  that breaks the limits: FAULT naming alpha and the limit).
//   IDENTIFY K     answer every Profile k >= K of the run with the runner's command; a
//                  repeated Profile gets the cached command again (no second step).
//   DEACTIVATE K   another writer owns the commands from K: stop before K, no model.
//   runner done    identify, publish ProcessModel (version increasing per run), Status DONE,
//                  give up the command instance.
//   no Profile for 10 s while identifying: FAULT "plant stopped answering", no model.
//   STOP           stop identifying, give up the instance, drop the plan: idle (an arm's
//                  plan that never ran must not keep an attached identifier "armed" in an
//                  old run). The states are ident::IdentifierLifecycle's; a RESET is parsed and
//                  its plan built before anything changes (refused: nothing changes).

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dds/cli_options.hpp"
#include "cdlab/dds/command_writer.hpp"
#include "cdlab/dds/component.hpp"
#include "cdlab/dds/convert.hpp"
#include "cdlab/identifier/bump_test_runner.hpp"
#include "cdlab/identifier/identifier_lifecycle.hpp"
#include "cdlab/identifier/identify.hpp"
#include "cdlab/identifier/scenario_setup.hpp"

namespace {

using namespace cdlab;
using dds::Answer;
using Clock = std::chrono::steady_clock;

constexpr std::int32_t kOwnershipStrength = 30;
constexpr auto kPlantSilence = std::chrono::seconds(10);
// How long IDENTIFY waits for its new Profile reader to match the plant's writer.
constexpr auto kMatchWait = std::chrono::seconds(2);

std::string summary(const core::ProcessModel& m, const ident::IdentificationReport& rep,
                    const char* mode) {
  return std::string(mode) + " model version " + std::to_string(m.version) + ": " +
         std::to_string(m.gains.size()) + " gains, " + std::to_string(rep.unsure) + " unsure, " +
         std::to_string(rep.misidentified) + " misidentified";
}

class IdentifierNode : public dds::Component {
 public:
  IdentifierNode(const std::string& id, const dds::DdsOptions& options)
      : Component(id, options),
        commands_(participant(), id, kOwnershipStrength),
        models_(participant()) {
    count_published(commands_.writer());
    count_published(models_);
  }

 protected:
  std::string state() const override { return ident::to_string(life_.state()); }

  Answer on_reset(const cdlab_msg_Control& c) override {
    // Everything that can fail first: a RESET the identifier refuses changes nothing (it stays
    // in its run and state; the Component puts the run id back).
    config::Scenario parsed =
        config::parse_scenario(std::string(dds::text(c.scenario_toml)), "<control>");
    Eigen::VectorXd truth = config::true_gains(parsed);
    const bool given = parsed.identification.mode == "given";
    std::optional<core::ProcessModel> given_model;
    std::optional<ident::BumpPlan> plan;
    if (given)
      given_model = ident::scenario_given_model(parsed);
    else
      plan = ident::scenario_bump_plan(parsed);

    // Committed: forget everything of the previous arm.
    if (run_id() != model_run_) version_ = 0;
    model_run_ = run_id();
    runner_.reset();
    pending_abort_.reset();
    commands_.reset(run_id(), 0);
    // Profiles of the previous arm (same run id) may still arrive: after a RESET of everyone
    // the plant restarts at k = 0, so the samples count from there.
    synced_ = dds::text(c.target) == id();
    scenario_ = std::move(parsed);
    const config::Scenario& s = *scenario_;
    truth_ = std::move(truth);
    move(given ? ident::IdentifierVerb::reset_given : ident::IdentifierVerb::reset_plan);
    if (given) {
      core::ProcessModel m = std::move(*given_model);
      m.version = ++version_;
      ident::GainEstimate est;
      est.gains = m.gains;
      est.radius = m.gain_radius;
      est.confident = m.confident;
      const ident::IdentificationReport rep = ident::make_report(
          est,
          truth_.size() == m.gains.size() ? std::optional<Eigen::VectorXd>(truth_) : std::nullopt);
      publish(m);
      status(cdlab_msg_STATUS_DONE, state(), summary(m, rep, "given"));
      return Answer::ready("given model published");
    }
    runner_.emplace(std::move(*plan));
    y_.resize(s.plant.n);
    commands_.reset(run_id(), s.plant.n);
    return Answer::ready("bump plan: " + std::to_string(runner_->plan().tests) + " tests, " +
                         std::to_string(runner_->samples_to_done()) + " samples");
  }

  Answer on_identify(const cdlab_msg_Control& c) override {
    if (life_.find(ident::IdentifierVerb::identify) == nullptr) {
      if (scenario_ && scenario_->identification.mode == "given")
        return Answer::refuse("nothing to identify: identification.mode = \"given\"");
      return Answer::refuse(life_.apply(ident::IdentifierVerb::identify)->message());
    }
    listen();
    move(ident::IdentifierVerb::identify);
    commands_.activate(c.at_sample);
    last_profile_ = Clock::now();
    return Answer::ready("identifying from sample " + std::to_string(c.at_sample));
  }

  Answer on_deactivate(const cdlab_msg_Control& c) override {
    move(ident::IdentifierVerb::deactivate);
    commands_.deactivate(c.at_sample);
    if (identifying() && !commands_.owns_from(c.at_sample)) pending_abort_ = c.at_sample;
    return Answer::ready("owns no sample from " + std::to_string(c.at_sample) + " on");
  }

  Answer on_stop(const cdlab_msg_Control&) override {
    if (identifying()) abort("stopped");
    // The run is over for us: idle and ready for the next one (an arm's plan that never ran
    // is dropped, so no "armed" of an old run is left behind).
    move(ident::IdentifierVerb::stop);
    runner_.reset();
    pending_abort_.reset();
    commands_.stop();
    return Answer::ready("idle");
  }

  void on_shutdown() override { commands_.release(); }

  void on_wake() override {
    while (profiles_ && profiles_->take()) {
      if (!guarded("Profile", [&] { on_profile(profiles_->sample()); })) {
        if (identifying()) move(ident::IdentifierVerb::abort);
        commands_.stop();
      }
    }
    check_silence();
    if (!identifying()) profiles_.reset();  // deleting the reader detaches its condition
  }

 private:
  bool identifying() const { return life_.state() == ident::IdentifierState::identifying; }
  /// A move the node only makes where the table has it: a refusal here is a bug of this node.
  void move(ident::IdentifierVerb verb) {
    if (auto r = life_.apply(verb)) throw std::logic_error("identifier lifecycle: " + r->message());
  }

  /// Subscribes to Profile for an identification. The reader exists only while identifying:
  /// otherwise the plant would send every Profile of every arm to a process that drops it,
  /// one more message and one more wake-up per sample on the loop's path (bench/README.md).
  void listen() {
    if (profiles_) return;
    profiles_.emplace(participant());
    attach(profiles_->condition());
    // Profile is volatile: wait (bounded) for the plant's writer, so that the Profiles after
    // this IDENTIFY's READY reach us; a Profile missed anyway comes again as a repeat after the
    // plant's lockstep timeout.
    (void)dds::kSubscriptionMatched.wait(profiles_->reader().get(), 1, kMatchWait);
  }

  void on_profile(const cdlab_msg_Profile& p) {
    if (dds::text(p.run_id) != run_id()) return;
    if (!synced_) {
      if (p.k != 0) return;
      synced_ = true;
    }
    if (!identifying()) return;
    last_profile_ = Clock::now();
    if (commands_.answered(p.k)) {
      commands_.resend();  // repeat: same command, no second step
      return;
    }
    if (pending_abort_ && p.k >= *pending_abort_) {
      abort("another writer took over at sample " + std::to_string(*pending_abort_));
      return;
    }
    if (!commands_.owns(p.k)) return;
    set_sample(p.k);
    dds::copy_to(p.y, y_);
    const Eigen::VectorXd& u = runner_->on_sample(static_cast<std::int64_t>(p.k), p.t, y_);
    commands_.write(p.k, u);
    if (runner_->done())
      finish();
    else if (pending_abort_ && p.k + 1 >= *pending_abort_)
      abort("another writer took over at sample " + std::to_string(*pending_abort_));
  }

  /// The plan is done: the same identify() call as the in-process experiment.
  void finish() {
    move(ident::IdentifierVerb::done);
    commands_.stop();
    const config::Scenario& s = *scenario_;
    std::optional<Eigen::VectorXd> c_true;
    if (s.plant.structure != core::StructureKind::general) c_true = s.plant.parameters;
    const std::uint32_t version = version_ + 1;
    const ident::IdentificationResult r = ident::identify(
        runner_->data(), s.plant.n, ident::scenario_identifier_settings(s), c_true, version);
    if (r.status != ident::IdentifyStatus::ok) {
      fault(std::string("identification failed (") + ident::to_string(r.status) +
            "): " + r.message);
      return;
    }
    version_ = version;
    publish(r.model);
    status(cdlab_msg_STATUS_DONE, state(), summary(r.model, r.report, "bump"));
  }

  void publish(const core::ProcessModel& m) {
    dds::to_message(m, *model_msg_);
    dds::assign_string(model_msg_->run_id, run_id());
    if (truth_.size() == m.gains.size())
      dds::assign(model_msg_->true_gains, truth_);
    else
      model_msg_->true_gains._length = 0;
    models_.write(model_msg_);
  }

  void check_silence() {
    if (!identifying() || Clock::now() - last_profile_ < kPlantSilence) return;
    move(ident::IdentifierVerb::abort);
    commands_.stop();
    fault("plant stopped answering: no Profile for 10 s");
  }

  /// Ends the identification without a model (not a fault: another writer took over).
  void abort(const std::string& why) {
    move(ident::IdentifierVerb::abort);
    pending_abort_.reset();
    commands_.stop();
    info("identification stopped without a model: " + why);
  }

  std::optional<config::Scenario> scenario_;
  Eigen::VectorXd truth_;
  Eigen::VectorXd y_;

  // In: the plant's Profiles, while identifying (listen()).
  std::optional<dds::Subscription<cdlab_msg_Profile>> profiles_;
  bool synced_ = false;  // a Profile of the current arm has been seen (see on_reset)
  Clock::time_point last_profile_{};
  // Out: the bump tests' commands.
  dds::CommandWriter commands_;
  std::optional<ident::BumpTestRunner> runner_;
  // idle, armed (plan built), identifying: every verb and event goes through it.
  ident::IdentifierLifecycle life_;
  std::optional<unsigned long long> pending_abort_;
  // Out: the models.
  dds::Writer<cdlab_msg_ProcessModel> models_;
  dds::Sample<cdlab_msg_ProcessModel> model_msg_;
  std::string model_run_;
  std::uint32_t version_ = 0;  // last model version published in this run
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cdlab-identifier: bump tests on the plant, least squares, 95% intervals, model"};
  cdlab::dds::DdsOptions dds;
  std::string id = "identifier";
  cdlab::dds::add_dds_options(app, dds, "identifier");
  app.add_option("--id", id, "component id on Status and ActuatorCommand")->capture_default_str();
  if (const auto rc = cdlab::dds::parse_command_line(app, argc, argv, "cdlab-identifier", &dds))
    return *rc;
  try {
    IdentifierNode node(id, dds);
    return node.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cdlab-identifier: %s\n", e.what());
    return 1;
  }
}
