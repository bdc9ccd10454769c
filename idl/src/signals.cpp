#include "cdlab/dds/signals.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>

namespace cdlab::dds {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<dds_entity_t> g_wake_guard{0};
// The handler's only way out: one byte into a pipe (write is async-signal-safe). Calling
// dds_set_guardcondition from the handler deadlocked: it takes Cyclone's handle-table mutex,
// which the interrupted thread may hold (seen: a plant interrupted inside dds_take by the
// parent-death SIGTERM hung for good). A thread of StopSignals reads the pipe and sets the
// guard condition from ordinary thread context.
std::atomic<int> g_pipe_write{-1};
std::atomic<pid_t> g_parent{0};  // exit_when_orphaned(): 0 when no parent is watched
constexpr char kSignalled = 1;
constexpr char kQuit = 0;

void on_signal(int) {
  g_stop.store(true);
  const int fd = g_pipe_write.load();
  if (fd >= 0) {
    const char b = kSignalled;
    (void)!::write(fd, &b, 1);  // a full pipe already holds a wake-up
  }
}

}  // namespace

StopSignals::StopSignals() {
  g_stop.store(false);
  if (::pipe2(pipe_, O_CLOEXEC) == 0) {
    (void)::fcntl(pipe_[1], F_SETFL, O_NONBLOCK);  // the handler must never block
    g_pipe_write.store(pipe_[1]);
    waker_ = std::thread([fd = pipe_[0]] {
      char b = kQuit;
      while (::read(fd, &b, 1) == 1 && b == kSignalled) {
        if (orphaned()) {
          // Only async-signal-safe calls: other threads may hold stdio's or Cyclone's locks.
          static constexpr char kMessage[] = "parent gone: exiting at once\n";
          (void)!::write(2, kMessage, sizeof kMessage - 1);
          ::_exit(0);
        }
        const dds_entity_t guard = g_wake_guard.load();
        if (guard > 0) (void)dds_set_guardcondition(guard, true);
      }
    });
  } else {
    pipe_[0] = pipe_[1] = -1;  // no wake-up: loops still see requested() within their wait
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
  g_pipe_write.store(-1);
  if (waker_.joinable()) {
    const char b = kQuit;
    // Blocking for this one byte is fine: the waker drains the pipe until it reads it.
    (void)::fcntl(pipe_[1], F_SETFL, 0);
    (void)!::write(pipe_[1], &b, 1);
    waker_.join();
  }
  for (const int fd : pipe_)
    if (fd >= 0) ::close(fd);
}

void StopSignals::exit_when_orphaned(pid_t parent) { g_parent.store(parent); }
bool StopSignals::orphaned() {
  const pid_t parent = g_parent.load();
  return parent > 0 && ::getppid() != parent;
}

bool StopSignals::requested() { return g_stop.load(); }
void StopSignals::request() { g_stop.store(true); }
void StopSignals::set_wake_guard(dds_entity_t guard) { g_wake_guard.store(guard); }
void StopSignals::clear_wake_guard(dds_entity_t guard) {
  dds_entity_t expected = guard;
  g_wake_guard.compare_exchange_strong(expected, 0);
}

}  // namespace cdlab::dds
