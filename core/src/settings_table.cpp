#include "cdlab/core/settings_table.hpp"

#include <charconv>
#include <cmath>

namespace cdlab::core {

namespace {

const char* type_name(const SettingsTable::Value& v) {
  switch (v.index()) {
    case 0:
      return "a number";
    case 1:
      return "an integer";
    case 2:
      return "a boolean";
    case 3:
      return "a string";
    default:
      return "an array of numbers";
  }
}

}  // namespace

const SettingsTable::Value* SettingsTable::find(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return nullptr;
  read_.insert(key);
  return &it->second;
}

double SettingsTable::number(const std::string& key, double fallback) const {
  const Value* v = find(key);
  if (v == nullptr) return fallback;
  double x = 0;
  if (const auto* d = std::get_if<double>(v))
    x = *d;
  else if (const auto* i = std::get_if<std::int64_t>(v))
    x = static_cast<double>(*i);
  else
    throw SettingError(key, std::string("must be a number, got ") + type_name(*v));
  if (!std::isfinite(x)) throw SettingError(key, "must be finite, got " + format_number(x));
  return x;
}

std::int64_t SettingsTable::integer(const std::string& key, std::int64_t fallback, std::int64_t lo,
                                    std::int64_t hi) const {
  const Value* v = find(key);
  if (v == nullptr) return fallback;
  const auto* i = std::get_if<std::int64_t>(v);
  if (i == nullptr)
    throw SettingError(key, std::string("must be an integer, got ") + type_name(*v));
  if (*i < lo || *i > hi)
    throw SettingError(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                "], got " + std::to_string(*i));
  return *i;
}

bool SettingsTable::flag(const std::string& key, bool fallback) const {
  const Value* v = find(key);
  if (v == nullptr) return fallback;
  const auto* b = std::get_if<bool>(v);
  if (b == nullptr)
    throw SettingError(key, std::string("must be true or false, got ") + type_name(*v));
  return *b;
}

std::string SettingsTable::text(const std::string& key, const std::string& fallback) const {
  const Value* v = find(key);
  if (v == nullptr) return fallback;
  const auto* s = std::get_if<std::string>(v);
  if (s == nullptr) throw SettingError(key, std::string("must be a string, got ") + type_name(*v));
  return *s;
}

std::vector<double> SettingsTable::numbers(const std::string& key,
                                           const std::vector<double>& fallback) const {
  const Value* v = find(key);
  if (v == nullptr) return fallback;
  const auto* a = std::get_if<std::vector<double>>(v);
  if (a == nullptr)
    throw SettingError(key, std::string("must be an array of numbers, got ") + type_name(*v));
  for (std::size_t i = 0; i < a->size(); ++i)
    if (!std::isfinite((*a)[i]))
      throw SettingError(key, "entry " + std::to_string(i) + " must be finite");
  return *a;
}

void check_setting(const KeyDecl& k, double v) {
  const std::string key(k.leaf());
  if (!std::isfinite(v)) throw SettingError(key, "must be finite, got " + format_number(v));
  const std::string problem = bound_problem(k, v);
  if (!problem.empty()) throw SettingError(key, problem);
}

void check_setting(const KeyDecl& k, std::int64_t v) {
  const std::int64_t lo = integer_bound(k.lo), hi = integer_bound(k.hi);
  if ((k.lo_open ? v > lo : v >= lo) && (k.hi_open ? v < hi : v <= hi)) return;
  // The bound is an integer, so the double message says it exactly; the value too.
  std::string problem = bound_problem(k, static_cast<double>(v));
  const auto got = problem.rfind(", got ");
  if (got != std::string::npos) problem.resize(got);
  throw SettingError(std::string(k.leaf()), problem + ", got " + std::to_string(v));
}

double SettingsTable::number(const KeyDecl& k) const {
  const double v = number(std::string(k.leaf()), k.default_number);
  check_setting(k, v);
  return v;
}

std::int64_t SettingsTable::integer(const KeyDecl& k) const {
  const std::int64_t v = integer(std::string(k.leaf()), integer_bound(k.default_number));
  check_setting(k, v);
  return v;
}

bool SettingsTable::flag(const KeyDecl& k) const {
  return flag(std::string(k.leaf()), k.default_number != 0);
}

std::string SettingsTable::text(const KeyDecl& k) const {
  const std::string key(k.leaf());
  std::string v = text(key, std::string(default_string(k)));
  const std::string problem = choice_problem(k, v);
  if (!problem.empty()) throw SettingError(key, problem);
  return v;
}

std::vector<std::string> SettingsTable::unread() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : values_)
    if (!read_.count(k)) out.push_back(k);
  return out;
}

void SettingsTable::reject_unknown() const {
  const auto left = unread();
  if (left.empty()) return;
  std::string known;
  for (const auto& k : read_) known += (known.empty() ? "" : ", ") + k;
  throw SettingError(
      left.front(),
      "unknown setting" + (known.empty() ? std::string(" (this controller reads none given here)")
                                         : " (known and given: " + known + ")"));
}

void require_finite(const char* key, double value) {
  if (!std::isfinite(value)) throw SettingError(key, "must be finite, got " + format_number(value));
}
void require_positive(const char* key, double value) {
  if (!std::isfinite(value) || value <= 0.0)
    throw SettingError(key, "must be finite and > 0, got " + format_number(value));
}
void require_non_negative(const char* key, double value) {
  if (!std::isfinite(value) || value < 0.0)
    throw SettingError(key, "must be finite and >= 0, got " + format_number(value));
}
void require_in(const char* key, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi)
    throw SettingError(key, "must be in [" + format_number(lo) + ", " + format_number(hi) +
                                "], got " + format_number(value));
}
void require_greater(const char* key, double value, double bound) {
  if (!std::isfinite(value) || value <= bound)
    throw SettingError(
        key, "must be finite and > " + format_number(bound) + ", got " + format_number(value));
}
void require_at_least(const char* key, long long value, long long lo) {
  if (value < lo)
    throw SettingError(key, "must be >= " + std::to_string(lo) + ", got " + std::to_string(value));
}

}  // namespace cdlab::core
