#pragma once
// Text formatting shared by the reports and messages of the orchestrator's libraries (one copy
// of each).

#include <chrono>
#include <string>
#include <vector>

namespace cdlab::core {

/// `x` with `digits` decimals ("0.5416").
std::string fixed(double x, int digits = 4);
/// `x` with `significant` significant digits, shortest form ("0.5416", "1e-06", "3").
std::string general(double x, int significant = 4);
/// "a, b, c"
std::string join(const std::vector<std::string>& items);
/// A duration in seconds for messages ("2.5 s").
std::string seconds(std::chrono::milliseconds d);

}  // namespace cdlab::core
