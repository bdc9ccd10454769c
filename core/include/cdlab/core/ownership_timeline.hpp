#pragma once
// Which command source steers sample k, from which sample on, until when (docs/PROTOCOL.md
// "Command guard", "Swaps"). The one copy of that rule: the plant's command guard, every
// command writer (identifier, controllers), the orchestrator's swap coordinator and its sample
// joiner each keep one of these, so they cannot disagree about who owns sample k.
//
// A source's switches are (K_1, on_1), (K_2, on_2), ... sorted by K (IDENTIFY/ACTIVATE at K:
// on from K; DEACTIVATE at K: off from K). Then
//
//     owns(s, k) = on_j  for the largest j with K_j <= k;   false when there is none
//
// so a switch takes effect at its own sample (K included) and lasts until the next switch of
// that source. The order in which the switches arrive does not matter (a swap's DEACTIVATE may
// come before the arm's ACTIVATE at 0); a second switch of a source at the same K replaces
// the first. Several sources may be on at once (a hot standby beside its owner); the order in
// which sources were first set names them (owners_at, owner).
//
// Pure and bounded: at most kMaxSources sources and kMaxSwitches switches per source (set()
// throws std::length_error past them, naming the source). A query never allocates except
// owners_at(), which builds a message.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cdlab::core {

class OwnershipTimeline {
 public:
  static constexpr std::size_t kMaxSources = 64;    ///< above a scenario's controllers
  static constexpr std::size_t kMaxSwitches = 256;  ///< per source

  /// Nobody owns anything.
  void clear() { sources_.clear(); }
  /// No source was ever switched (since construction or clear()).
  bool empty() const { return sources_.empty(); }
  std::size_t sources() const { return sources_.size(); }
  /// Switches of source `id` kept (at most kMaxSwitches).
  std::size_t switches(std::string_view id) const;

  /// Source `id` owns the samples from `at` on (`on`) or none from `at` on (`!on`); a second
  /// switch of the same source at the same sample replaces the first.
  void set(std::string_view id, unsigned long long at, bool on);
  /// Source `id` is on at sample k.
  bool owns(std::string_view id, unsigned long long k) const;
  /// Source `id` is on at k or at some later sample (active now or scheduled to be).
  bool owns_from(std::string_view id, unsigned long long k) const;
  /// The first source (in the order first set) on at k; empty when nobody is.
  std::string_view owner(unsigned long long k) const;
  /// The first source switched on exactly at sample k (a swap landing there); empty: none.
  std::string_view switched_on_at(unsigned long long k) const;
  /// The first sample after k at which any source switches (on or off); none: nullopt.
  std::optional<unsigned long long> next_switch_after(unsigned long long k) const;
  /// "'svd'" or "'svd', 'svd-standby'": the sources on at k, in the order first set; "nobody".
  std::string owners_at(unsigned long long k) const;

  friend bool operator==(const OwnershipTimeline&, const OwnershipTimeline&) = default;

 private:
  struct Switch {
    unsigned long long at;
    bool on;
    friend bool operator==(const Switch&, const Switch&) = default;
  };
  struct Source {
    std::string id;
    std::vector<Switch> switches;  // sorted by at
    bool on_at(unsigned long long k) const;
    friend bool operator==(const Source&, const Source&) = default;
  };
  const Source* find(std::string_view id) const;
  std::vector<Source> sources_;
};

}  // namespace cdlab::core
