#include "cdlab/dds/command_writer.hpp"

#include <algorithm>
#include <cstdio>

namespace cdlab::dds {

CommandWriter::CommandWriter(Participant& participant, const std::string& controller_id,
                             std::int32_t ownership_strength)
    : writer_(participant, ownership_strength), id_(controller_id) {
  assign_string(command_->controller_id, controller_id);
}

CommandWriter::~CommandWriter() {
  try {
    release();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: unregister: %s\n", id_.c_str(), e.what());
  }
}

void CommandWriter::reset(const std::string& run_id, int n) {
  release();
  assign_string(command_->run_id, run_id);
  reserve(command_->u, static_cast<std::uint32_t>(std::max(n, 0)));
  timeline_.clear();
  answered_ = false;
  last_k_ = 0;
}

void CommandWriter::activate(unsigned long long at) { timeline_.set(id_, at, true); }

void CommandWriter::deactivate(unsigned long long at) {
  timeline_.set(id_, at, false);
  if (answered_ && last_k_ + 1 >= at) release();
}

void CommandWriter::stop() {
  timeline_.clear();
  release();
}

void CommandWriter::resend() {
  if (answered_) writer_.write(command_);
}

void CommandWriter::write(unsigned long long k, const Eigen::Ref<const Eigen::VectorXd>& u) {
  command_->k = k;
  assign(command_->u, u);
  writer_.write(command_);
  registered_ = true;
  answered_ = true;
  last_k_ = k;
  if (!owns(k + 1)) release();  // ownership passes at once
}

void CommandWriter::release() {
  if (!registered_) return;
  registered_ = false;
  writer_.unregister(*command_);
}

}  // namespace cdlab::dds
