#pragma once
// Which command source steers sample k: per source, the samples from which it is on or off
// (docs/PROTOCOL.md "Command guard": IDENTIFY/ACTIVATE at K switch a source on from K,
// DEACTIVATE at K off from K). A small value class: the plant's command guard keeps one per
// arm, and whoever else needs "who owns sample k" (the command writer, the swap coordinator,
// the sample joiner) can keep the same.
//
// Bounded: at most kMaxSources sources and kMaxSwitches switches per source (set() throws
// std::length_error past them, naming the bound). A query never allocates.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace cdlab::plant {

class OwnershipTimeline {
 public:
  static constexpr std::size_t kMaxSources = 16;
  static constexpr std::size_t kMaxSwitches = 256;  ///< per source

  /// Nobody owns anything.
  void clear() { sources_.clear(); }
  /// No source was ever switched (since construction or clear()).
  bool empty() const { return sources_.empty(); }
  std::size_t sources() const { return sources_.size(); }

  /// Source `id` owns the samples from `at` on (`on`) or none from `at` on (`!on`); a second
  /// switch of the same source at the same sample replaces the first.
  void set(std::string_view id, unsigned long long at, bool on);
  /// Source `id` is on at sample k.
  bool owns(std::string_view id, unsigned long long k) const;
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
  std::vector<Source> sources_;
};

}  // namespace cdlab::plant
