#pragma once
// The dashboard's DDS side: one more participant on the run's domain and partition
// that reads the display topics (the orchestrator's decimated Profile and AppliedInput, about
// 20 per second, and its latest RESET: dds/topics.hpp), Status, Control and ControllerDesign,
// and fills a dashboard::LiveModel. Read-only: it writes nothing (requests go through
// request_swap / request_pause, cdlab/remote/remote.hpp, on a participant of their own).
//
// It must not slow the loop (the dashboard's budget: at most 5% fewer samples per second in
// lockstep):
//   - it matches none of the plant's data writers: reading the plant's Profile and
//     AppliedInput itself, even best-effort, made the plant send every sample to one more
//     participant, in the loop's thread (5-20% fewer samples per second, bench/dashboard).
//     The orchestrator, which takes every sample anyway, relays a copy 20 times a second
//     (orchestrator/run/src/display_relay.hpp); the sigma trend and the map are therefore of the
//     relayed samples, which is what a display of 10 pushes a second can show.
//   - the display data are best-effort on both sides: a dashboard that falls behind loses a
//     frame and never holds the orchestrator back.
//   - one thread takes every sample as it comes and only copies it into the model (binning,
//     sigma and JSON happen when a view is served, a few times a second).
//   - the scenario text of a RESET is parsed once per distinct text (every arm sends the same);
//     the relayed RESET is transient-local, so a dashboard that joins mid-arm has the
//     scenario, the arm and its limits at once.
// Every sample is untrusted: lengths are bounded by the model; the scenario is parsed with
// FileAccess::none (it names no file that is read).

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "cdlab.h"
#include "cdlab/config/scenario.hpp"
#include "cdlab/dashboard/live_model.hpp"
#include "cdlab/dds/cli_options.hpp"

namespace cdlab::dashboard {

/// What the model knows of a scenario: instances, arms, constraint sets, Ts.
dashboard::RunFacts run_facts(const config::Scenario& s);

class DashboardFeed {
 public:
  /// Joins the domain and partition of `dds` and starts reading. `scenario`, when given (the
  /// user's --scenario), fills the run's facts until a RESET brings its own.
  DashboardFeed(const dds::DdsOptions& dds, dashboard::ModelSettings settings,
                std::optional<config::Scenario> scenario = std::nullopt);
  ~DashboardFeed();
  DashboardFeed(const DashboardFeed&) = delete;
  DashboardFeed& operator=(const DashboardFeed&) = delete;

  /// Calls f(const LiveModel&) under the model's lock; keep f short (the reader waits).
  template <class F>
  auto read(F&& f) const {
    std::lock_guard lock(mutex_);
    return f(static_cast<const dashboard::LiveModel&>(model_));
  }
  /// An event of the dashboard itself (a request and its answer).
  void note(const std::string& kind, const std::string& detail);

 private:
  struct Readers;
  void loop();
  void on_control(const cdlab_msg_Control& c);

  mutable std::mutex mutex_;
  dashboard::LiveModel model_;
  std::string parsed_text_;     ///< the scenario text whose facts the model has
  std::string last_reset_run_;  ///< the RESET handled last: (run id, seq)
  unsigned long long last_reset_seq_ = 0;
  std::unique_ptr<Readers> readers_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace cdlab::dashboard
