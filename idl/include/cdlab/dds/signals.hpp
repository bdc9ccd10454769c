#pragma once
// SIGINT/SIGTERM for every cdlab process: a signal sets a flag and wakes the wait set whose
// guard condition is registered, so a blocked loop returns at once. The handler itself only
// writes to a pipe; a thread of StopSignals sets the guard condition (no DDS call in a signal
// handler: it can deadlock on a mutex the interrupted thread holds). One copy for the nodes
// (dds::Component) and the orchestrator.

#include <dds/dds.h>
#include <signal.h>
#include <sys/types.h>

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
  /// `parent` (the orchestrator that started this process, --parent-pid) is watched: a signal
  /// that comes once it is gone (its parent-death SIGTERM) ends the process at once, from the
  /// waker thread, with exit code 0, instead of stopping the loop. Nobody is left to report
  /// to, and the orderly way out costs up to a second: the loop may sit in a reliable write
  /// that waits for the dead orchestrator's reader until its lease ends, and each writer
  /// with samples it never acknowledged lingers on deletion (WriterLingerDuration, one writer
  /// after the other). Peers drop the process after the participant lease (1 s).
  static void exit_when_orphaned(pid_t parent);
  /// The watched parent is gone (this process was reparented).
  static bool orphaned();

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
  int pipe_[2] = {-1, -1};
  std::thread waker_;
};

}  // namespace cdlab::dds
