#include "cdlab/dds/signals.hpp"

#include <atomic>

namespace cdlab::dds {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<dds_entity_t> g_wake_guard{0};

void on_signal(int) {
  g_stop.store(true);
  // dds_set_guardcondition only flips a flag and signals a condition variable.
  const dds_entity_t guard = g_wake_guard.load();
  if (guard > 0) (void)dds_set_guardcondition(guard, true);
}

}  // namespace

StopSignals::StopSignals() {
  g_stop.store(false);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

bool StopSignals::requested() { return g_stop.load(); }
void StopSignals::request() { g_stop.store(true); }
void StopSignals::set_wake_guard(dds_entity_t guard) { g_wake_guard.store(guard); }
void StopSignals::clear_wake_guard(dds_entity_t guard) {
  dds_entity_t expected = guard;
  g_wake_guard.compare_exchange_strong(expected, 0);
}

}  // namespace cdlab::dds
