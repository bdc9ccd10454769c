#include "cdlab/dashboard/json_text.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace cdlab::dashboard {

nlohmann::json rounded_value(double v) {
  if (!std::isfinite(v)) return nullptr;
  // Printing and reading back gives the double nearest the short decimal, which nlohmann
  // then prints in its shortest form.
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", kDigits, v);
  return std::strtod(buf, nullptr);
}

nlohmann::json rounded(std::span<const double> values) {
  nlohmann::json a = nlohmann::json::array();
  for (double v : values) a.push_back(rounded_value(v));
  return a;
}

std::string dump(const nlohmann::json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace cdlab::dashboard
