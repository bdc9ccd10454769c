#include "cdlab/run/run_options.hpp"

#include <stdexcept>
#include <string>
#include <utility>

#include "cdlab/config/scenario.hpp"

namespace cdlab::orchestrator {

void RunOptions::validate() const {
  const std::pair<const char*, core::Timeout> timeouts[] = {
      {"--discovery-timeout", discovery_timeout}, {"--answer-timeout", answer_timeout},
      {"--progress-timeout", progress_timeout},   {"--design-timeout", design_timeout},
      {"--silence-timeout", silence_timeout},     {"--heartbeat-timeout", heartbeat_timeout}};
  for (const auto& [flag, t] : timeouts)
    if (t.count() <= 0)
      throw std::invalid_argument(std::string(flag) + ": must be > 0 (at least 1 ms), got " +
                                  std::to_string(t.count()) + " ms");
  if (swap_lead < 1)
    throw std::invalid_argument("--swap-lead: must be >= 1, got " + std::to_string(swap_lead));
  if (wait_readers && (*wait_readers < 0 || *wait_readers > config::limits::kMaxWaitReaders))
    throw std::invalid_argument("--wait-readers: must be in 0.." +
                                std::to_string(config::limits::kMaxWaitReaders) + ", got " +
                                std::to_string(*wait_readers));
  if (wait_readers_timeout && wait_readers_timeout->count() <= 0)
    throw std::invalid_argument("--wait-readers-timeout: must be > 0 (at least 1 ms), got " +
                                std::to_string(wait_readers_timeout->count()) + " ms");
}

}  // namespace cdlab::orchestrator
