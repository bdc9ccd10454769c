#pragma once
// The live state of one run as the dashboard shows it (docs/DESIGN.md "Dashboard").
// Pure: no DDS. The node (dashboard/server/src/dashboard_feed.cpp) turns topic samples into the
// *In views below; every one is untrusted (any participant on the partition can write), so
// the model bounds every length and text and ignores samples of other runs.
//
//   run         learned from the orchestrator's Status (its run_id) or a RESET; data of any
//               other run is ignored. A new run_id from the orchestrator starts afresh.
//   arm         a RESET to "*" starts an arm (or identification): series, map and latest
//               vectors are cleared; the constraint set's limits come with it (set_limits).
//   latest      profile y and y_clean, applied u and its bending moments, binned to at most
//               `plot_points` (bin_mean; bending: bin_extreme, so a violation shows).
//   trend       sigma(y) = sqrt(mean y_i^2) (experiment::profile_sigma's definition) of y and
//               y_clean per kept sample, 2-sigma = 2 sigma: a DecimatingSeries of the arm.
//   map         time x position: y_clean binned to `map_columns`, a DecimatingSeries of the arm.
//   events      phases, swaps, pauses, faults, infos, failovers: the newest `max_events`.
//   design      per controller instance the latest ControllerDesign facts (bounded).
//
// Serialisation is split by rate: fast_json() (the latest vectors, sample, words: every
// push) and slow_json() (trend, map, design, events, controllers: a few times a second).

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cdlab/dashboard/series.hpp"

namespace cdlab::dashboard {

struct ModelSettings {
  std::size_t max_points = 100000;   ///< longest vector accepted (longer: the sample is ignored)
  std::size_t plot_points = 512;     ///< bins of the latest profile and input
  std::size_t map_columns = 100;     ///< bins of a map row
  std::size_t map_rows = 120;        ///< rows of the map (DecimatingSeries capacity)
  std::size_t trend_points = 600;    ///< points of the sigma trend (DecimatingSeries capacity)
  std::size_t max_events = 200;      ///< newest events kept
  std::size_t max_text = 300;        ///< bytes kept of any text (names, details); cut beyond
  std::size_t max_controllers = 64;  ///< instances (designs) kept
  std::size_t max_facts = 64;        ///< facts per design
  std::size_t max_fact_values = 64;  ///< values shown per fact (the rest counted)

  /// Throws std::invalid_argument naming the field: every bound >= 1 (map_rows and
  /// trend_points >= 2), plot_points and map_columns <= max_points, all <= 10^6 (a page
  /// cannot show more), max_text >= 16.
  void validate() const;
};

/// One Profile (plant -> all).
struct ProfileIn {
  std::string_view run_id;
  std::uint64_t k = 0;
  double t = 0.0;
  std::span<const double> y, y_clean, u_applied;
  bool repeat = false;
};

/// One AppliedInput (plant -> all).
struct AppliedIn {
  std::string_view run_id;
  std::uint64_t k = 0;
  std::string_view controller_id;
  std::span<const double> u;
  std::uint32_t flags = 0;  ///< APPLIED_* bits of idl/cdlab.idl
  std::string_view reason;
};

enum class StatusKind { heartbeat, ready, fault, info, done };

/// One Status (any component).
struct StatusIn {
  std::string_view component;
  std::string_view run_id;
  StatusKind kind = StatusKind::heartbeat;
  std::uint64_t control_seq = 0;
  std::uint64_t k = 0;
  std::string_view state;
  std::string_view detail;
};

enum class Verb { reset, identify, activate, deactivate, start, pause, resume, stop, swap, other };

/// One Control (orchestrator or `cdlab swap` -> components).
struct ControlIn {
  std::string_view run_id;
  Verb verb = Verb::other;
  std::string_view target;
  std::string_view arm;
  std::string_view constraint_set;
  std::uint64_t at_sample = 0;
  std::string_view controller;
};

struct FactIn {
  std::string_view name, text, unit;
  std::span<const double> values;
};

/// One ControllerDesign (a controller instance -> all).
struct DesignIn {
  std::string_view run_id;
  std::string_view component;
  std::string_view kind;
  std::string_view arm;
  std::string_view model;
  std::uint32_t model_version = 0;
  std::span<const FactIn> facts;
};

/// The active constraint set: min-max limits and the bending limit (docs/DESIGN.md §4).
struct Limits {
  std::string name;
  double u_min = 0.0, u_max = 0.0, bend_limit = 0.0;
  bool periodic = true;
};

/// What the scenario of the run says (from RESET's scenario text, parsed by the node).
struct RunFacts {
  std::string scenario;
  std::vector<std::string> controllers;  ///< instances: what a swap may name
  std::vector<std::string> arms;
  double sample_time = 0.0;
  /// Constraint sets by name (the arm's RESET names the one in force).
  std::map<std::string, Limits> constraint_sets;
  /// Each arm's constraint set: a page that joined during an arm (and missed its RESET) learns
  /// the arm from a ControllerDesign and its limits from here.
  std::map<std::string, std::string> arm_constraint_set;
};

struct Event {
  std::uint64_t seq = 0;  ///< increasing over the model's life
  std::uint64_t k = 0;    ///< the plant sample it refers to (or the latest seen)
  std::string kind;       ///< phase, swap, pause, resume, stop, fault, info, failover, state
  std::string detail;
};

class LiveModel {
 public:
  explicit LiveModel(ModelSettings s = {});

  /// The run to follow (the orchestrator's run id); a different one starts afresh.
  void follow(std::string_view run_id);
  void set_run_facts(RunFacts facts);

  void on_profile(const ProfileIn& p);
  void on_applied(const AppliedIn& a);
  void on_status(const StatusIn& s);
  void on_control(const ControlIn& c);
  void on_design(const DesignIn& d);
  /// An event of the dashboard itself (a request it sent and its answer).
  void note(std::string_view kind, std::string_view detail);

  /// Increases with every change the fast view shows; slow_version() with the slow view's
  /// (a point kept by the trend or the map, an event, a design, the run's facts).
  std::uint64_t version() const { return version_; }
  std::uint64_t slow_version() const { return slow_version_; }
  const std::string& run_id() const { return run_id_; }
  /// The newest plant sample seen in the run (nullopt: none yet in this arm).
  std::optional<std::uint64_t> latest_sample() const { return latest_k_; }
  const std::vector<std::string>& controllers() const { return facts_.controllers; }
  const std::vector<std::string>& arms() const { return facts_.arms; }
  /// The arm running (empty: none known yet).
  const std::string& arm() const { return arm_; }
  const std::deque<Event>& events() const { return events_; }
  const ModelSettings& settings() const { return s_; }

  nlohmann::json fast_json() const;
  nlohmann::json slow_json() const;

 private:
  std::string cut(std::string_view text) const;
  bool ours(std::string_view run_id) const;
  bool fits(std::span<const double> v) const;
  void start_arm(std::string arm, std::string constraint_set);
  void add_event(std::string kind, std::string detail);
  void touch_slow() { ++slow_version_; }

  ModelSettings s_;
  std::string run_id_;
  RunFacts facts_;
  std::string arm_;
  std::optional<Limits> limits_;
  std::string orchestrator_state_, orchestrator_detail_;
  std::string plant_state_;
  std::string controller_;  ///< who the latest AppliedInput's command came from
  std::uint32_t applied_flags_ = 0;
  std::string applied_reason_;

  std::optional<std::uint64_t> latest_k_;
  double latest_t_ = 0.0;
  // The latest vectors as received (a copy per sample: binning and sigma cost only when a
  // view is serialised, a few times a second, not per sample).
  std::vector<double> y_, y_clean_, u_;

  struct SigmaPoint {
    double sigma = 0.0, sigma_clean = 0.0;
  };
  DecimatingSeries<SigmaPoint> trend_;
  DecimatingSeries<std::vector<double>> map_;

  struct Design {
    std::string kind, arm, model;
    std::uint32_t model_version = 0;
    nlohmann::json facts;
  };
  std::map<std::string, Design> designs_;

  std::deque<Event> events_;
  std::uint64_t event_seq_ = 0;
  std::uint64_t version_ = 0, slow_version_ = 0;
};

/// sqrt(mean v_i^2); 0 for an empty vector.
double rms(std::span<const double> v);
/// Bending moments u_{i-1} - 2 u_i + u_{i+1} (core::bending_moment's definition): n rows
/// when periodic, n - 2 when flat, none when n < 3.
void bending_moments(std::span<const double> u, bool periodic, std::vector<double>& out);

}  // namespace cdlab::dashboard
