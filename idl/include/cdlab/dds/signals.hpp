#pragma once
// SIGINT/SIGTERM for every cdlab process: a signal sets a flag and wakes the wait set whose
// guard condition is registered, so a blocked loop returns at once. The handler itself only
// writes to a pipe; a thread of StopSignals sets the guard condition (no DDS call in a signal
// handler: it can deadlock on a mutex the interrupted thread holds). One copy for the nodes
// (dds::Component) and the orchestrator.

#include <dds/dds.h>
#include <signal.h>

#include <thread>

namespace cdlab::dds {

class StopSignals {
 public:
  /// Installs the handlers (clearing an earlier stop) and restores the previous ones on
  /// destruction.
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  /// A signal arrived (or request() was called) since the last install.
  static bool requested();
  static void request();
  /// The guard condition a signal sets (0: none).
  static void set_wake_guard(dds_entity_t guard);
  /// Clears the guard registration if it is `guard`.
  static void clear_wake_guard(dds_entity_t guard);

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
  int pipe_[2] = {-1, -1};
  std::thread waker_;
};

}  // namespace cdlab::dds
