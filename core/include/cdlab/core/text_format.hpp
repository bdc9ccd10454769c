#pragma once
// Text formatting shared by the reports and messages of every library (one copy of each).
// Messages write numbers with format_number; data files (JSON, .dat, the run record) keep
// their own writers, whose bytes are part of the results.

#include <chrono>
#include <string>
#include <vector>

namespace cdlab::core {

/// Shortest text that reads back as the same double ("0.1", "1e-06", "-0", "nan", "inf"): the
/// number of every message (errors, notes), so a message shows the value that was given.
std::string format_number(double v);
/// `x` with `digits` decimals ("0.5416").
std::string fixed(double x, int digits = 4);
/// `x` with `significant` significant digits, shortest form ("0.5416", "1e-06", "3").
std::string general(double x, int significant = 4);
/// "a, b, c"
std::string join(const std::vector<std::string>& items);
/// A duration in seconds for messages ("2.5 s").
std::string seconds(std::chrono::milliseconds d);

}  // namespace cdlab::core
