#pragma once
// How long something may take: every timeout of the orchestrator, its remote clients and the
// dashboard is kept in milliseconds (the CLI takes seconds with fractions and rounds up).

#include <chrono>

namespace cdlab::core {

using Timeout = std::chrono::milliseconds;

}  // namespace cdlab::core
