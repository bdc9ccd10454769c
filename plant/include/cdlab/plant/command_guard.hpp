#pragma once
// The plant's command guard (docs/PROTOCOL.md "Command guard"): which command source the plant
// takes at each sample, as the orchestrator set it up. The plant reads every Control of its run
// (also those addressed to others) and feeds the guard the switches (IDENTIFY, ACTIVATE,
// DEACTIVATE); an accepted RESET of the plant starts a new, empty timeline. A command of a
// source that is not on at the sample is refused and counted per controller_id. Until the
// first switch after a RESET nobody has said who steers, and every source is taken (a plant
// driven by hand, without an orchestrator).
//
// controller_id is what the writer says it is: without --security (docs/SECURITY.md) this is
// a guard against mistakes (a stray controller, a test program on the wrong partition), not
// against an attacker, who writes the activated id or outweighs the owner's strength.
//
// Pure: no DDS; the node converts Control and ActuatorCommand samples into these calls.
// Bounded: the timeline's bounds (core::OwnershipTimeline), kMaxTallies ids counted by name (the
// rest together), ids cut at kMaxIdLength characters, run ids at kMaxRunIdLength.

#include <string>
#include <string_view>
#include <vector>

#include "cdlab/core/ownership_timeline.hpp"

namespace cdlab::plant {

/// The Control verbs the guard reads.
enum class GuardSwitch { identify, activate, deactivate };

/// What a lockstep plant waiting for sample k does with a command for sample kc
/// (docs/PROTOCOL.md "Lockstep" 3-4, "Command guard").
enum class LockstepVerdict {
  apply,          ///< kc = k from a source on at k: checked, limited, applied
  hold_refused,   ///< kc = k from a source not on at k: the held input is applied, counted
  duplicate,      ///< kc = k - 1 re-sent for a repeated Profile the first copy answered: dropped
  count_refused,  ///< another sample, from a source on at neither k nor kc: counted only
  stale,          ///< kc < k from a source of the run: FAULT, the plant keeps waiting for k
  future,         ///< kc > k from a source of the run: FAULT, the plant keeps waiting for k
};
const char* to_string(LockstepVerdict verdict);

class CommandGuard {
 public:
  static constexpr std::size_t kMaxTallies = 8;        ///< refused ids counted by name
  static constexpr std::size_t kMaxIdLength = 64;      ///< longer ids are cut in reports
  static constexpr std::size_t kMaxRunIdLength = 256;  ///< longer run ids are refused
  struct Tally {
    std::string id;
    unsigned long long count = 0;
    unsigned long long first_k = 0, last_k = 0;
  };

  /// The plant accepted RESET `seq` of run `run`: a new, empty timeline; nobody activated.
  /// Throws std::length_error for a run id longer than kMaxRunIdLength.
  void begin(std::string_view run, unsigned long long seq);
  /// A Control `verb` of `run` with `seq`, addressed to `target`, at sample `at`, as seen on
  /// the wire. Taken when it is of the run begin() named and newer than every Control taken
  /// since (a repeat or an older one changes nothing); a target that is no command source
  /// (empty, "*" or the plant's own id `self`) is skipped. True when the timeline changed.
  bool observe(GuardSwitch verb, std::string_view run, unsigned long long seq,
               std::string_view target, std::string_view self, unsigned long long at);

  /// A new arm: nothing counted.
  void clear_tallies();
  /// Somebody said who steers since the last begin().
  bool armed() const { return armed_; }
  const core::OwnershipTimeline& timeline() const { return timeline_; }
  const std::string& run() const { return run_; }
  /// Commands of `id` may steer sample k.
  bool allows(std::string_view id, unsigned long long k) const;
  /// "'svd'" or "'svd', 'svd-standby'" (or "nobody"): the sources on at k (for messages).
  std::string allowed_at(unsigned long long k) const { return timeline_.owners_at(k); }
  /// The verdict on a command of `id` for sample `kc` while the plant waits for k;
  /// `repeated` is the last sample whose Profile was re-published (repeat = true; -1: none).
  LockstepVerdict judge_lockstep(std::string_view id, unsigned long long kc, unsigned long long k,
                                 long long repeated) const;
  /// Counts one refused command of `id` at sample k; true for the first one of that id.
  bool refuse(std::string_view id, unsigned long long k);
  const std::vector<Tally>& tallies() const { return tallies_; }
  /// Refusals of ids past kMaxTallies (counted together).
  unsigned long long others() const { return others_; }
  unsigned long long total() const;

  /// `id` cut to kMaxIdLength characters (as reports name it).
  static std::string_view cut(std::string_view id);

 private:
  core::OwnershipTimeline timeline_;
  std::string run_;
  unsigned long long seq_ = 0;
  std::vector<Tally> tallies_;
  unsigned long long others_ = 0;
  bool armed_ = false;
};

}  // namespace cdlab::plant
