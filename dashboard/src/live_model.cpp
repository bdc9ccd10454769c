#include "cdlab/dashboard/live_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "cdlab/dashboard/json_text.hpp"

namespace cdlab::dashboard {

namespace {

constexpr std::size_t kMaxBound = 1000000;

void require(bool ok, const char* field, const std::string& why) {
  if (!ok) throw std::invalid_argument(std::string("dashboard.") + field + ": " + why);
}

/// Bin b of B over n values: [floor(b n / B), floor((b + 1) n / B)).
std::pair<std::size_t, std::size_t> bin_range(std::size_t b, std::size_t bins, std::size_t n) {
  // 128-bit free: n and bins are bounded by ModelSettings (<= 10^6 each here: no overflow).
  return {b * n / bins, (b + 1) * n / bins};
}

}  // namespace

void ModelSettings::validate() const {
  const auto bound = [](std::size_t v, std::size_t lo, const char* field) {
    require(
        v >= lo && v <= kMaxBound, field,
        std::to_string(v) + " outside " + std::to_string(lo) + ".." + std::to_string(kMaxBound));
  };
  bound(max_points, 1, "max_points");
  bound(plot_points, 1, "plot_points");
  bound(map_columns, 1, "map_columns");
  bound(map_rows, 2, "map_rows");
  bound(trend_points, 2, "trend_points");
  bound(max_events, 1, "max_events");
  bound(max_text, 16, "max_text");
  bound(max_controllers, 1, "max_controllers");
  bound(max_facts, 1, "max_facts");
  bound(max_fact_values, 1, "max_fact_values");
  require(plot_points <= max_points, "plot_points", "larger than max_points");
  require(map_columns <= max_points, "map_columns", "larger than max_points");
}

namespace {

/// `out` = one value per bin of `values`, `reduce(values of the bin)` (bins >= 1); vectors of
/// at most `bins` values are kept as they are.
template <class Reduce>
void bin_each(std::span<const double> values, std::size_t bins, std::vector<double>& out,
              const char* who, Reduce reduce) {
  if (bins == 0) throw std::invalid_argument(std::string(who) + ": bins must be >= 1");
  const std::size_t n = values.size();
  if (n <= bins) {
    out.assign(values.begin(), values.end());
    return;
  }
  out.resize(bins);
  for (std::size_t b = 0; b < bins; ++b) {
    const auto [lo, hi] = bin_range(b, bins, n);
    out[b] = reduce(values.subspan(lo, hi - lo));
  }
}

}  // namespace

void bin_mean(std::span<const double> values, std::size_t bins, std::vector<double>& out) {
  bin_each(values, bins, out, "bin_mean", [](std::span<const double> bin) {
    double sum = 0.0;
    for (const double v : bin) sum += v;
    return sum / static_cast<double>(bin.size());
  });
}

void bin_extreme(std::span<const double> values, std::size_t bins, std::vector<double>& out) {
  bin_each(values, bins, out, "bin_extreme", [](std::span<const double> bin) {
    double worst = bin[0];
    for (std::size_t i = 1; i < bin.size() && !std::isnan(worst); ++i)
      // A NaN is the worst value there is: it must show.
      if (std::isnan(bin[i]) || std::abs(bin[i]) > std::abs(worst)) worst = bin[i];
    return worst;
  });
}

double rms(std::span<const double> v) {
  if (v.empty()) return 0.0;
  double sq = 0.0;
  for (double x : v) sq += x * x;
  return std::sqrt(sq / static_cast<double>(v.size()));
}

void bending_moments(std::span<const double> u, bool periodic, std::vector<double>& out) {
  const std::size_t n = u.size();
  out.clear();
  if (n < 3) return;
  if (periodic) {
    out.resize(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = u[(i + n - 1) % n] - 2.0 * u[i] + u[(i + 1) % n];
  } else {
    out.resize(n - 2);
    for (std::size_t i = 1; i + 1 < n; ++i) out[i - 1] = u[i - 1] - 2.0 * u[i] + u[i + 1];
  }
}

LiveModel::LiveModel(ModelSettings s)
    : s_((s.validate(), s)), trend_(s.trend_points), map_(s.map_rows) {}

std::string LiveModel::cut(std::string_view text) const {
  if (text.size() <= s_.max_text) return std::string(text);
  // Cut at a UTF-8 character boundary (never inside a multi-byte sequence).
  std::size_t end = s_.max_text;
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  return std::string(text.substr(0, end)) + "...";
}

bool LiveModel::ours(std::string_view run_id) const {
  return !run_id_.empty() && run_id == run_id_;
}

bool LiveModel::fits(std::span<const double> v) const {
  return !v.empty() && v.size() <= s_.max_points;
}

void LiveModel::follow(std::string_view run_id) {
  // A run id longer than any text kept could never match again: not followed.
  if (run_id.empty() || run_id.size() > s_.max_text || run_id == run_id_) return;
  run_id_ = std::string(run_id);
  // The run's facts stay until its RESET brings the scenario (a --scenario given at start is
  // the run's, and the RESET carries the same text).
  designs_.clear();
  plant_state_.clear();
  start_arm({}, {});
  limits_.reset();
  add_event("run", "following run " + run_id_);
}

void LiveModel::set_run_facts(RunFacts facts) {
  facts_ = std::move(facts);
  facts_.scenario = cut(facts_.scenario);
  if (facts_.controllers.size() > s_.max_controllers) facts_.controllers.resize(s_.max_controllers);
  for (auto& c : facts_.controllers) c = cut(c);
  if (facts_.arms.size() > s_.max_controllers) facts_.arms.resize(s_.max_controllers);
  for (auto& a : facts_.arms) a = cut(a);
  touch_slow();
  ++version_;
}

void LiveModel::start_arm(std::string arm, std::string constraint_set) {
  arm_ = std::move(arm);
  latest_k_.reset();
  latest_t_ = 0.0;
  y_.clear();
  y_clean_.clear();
  u_.clear();
  controller_.clear();
  applied_flags_ = 0;
  applied_reason_.clear();
  trend_.clear();
  map_.clear();
  const auto it = facts_.constraint_sets.find(constraint_set);
  if (it != facts_.constraint_sets.end())
    limits_ = it->second;
  else
    limits_.reset();
  ++version_;
  touch_slow();
}

void LiveModel::add_event(std::string kind, std::string detail) {
  events_.push_back({++event_seq_, latest_k_.value_or(0), std::move(kind), cut(detail)});
  while (events_.size() > s_.max_events) events_.pop_front();
  touch_slow();
}

void LiveModel::note(std::string_view kind, std::string_view detail) {
  add_event(cut(kind), std::string(detail));
}

void LiveModel::on_profile(const ProfileIn& p) {
  if (!ours(p.run_id) || !fits(p.y) || p.y_clean.size() != p.y.size()) return;
  // Older samples (a hostile or stale writer) and repeats change nothing shown.
  if (latest_k_ && p.k <= *latest_k_) return;
  latest_k_ = p.k;
  latest_t_ = p.t;
  y_.assign(p.y.begin(), p.y.end());
  y_clean_.assign(p.y_clean.begin(), p.y_clean.end());
  // Only the samples the series keep cost more than a copy (most do not, late in an arm).
  if (trend_.wants(p.k) && trend_.push(p.k, {rms(p.y), rms(p.y_clean)})) touch_slow();
  if (map_.wants(p.k)) {
    std::vector<double> row;
    bin_mean(p.y, s_.map_columns, row);
    if (map_.push(p.k, std::move(row))) touch_slow();
  }
  ++version_;
}

void LiveModel::on_applied(const AppliedIn& a) {
  if (!ours(a.run_id) || !fits(a.u)) return;
  if (latest_k_ && a.k > *latest_k_ + 1) return;  // not a sample of this arm's plant yet
  if (a.controller_id != controller_) {
    if (!controller_.empty())
      add_event("handover", "sample " + std::to_string(a.k) + ": commands from '" +
                                cut(a.controller_id) + "' (until now '" + controller_ + "')");
    controller_ = cut(a.controller_id);
  }
  u_.assign(a.u.begin(), a.u.end());
  applied_flags_ = a.flags;
  applied_reason_ = cut(a.reason);
  ++version_;
}

void LiveModel::on_status(const StatusIn& s) {
  if (s.component == "orchestrator") {
    // The orchestrator's Status names the run; a new run that starts replaces the old one.
    if (s.run_id != run_id_ && (s.state == "starting" || s.state == "running")) follow(s.run_id);
    if (!ours(s.run_id)) return;
    if (s.kind == StatusKind::ready && s.control_seq > 0) {
      add_event("answer", "orchestrator: " + cut(s.detail));  // to a swap, pause or resume
    } else if (s.kind == StatusKind::fault) {
      add_event(s.control_seq > 0 ? "refused" : "fault", "orchestrator: " + cut(s.detail));
    }
    // Its heartbeats carry the state word and why; an answer's detail is the answer's.
    if (s.kind == StatusKind::heartbeat &&
        (s.state != orchestrator_state_ || s.detail != orchestrator_detail_)) {
      orchestrator_state_ = cut(s.state);
      orchestrator_detail_ = cut(s.detail);
      const bool failover = orchestrator_detail_.rfind("failover: ", 0) == 0;
      add_event(
          failover ? "failover" : "state",
          orchestrator_state_ + (orchestrator_detail_.empty() ? "" : ": ") + orchestrator_detail_);
      ++version_;
    }
    return;
  }
  if (!ours(s.run_id)) return;
  const std::string who = cut(s.component);
  if (who == "plant" && s.state != plant_state_) {
    plant_state_ = cut(s.state);
    ++version_;
  }
  switch (s.kind) {
    case StatusKind::fault:
      add_event("fault", who + ": " + cut(s.detail));
      break;
    case StatusKind::info:
      add_event("info", who + ": " + cut(s.detail));
      break;
    case StatusKind::done:
      add_event("done", who + ": " + cut(s.detail));
      break;
    case StatusKind::heartbeat:
    case StatusKind::ready:
      break;
  }
}

void LiveModel::on_control(const ControlIn& c) {
  if (run_id_.empty()) follow(c.run_id);
  if (!ours(c.run_id)) return;
  const std::string target = cut(c.target);
  const std::string at = std::to_string(c.at_sample);
  switch (c.verb) {
    case Verb::reset:
      if (target != "*") return;
      start_arm(cut(c.arm), cut(c.constraint_set));
      add_event("phase", "arm " + arm_ +
                             (c.constraint_set.empty() ? "" : " (" + cut(c.constraint_set) + ")"));
      return;
    case Verb::activate:
      add_event(c.at_sample > 0 ? "swap" : "activate", target + " from sample " + at);
      return;
    case Verb::deactivate:
      add_event("deactivate", target + " from sample " + at);
      return;
    case Verb::identify:
      add_event("phase", "identification from sample " + at);
      return;
    case Verb::start:
      add_event("start", target);
      return;
    case Verb::pause:
      add_event("pause", target + " before sample " + at);
      return;
    case Verb::resume:
      add_event("resume", target);
      return;
    case Verb::stop:
      add_event("stop", target + (c.at_sample > 0 ? " at sample " + at : ""));
      return;
    case Verb::swap:
      add_event("request", "swap to " + cut(c.controller) +
                               (c.at_sample > 0 ? " at sample " + at : "") +
                               (c.arm.empty() ? "" : " of arm " + cut(c.arm)));
      return;
    case Verb::other:
      return;
  }
}

void LiveModel::on_design(const DesignIn& d) {
  if (!ours(d.run_id) || d.component.empty()) return;
  // Joined during an arm: its RESET was missed, but every design names the RESET it follows.
  if (arm_.empty() && !d.arm.empty() && d.arm != "identification") {
    const std::string arm = cut(d.arm);
    const auto cs = facts_.arm_constraint_set.find(arm);
    arm_ = arm;
    if (cs != facts_.arm_constraint_set.end()) {
      const auto it = facts_.constraint_sets.find(cs->second);
      if (it != facts_.constraint_sets.end()) limits_ = it->second;
    }
    ++version_;
  }
  const std::string id = cut(d.component);
  if (designs_.find(id) == designs_.end() && designs_.size() >= s_.max_controllers) return;
  Design& out = designs_[id];
  out.kind = cut(d.kind);
  out.arm = cut(d.arm);
  out.model = cut(d.model);
  out.model_version = d.model_version;
  out.facts = nlohmann::json::array();
  const std::size_t facts = std::min(d.facts.size(), s_.max_facts);
  for (std::size_t i = 0; i < facts; ++i) {
    const FactIn& f = d.facts[i];
    const std::size_t shown = std::min(f.values.size(), s_.max_fact_values);
    out.facts.push_back({{"name", cut(f.name)},
                         {"values", rounded(f.values.first(shown))},
                         {"values_total", f.values.size()},
                         {"text", cut(f.text)},
                         {"unit", cut(f.unit)}});
  }
  touch_slow();
}

nlohmann::json LiveModel::fast_json() const {
  std::vector<double> bins;
  nlohmann::json j;
  j["type"] = "fast";
  j["version"] = version_;
  j["run_id"] = run_id_;
  j["scenario"] = facts_.scenario;
  j["arm"] = arm_;
  j["k"] = latest_k_ ? nlohmann::json(*latest_k_) : nlohmann::json(nullptr);
  j["t"] = rounded_value(latest_t_);
  j["controller"] = controller_;
  j["orchestrator"] = {{"state", orchestrator_state_}, {"detail", orchestrator_detail_}};
  j["plant_state"] = plant_state_;
  j["paused"] = plant_state_ == "paused";
  j["applied"] = {{"flags", applied_flags_}, {"reason", applied_reason_}};

  nlohmann::json profile;
  profile["n"] = y_.size();
  bin_mean(y_, s_.plot_points, bins);
  profile["y"] = rounded(bins);
  bin_mean(y_clean_, s_.plot_points, bins);
  profile["y_clean"] = rounded(bins);
  const double sigma = rms(y_), sigma_clean = rms(y_clean_);
  profile["sigma"] = rounded_value(sigma);
  profile["two_sigma"] = rounded_value(2.0 * sigma);
  profile["sigma_clean"] = rounded_value(sigma_clean);
  profile["two_sigma_clean"] = rounded_value(2.0 * sigma_clean);
  j["profile"] = std::move(profile);

  nlohmann::json act;
  act["n"] = u_.size();
  bin_mean(u_, s_.plot_points, bins);
  act["u"] = rounded(bins);
  std::vector<double> moments;
  bending_moments(u_, limits_ ? limits_->periodic : true, moments);
  bin_extreme(moments, s_.plot_points, bins);
  act["bending"] = rounded(bins);
  if (limits_)
    act["limits"] = {{"name", limits_->name},
                     {"u_min", limits_->u_min},
                     {"u_max", limits_->u_max},
                     {"bend_limit", limits_->bend_limit},
                     {"periodic", limits_->periodic}};
  else
    act["limits"] = nullptr;
  j["actuators"] = std::move(act);
  return j;
}

nlohmann::json LiveModel::slow_json() const {
  nlohmann::json j;
  j["type"] = "slow";
  j["version"] = slow_version_;
  j["run_id"] = run_id_;
  j["scenario"] = facts_.scenario;
  j["arm"] = arm_;
  j["controllers"] = facts_.controllers;
  j["arms"] = facts_.arms;
  j["sample_time"] = facts_.sample_time;

  nlohmann::json trend;
  trend["stride"] = trend_.stride();
  trend["k"] = trend_.samples();
  std::vector<double> s, s2, sc;
  for (const SigmaPoint& p : trend_.values()) {
    s.push_back(p.sigma);
    s2.push_back(2.0 * p.sigma);
    sc.push_back(p.sigma_clean);
  }
  trend["sigma"] = rounded(s);
  trend["two_sigma"] = rounded(s2);
  trend["sigma_clean"] = rounded(sc);
  j["trend"] = std::move(trend);

  nlohmann::json map;
  map["stride"] = map_.stride();
  map["k"] = map_.samples();
  map["n"] = y_.size();
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : map_.values()) rows.push_back(rounded(r));
  map["rows"] = std::move(rows);
  j["map"] = std::move(map);

  nlohmann::json designs = nlohmann::json::object();
  for (const auto& [id, d] : designs_)
    designs[id] = {{"kind", d.kind},
                   {"arm", d.arm},
                   {"model", d.model},
                   {"model_version", d.model_version},
                   {"facts", d.facts}};
  j["designs"] = std::move(designs);

  nlohmann::json events = nlohmann::json::array();
  for (const Event& e : events_)
    events.push_back({{"seq", e.seq}, {"k", e.k}, {"kind", e.kind}, {"detail", e.detail}});
  j["events"] = std::move(events);
  return j;
}

}  // namespace cdlab::dashboard
