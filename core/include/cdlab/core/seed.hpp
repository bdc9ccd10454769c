#pragma once
// Seeds of the named random streams of a run (docs/DESIGN.md §7): every random draw derives
// from the run's seed, the disturbance from the stream "disturbance" (the same profile for
// every arm), the measurement noise of an arm from the stream named after the arm.

#include <cstdint>
#include <string_view>

namespace cdlab::core {

/// A seed for one named stream of a run: splitmix64(seed ^ fnv1a(stream)).
std::uint64_t derive_seed(std::uint64_t seed, std::string_view stream);

}  // namespace cdlab::core
