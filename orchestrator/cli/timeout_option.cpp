#include "timeout_option.hpp"

#include <sstream>

namespace cdlab::cli {

core::Timeout from_seconds(double s) {
  return std::chrono::ceil<core::Timeout>(std::chrono::duration<double>(s));
}

std::string seconds_text(core::Timeout t) {
  std::ostringstream o;
  o << static_cast<double>(t.count()) / 1000.0;
  return o.str();
}

void add_timeout(CLI::App& app, const std::string& flag, core::Timeout& field,
                 const std::string& help) {
  app.add_option_function<double>(
         flag, [&field](double s) { field = from_seconds(s); },
         help + " (seconds, fractions allowed)")
      ->check(CLI::PositiveNumber)
      // Bounded so the conversion to milliseconds cannot overflow (11.5 days).
      ->check(CLI::Range(0.0, 1e6))
      ->type_name("SECONDS")
      ->default_str(seconds_text(field));
}

}  // namespace cdlab::cli
