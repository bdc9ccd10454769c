#include "cdlab/run/arm_watch.hpp"

#include <stdexcept>
#include <string>

namespace cdlab::run {

ArmWatch::ArmWatch(core::Timeout progress_timeout, core::Timeout silence_timeout)
    : progress_timeout_(progress_timeout), silence_timeout_(silence_timeout) {
  if (progress_timeout.count() <= 0)
    throw std::invalid_argument("progress timeout must be positive, got " +
                                std::to_string(progress_timeout.count()) + " ms");
  if (silence_timeout.count() <= 0)
    throw std::invalid_argument("silence timeout must be positive, got " +
                                std::to_string(silence_timeout.count()) + " ms");
}

ArmWatch::Verdict ArmWatch::judge(Clock::time_point now, Clock::time_point last_progress,
                                  Clock::time_point last_applied_progress, int repeats) const {
  if (now - last_progress > progress_timeout_) return Verdict::no_progress;
  if (repeats > 0 && now - last_applied_progress > silence_timeout_) return Verdict::silent;
  return Verdict::running;
}

}  // namespace cdlab::run
