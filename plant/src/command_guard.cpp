#include "cdlab/plant/command_guard.hpp"

#include <algorithm>
#include <stdexcept>

namespace cdlab::plant {

std::string_view CommandGuard::cut(std::string_view id) {
  return id.substr(0, std::min(id.size(), kMaxIdLength));
}

void CommandGuard::begin(std::string_view run, unsigned long long seq) {
  if (run.size() > kMaxRunIdLength)
    throw std::length_error("run id of " + std::to_string(run.size()) + " characters (at most " +
                            std::to_string(kMaxRunIdLength) + ")");
  timeline_.clear();
  run_.assign(run);
  seq_ = seq;
  armed_ = false;
}

bool CommandGuard::observe(GuardSwitch verb, std::string_view run, unsigned long long seq,
                           std::string_view target, std::string_view self, unsigned long long at) {
  // Another run's Control, or one from before the RESET that began this timeline.
  if (run.empty() || run != run_ || seq <= seq_) return false;
  seq_ = seq;
  if (target.empty() || target == "*" || target == self) return false;  // not a command source
  timeline_.set(target, at, verb != GuardSwitch::deactivate);
  armed_ = true;
  return true;
}

void CommandGuard::clear_tallies() {
  tallies_.clear();
  others_ = 0;
}

bool CommandGuard::allows(std::string_view id, unsigned long long k) const {
  return !armed_ || timeline_.owns(id, k);
}

const char* to_string(LockstepVerdict verdict) {
  switch (verdict) {
    case LockstepVerdict::apply:
      return "apply";
    case LockstepVerdict::hold_refused:
      return "hold (refused source)";
    case LockstepVerdict::duplicate:
      return "duplicate";
    case LockstepVerdict::count_refused:
      return "count (refused source)";
    case LockstepVerdict::stale:
      return "stale";
    case LockstepVerdict::future:
      return "future";
  }
  return "?";
}

LockstepVerdict CommandGuard::judge_lockstep(std::string_view id, unsigned long long kc,
                                             unsigned long long k, long long repeated) const {
  // Held as for no command when the source is not on: a source nobody activated never
  // steers, and the loop goes on (the owner may be hidden from us by the stranger's
  // ownership strength).
  if (kc == k) return allows(id, k) ? LockstepVerdict::apply : LockstepVerdict::hold_refused;
  // A controller that answered k re-sends it when Profile k is repeated; if the first copy
  // already moved the plant on, the second is a harmless duplicate, not a fault.
  if (kc + 1 == k && repeated == static_cast<long long>(kc)) return LockstepVerdict::duplicate;
  // A stranger's command for another sample is counted, not a fault per sample.
  if (!allows(id, k) && !allows(id, kc)) return LockstepVerdict::count_refused;
  return kc < k ? LockstepVerdict::stale : LockstepVerdict::future;
}

bool CommandGuard::refuse(std::string_view id, unsigned long long k) {
  id = cut(id);
  for (auto& t : tallies_)
    if (t.id == id) {
      ++t.count;
      t.last_k = k;
      return false;
    }
  if (tallies_.size() >= kMaxTallies) {
    ++others_;
    return others_ == 1;
  }
  tallies_.push_back(Tally{std::string(id), 1, k, k});
  return true;
}

unsigned long long CommandGuard::total() const {
  unsigned long long n = others_;
  for (const auto& t : tallies_) n += t.count;
  return n;
}

}  // namespace cdlab::plant
