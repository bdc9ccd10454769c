#pragma once
// JSON for the page: numbers rounded to what a chart shows, text that is always valid UTF-8.

#include <nlohmann/json.hpp>
#include <span>
#include <string>

namespace cdlab::dashboard {

/// Significant digits the page gets: a chart cannot show more, and 17-digit doubles would
/// triple the size of every event.
inline constexpr int kDigits = 6;

/// v rounded to kDigits significant digits; NaN and infinities become null (JSON has none).
nlohmann::json rounded_value(double v);
/// Each value as rounded_value.
nlohmann::json rounded(std::span<const double> values);
/// Compact text; bytes that are not valid UTF-8 (any participant writes names and details)
/// become U+FFFD instead of throwing.
std::string dump(const nlohmann::json& j);

}  // namespace cdlab::dashboard
