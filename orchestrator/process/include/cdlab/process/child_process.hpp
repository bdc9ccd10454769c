#pragma once
// A child process the orchestrator (and the integration tests) start and supervise.
//
// Each child runs in its own process group so that stopping it also stops anything it
// started; the destructor always terminates and reaps it, so no orphan survives a failing
// test, an exception or Ctrl-C in the parent (the parent's signal handler calls
// terminate_all()).

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace cdlab::orchestrator {

class ChildProcess {
 public:
  /// Starts `argv[0]` (a path, or a name looked up in PATH) with the given arguments.
  /// `name` is how errors refer to it ("cdlab-plant"). stdout/stderr go to `log_path` when
  /// non-empty, else they are inherited. Throws std::runtime_error when it cannot start.
  /// `working_dir`, when non-empty, is the child's current directory.
  ChildProcess(std::string name, const std::vector<std::string>& argv,
               const std::string& log_path = {}, const std::string& working_dir = {});
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;

  const std::string& name() const { return name_; }
  pid_t pid() const { return pid_; }
  /// True while it runs; reaps it (non-blocking) once it ended.
  bool running();
  /// Exit code once ended (128 + signal for a signal); nullopt while running.
  std::optional<int> exit_code();
  /// Waits until it ends or the timeout passes; returns the exit code or nullopt.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  /// SIGTERM to its process group, then SIGKILL after `grace`; reaps it.
  void stop(std::chrono::milliseconds grace = std::chrono::milliseconds(2000));
  /// Sends a signal to the child's process group (tests use it to kill a component).
  void signal(int signo);

 private:
  std::string name_;
  pid_t pid_ = -1;
  std::optional<int> status_;
};

/// Terminates every ChildProcess still alive in this process (async-signal-safe: kill(2)
/// only). For a SIGINT/SIGTERM handler.
void terminate_all_children() noexcept;

/// Directory of the running executable (to find sibling executables of a build or install).
std::string executable_dir();

}  // namespace cdlab::orchestrator
