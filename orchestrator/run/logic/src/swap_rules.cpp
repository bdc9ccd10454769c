#include "cdlab/run/swap_rules.hpp"

#include <algorithm>
#include <stdexcept>

#include "cdlab/core/text_format.hpp"

namespace cdlab::run {
using core::join;

SwapRules::SwapRules(const config::Scenario& s, long long swap_lead)
    : s_(s), swap_lead_(swap_lead), samples_(config::arm_samples(s)) {
  if (swap_lead <= 0)
    throw std::invalid_argument("swap lead must be at least 1 sample, got " +
                                std::to_string(swap_lead));
  for (const auto& [name, spec] : s_.controllers) instances_.push_back(name);
  for (const auto& a : s_.run.arms) arm_names_.push_back(a.name);
}

const config::ArmSpec& SwapRules::arm(const ArmProgress& a) const {
  return s_.run.arms.at(static_cast<std::size_t>(a.current));
}

long long SwapRules::candidate(unsigned long long at, int attempt, long long last_k) const {
  if (at > 0) return static_cast<long long>(at);
  return std::max(last_k, 0LL) + (swap_lead_ << attempt);
}

std::string SwapRules::not_live(const ArmProgress& a) const {
  if (a.current < 0 || a.current < a.finished || !a.running)
    return "no arm is running now (arms of " + s_.name + ": " + join(arm_names_) + ")";
  if (a.complete)
    return "arm " + arm(a).name + " is over (it ended after sample " +
           std::to_string(a.joined - 1) + ")";
  return {};
}

SwapDecision SwapRules::decide(const OperatorRequest& r, const ArmProgress& a) const {
  switch (r.verb) {
    case RequestVerb::pause:
      return decide_pause(r, a);
    case RequestVerb::resume:
      return decide_resume(a);
    case RequestVerb::swap:
      break;
  }
  return decide_swap(r, a);
}

SwapDecision SwapRules::decide_pause(const OperatorRequest& r, const ArmProgress& a) const {
  if (auto why = not_live(a); !why.empty()) return refuse(why);
  const std::string& name = arm(a).name;
  if (!r.arm.empty() && r.arm != name)
    return refuse("a pause applies to the running arm, " + name + ", not " + r.arm);
  if (a.paused)
    return refuse("arm " + name + " is paused already (before sample " + std::to_string(a.pause_k) +
                  ")");
  const unsigned long long at = r.at_sample;
  if (at >= static_cast<unsigned long long>(samples_))
    return refuse("sample " + std::to_string(at) + " is outside arm " + name + " (samples 0.." +
                  std::to_string(samples_ - 1) + ")");
  if (at > 0 && static_cast<long long>(at) <= a.last_k)
    return refuse("sample " + std::to_string(at) + " of arm " + name +
                  " has passed (the plant is at sample " + std::to_string(a.last_k) + ")");
  return {SwapDecision::Action::live, {}, name, 0};
}

SwapDecision SwapRules::decide_resume(const ArmProgress& a) const {
  if (auto why = not_live(a); !why.empty()) return refuse(why);
  const std::string& name = arm(a).name;
  if (!a.paused) return refuse("arm " + name + " is not paused");
  return {SwapDecision::Action::live, {}, name, 0};
}

SwapDecision SwapRules::decide_swap(const OperatorRequest& r, const ArmProgress& a) const {
  if (s_.controllers.count(r.controller) == 0)
    return refuse("no controller instance \"" + r.controller + "\" in scenario " + s_.name +
                  " (instances: " + join(instances_) + ")");
  const std::string arms = join(arm_names_);
  std::string where = r.arm;
  if (where.empty()) {
    if (a.current < 0 || a.current < a.finished)
      return refuse("no arm is running now; name one (arms of " + s_.name + ": " + arms + ")");
    where = arm(a).name;
  }
  const auto found = std::find_if(s_.run.arms.begin(), s_.run.arms.end(),
                                  [&](const config::ArmSpec& x) { return x.name == where; });
  if (found == s_.run.arms.end())
    return refuse("no arm \"" + where + "\" in scenario " + s_.name + " (arms: " + arms + ")");
  const int index = static_cast<int>(found - s_.run.arms.begin());
  if (!found->standby.empty())
    return refuse("arm " + where + " runs with the hot standby " + found->standby +
                  " of its controller; it takes no swaps");
  if (index < a.finished)
    return refuse("arm " + where + " is over" +
                  (a.current >= a.finished ? " (running: " + arm(a).name + ")" : std::string()));
  // Compared unsigned: at_sample comes off the wire, and a cast to signed would let a value
  // above 2^63 through as a negative sample (reported as scheduled, never executed).
  if (r.at_sample >= static_cast<unsigned long long>(samples_))
    return refuse("sample " + std::to_string(r.at_sample) + " is outside arm " + where +
                  " (samples 0.." + std::to_string(samples_ - 1) + "; the arm ends there)");
  const bool live = index == a.current && a.running;
  // The arm is over for the metrics (settled, or at its maximum) while the plant is stopped.
  if (live && a.complete)
    return refuse("arm " + where + " is over (it ended after sample " +
                  std::to_string(a.joined - 1) + ")");
  if (!live) {
    // A later arm, or this one before its plant starts: sent with the arm's scheduled swaps.
    const long long k = r.at_sample > 0 ? static_cast<long long>(r.at_sample) : swap_lead_;
    if (k >= samples_)
      return refuse("sample " + std::to_string(k) + " is outside arm " + where + " (0.." +
                    std::to_string(samples_ - 1) + ")");
    return {SwapDecision::Action::pending, {}, where, k};
  }
  return {SwapDecision::Action::live, {}, where, 0};
}

}  // namespace cdlab::run
