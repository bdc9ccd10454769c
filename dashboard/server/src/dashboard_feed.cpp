#include "dashboard_feed.hpp"

#include <chrono>
#include <vector>

#include "cdlab/dds/component.hpp"
#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/waitset.hpp"

namespace cdlab::dashboard {

namespace {

/// Display frames a reader keeps between two rounds of the feed: 2 ms at 20 per second is one;
/// the rest is headroom for a relay of another implementation that sends more.
constexpr std::int32_t kDisplayDepth = 32;

std::span<const double> span_of(const dds_sequence_double& s) {
  return {s._buffer, s._buffer != nullptr ? s._length : 0u};
}

dashboard::StatusKind status_kind(cdlab_msg_StatusKind k) {
  switch (k) {
    case cdlab_msg_STATUS_READY:
      return dashboard::StatusKind::ready;
    case cdlab_msg_STATUS_FAULT:
      return dashboard::StatusKind::fault;
    case cdlab_msg_STATUS_INFO:
      return dashboard::StatusKind::info;
    case cdlab_msg_STATUS_DONE:
      return dashboard::StatusKind::done;
    default:
      return dashboard::StatusKind::heartbeat;
  }
}

dashboard::Verb verb(cdlab_msg_ControlCommand c) {
  switch (c) {
    case cdlab_msg_CONTROL_RESET:
      return dashboard::Verb::reset;
    case cdlab_msg_CONTROL_IDENTIFY:
      return dashboard::Verb::identify;
    case cdlab_msg_CONTROL_ACTIVATE:
      return dashboard::Verb::activate;
    case cdlab_msg_CONTROL_DEACTIVATE:
      return dashboard::Verb::deactivate;
    case cdlab_msg_CONTROL_START:
      return dashboard::Verb::start;
    case cdlab_msg_CONTROL_PAUSE:
      return dashboard::Verb::pause;
    case cdlab_msg_CONTROL_RESUME:
      return dashboard::Verb::resume;
    case cdlab_msg_CONTROL_STOP:
      return dashboard::Verb::stop;
    case cdlab_msg_CONTROL_SWAP:
      return dashboard::Verb::swap;
    default:
      return dashboard::Verb::other;
  }
}

}  // namespace

dashboard::RunFacts run_facts(const config::Scenario& s) {
  dashboard::RunFacts f;
  f.scenario = s.name;
  for (const auto& [name, spec] : s.controllers) f.controllers.push_back(name);
  for (const auto& a : s.run.arms) {
    f.arms.push_back(a.name);
    f.arm_constraint_set[a.name] = a.constraint_set;
  }
  f.sample_time = s.plant.sample_time;
  for (const auto& [name, cs] : s.constraint_sets)
    f.constraint_sets[name] = {name, cs.u_min, cs.u_max, cs.bend_limit, cs.periodic};
  return f;
}

struct DashboardFeed::Readers {
  explicit Readers(const dds::DdsOptions& o)
      : participant(o.domain, o.partition, o.network),
        profiles(participant, dds::kDisplayProfileTopic,
                 dds::display_data_reader_qos(kDisplayDepth)),
        applied(participant, dds::kDisplayAppliedTopic,
                dds::display_data_reader_qos(kDisplayDepth)),
        resets(participant, dds::kDisplayResetTopic, dds::display_reset_qos()),
        statuses(participant),
        controls(participant),
        designs(participant),
        waitset(participant) {
    waitset.attach_each(1, {profiles.condition(), applied.condition(), resets.condition(),
                            statuses.condition(), controls.condition(), designs.condition()});
  }
  dds::Participant participant;
  // The display topics (dds/topics.hpp), each on its own topic handle with its QoS.
  dds::Subscription<cdlab_msg_Profile> profiles;
  dds::Subscription<cdlab_msg_AppliedInput> applied;
  dds::Subscription<cdlab_msg_Control> resets;
  dds::Subscription<cdlab_msg_Status> statuses;
  dds::Subscription<cdlab_msg_Control> controls;
  dds::Subscription<cdlab_msg_ControllerDesign> designs;
  dds::WaitSet waitset;
  std::vector<dashboard::FactIn> facts;  // reused per design
};

DashboardFeed::DashboardFeed(const dds::DdsOptions& dds, dashboard::ModelSettings settings,
                             std::optional<config::Scenario> scenario)
    : model_(settings), readers_(std::make_unique<Readers>(dds)) {
  if (scenario) {
    model_.set_run_facts(run_facts(*scenario));
    parsed_text_ = scenario->source;
  }
  thread_ = std::thread([this] { loop(); });
}

DashboardFeed::~DashboardFeed() {
  stop_ = true;
  readers_->waitset.wake();
  if (thread_.joinable()) thread_.join();
}

void DashboardFeed::note(const std::string& kind, const std::string& detail) {
  std::lock_guard lock(mutex_);
  model_.note(kind, detail);
}

void DashboardFeed::on_control(const cdlab_msg_Control& c) {
  using dds::text;
  if (c.command == cdlab_msg_CONTROL_RESET) {
    // The same RESET comes twice (relayed and on Control): once is enough.
    if (text(c.run_id) == last_reset_run_ && c.seq == last_reset_seq_) return;
    last_reset_run_ = std::string(text(c.run_id).substr(0, 256));
    last_reset_seq_ = c.seq;
    const std::string_view toml = text(c.scenario_toml);
    if (!toml.empty() && toml.size() <= config::limits::kMaxTextBytes && toml != parsed_text_) {
      parsed_text_ = std::string(toml);
      // Parsed without the lock: the page keeps being served meanwhile.
      try {
        auto facts = run_facts(config::parse_scenario(parsed_text_, "<control>"));
        std::lock_guard lock(mutex_);
        model_.set_run_facts(std::move(facts));
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex_);
        model_.note("fault", std::string("the scenario of the RESET is not usable: ") + e.what());
      }
    }
  }
  std::lock_guard lock(mutex_);
  model_.on_control({text(c.run_id), verb(c.command), text(c.target), text(c.arm),
                     text(c.constraint_set), c.at_sample, text(c.controller)});
}

void DashboardFeed::loop() {
  using dds::text;
  Readers& r = *readers_;
  while (!stop_) {
    // A short pause after a wake gathers a few samples per round (fewer wake-ups of this
    // thread, on a machine whose cores the loop needs); keep-last 32 holds 2 ms of any rate
    // up to 16000 samples per second.
    if (r.waitset.wait(std::chrono::milliseconds(100)) > 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    // RESETs first (the relayed ones, which a display joining mid-run gets at once, and those
    // on Control itself): a RESET's scenario facts and arm come before that arm's samples.
    while (r.resets.take()) on_control(r.resets.sample());
    while (r.controls.take()) on_control(r.controls.sample());
    while (r.statuses.take()) {
      const cdlab_msg_Status& s = r.statuses.sample();
      std::lock_guard lock(mutex_);
      model_.on_status({text(s.component_id), text(s.run_id), status_kind(s.kind), s.control_seq,
                        s.k, text(s.state), text(s.detail)});
    }
    while (r.designs.take()) {
      const cdlab_msg_ControllerDesign& d = r.designs.sample();
      r.facts.clear();
      // Bounded before anything is copied: the model keeps at most max_facts.
      const std::uint32_t n = d.facts._buffer != nullptr ? d.facts._length : 0;
      for (std::uint32_t i = 0; i < n && r.facts.size() < model_.settings().max_facts; ++i) {
        const cdlab_msg_DesignFact& f = d.facts._buffer[i];
        r.facts.push_back({text(f.name), text(f.text), text(f.unit), span_of(f.values)});
      }
      std::lock_guard lock(mutex_);
      model_.on_design({text(d.run_id), text(d.component_id), text(d.kind), text(d.arm),
                        text(d.model), d.model_version, r.facts});
    }
    while (r.profiles.take()) {
      const cdlab_msg_Profile& p = r.profiles.sample();
      std::lock_guard lock(mutex_);
      model_.on_profile({text(p.run_id), p.k, p.t, span_of(p.y), span_of(p.y_clean),
                         span_of(p.u_applied), p.repeat});
    }
    while (r.applied.take()) {
      const cdlab_msg_AppliedInput& a = r.applied.sample();
      std::lock_guard lock(mutex_);
      model_.on_applied(
          {text(a.run_id), a.k, text(a.controller_id), span_of(a.u), a.flags, text(a.reason)});
    }
  }
}

}  // namespace cdlab::dashboard
