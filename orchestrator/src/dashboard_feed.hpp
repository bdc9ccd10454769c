#pragma once
// The dashboard's DDS side (issue 17): one more participant on the run's domain and partition
// that reads Profile, AppliedInput, Status, Control and ControllerDesign and fills a
// dashboard::LiveModel. Read-only: it writes nothing (swap requests go through
// request_swap, remote.hpp, on a participant of their own).
//
// It must not slow the loop (issue 17: at most 5% fewer samples per second in lockstep):
//   - Profile and AppliedInput are read BEST-EFFORT, keep-last 32, instead of the recorders'
//     reliable keep-all (qos.hpp): a reliable keep-all reader that falls behind makes the
//     plant's writer block; a best-effort one never does. A sample lost to it is a gap in a
//     decimated display, nothing more (the LiveModel takes gaps).
//   - one thread takes every sample as it comes and only copies it into the model (binning,
//     sigma and JSON happen when a view is served, a few times a second).
//   - the scenario text of a RESET is parsed once per distinct text (every arm sends the same).
// Every sample is untrusted: lengths are bounded by the model; the scenario is parsed with
// FileAccess::none (it names no file that is read).

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "cdlab/config/scenario.hpp"
#include "cdlab/dashboard/live_model.hpp"
#include "cdlab/dds/cli_options.hpp"

namespace cdlab::orchestrator {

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

  mutable std::mutex mutex_;
  dashboard::LiveModel model_;
  std::string parsed_text_;  ///< the scenario text whose facts the model has
  std::unique_ptr<Readers> readers_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace cdlab::orchestrator
