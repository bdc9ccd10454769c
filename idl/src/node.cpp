#include "cdlab/dds/node.hpp"

#include <signal.h>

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

Node::Node(std::string component, const DdsOptions& options)
    : component_(std::move(component)),
      participant_(options.domain, options.partition, options.network),
      control_topic_(participant_),
      status_topic_(participant_),
      control_reader_(participant_, control_topic_),
      status_writer_(participant_, status_topic_),
      waitset_(participant_) {
  waitset_.attach(control_reader_.condition(), kTokenControl);
  assign_string(status_sample_->component, component_);
}

void Node::status(cdlab_msg_StatusKind kind, const std::string& state, const std::string& detail,
                  unsigned long long control_seq, unsigned long long k) {
  assign_string(status_sample_->run_id, run_id_);
  status_sample_->kind = kind;
  status_sample_->control_seq = control_seq;
  status_sample_->k = k;
  assign_string(status_sample_->state, state);
  assign_string(status_sample_->detail, detail);
  status_writer_.write(status_sample_);
  last_heartbeat_ = std::chrono::steady_clock::now();
}

void Node::heartbeat_if_due(const std::string& state) {
  if (std::chrono::steady_clock::now() - last_heartbeat_ >= std::chrono::milliseconds(500))
    status(cdlab_msg_STATUS_HEARTBEAT, state, "", 0, k_);
}

bool Node::stop_requested() { return g_stop.load(); }
void Node::request_stop() { g_stop.store(true); }

void Node::install_signal_handlers() {
  g_wake_guard.store(waitset_.guard());
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool Node::targets_me(const cdlab_msg_Control& c) const {
  const std::string target = c.target ? c.target : "";
  return target == "*" || target == component_;
}

}  // namespace cdlab::dds
