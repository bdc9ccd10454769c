#pragma once
// RAII wait set with a guard condition, so a blocked node can be woken (signal, shutdown).

#include <dds/dds.h>

#include <chrono>
#include <initializer_list>

#include "cdlab/dds/entity.hpp"
#include "cdlab/dds/participant.hpp"

namespace cdlab::dds {

class WaitSet {
 public:
  explicit WaitSet(const Participant& participant);
  /// Attaches a condition (e.g. Reader::condition()); `token` comes back from wait().
  void attach(dds_entity_t condition, dds_attach_t token);
  /// Attaches `conditions` with the tokens first, first + 1, ... in order.
  void attach_each(dds_attach_t first, std::initializer_list<dds_entity_t> conditions);
  /// Blocks until a condition triggers or the timeout passes; returns the number of
  /// triggered conditions (0 on timeout). `tokens` receives up to `capacity` tokens.
  int wait(std::chrono::nanoseconds timeout, dds_attach_t* tokens = nullptr, int capacity = 0);
  /// Wakes a waiting thread (safe from another thread).
  void wake();
  /// Clears a wake() so the next wait blocks again.
  void clear_wake();
  /// The guard condition's handle (for a signal handler).
  dds_entity_t guard() const { return guard_.get(); }

 private:
  Entity waitset_;
  Entity guard_;
};

}  // namespace cdlab::dds
