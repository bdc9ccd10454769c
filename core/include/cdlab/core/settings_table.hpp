#pragma once
// The settings of one controller instance, as the scenario gives them in its
// [controllers.NAME] table (docs/DESIGN.md §5). A controller reads what it knows with a
// default; whatever it did not read is an unknown key, refused by reject_unknown() so a
// misspelt setting never passes silently. Plain values only (number, integer, boolean,
// string, array of numbers): the table is filled by the scenario parser and can be built by
// hand in tests, so a controller's factory needs no TOML library.

#include <cstdint>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "cdlab/core/key_decl.hpp"
#include "cdlab/core/text_format.hpp"  // format_number, for the settings' messages

namespace cdlab::core {

/// A setting that cannot be used. key() is the setting's name inside its table
/// ("beta"); what() reads "beta: must be > 0, got 0".
class SettingError : public std::invalid_argument {
 public:
  SettingError(std::string key, const std::string& problem)
      : std::invalid_argument(key + ": " + problem), key_(std::move(key)), problem_(problem) {}
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string key_;
  std::string problem_;
};

class SettingsTable {
 public:
  using Value = std::variant<double, std::int64_t, bool, std::string, std::vector<double>>;

  SettingsTable() = default;

  void set(const std::string& key, Value value) { values_[key] = std::move(value); }
  bool has(const std::string& key) const { return values_.count(key) != 0; }
  bool empty() const { return values_.empty(); }
  const std::map<std::string, Value>& values() const { return values_; }

  /// A finite number (an integer is accepted). Throws SettingError on another type or NaN.
  double number(const std::string& key, double fallback) const;
  /// An integer within [lo, hi]. Throws SettingError on another type or out of range.
  std::int64_t integer(const std::string& key, std::int64_t fallback, std::int64_t lo = INT64_MIN,
                       std::int64_t hi = INT64_MAX) const;
  bool flag(const std::string& key, bool fallback) const;
  std::string text(const std::string& key, const std::string& fallback) const;
  /// An array of finite numbers.
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback) const;

  /// Read through a declaration (key_decl.hpp): the key named by its leaf, the declared
  /// default when absent, its type, bounds and choices checked, and a refusal in the
  /// declaration's words ("beta: must be > 0, got 0"). Throws SettingError.
  double number(const KeyDecl& k) const;
  std::int64_t integer(const KeyDecl& k) const;
  bool flag(const KeyDecl& k) const;
  std::string text(const KeyDecl& k) const;

  /// Keys present but never read by one of the getters above.
  std::vector<std::string> unread() const;
  /// Throws SettingError naming the first unread key and the keys that were read.
  void reject_unknown() const;

 private:
  const Value* find(const std::string& key) const;
  std::map<std::string, Value> values_;
  mutable std::set<std::string> read_;
};

/// A value against its declaration's bounds, for validate() of a struct that may have been
/// built by hand: throws SettingError(k.leaf(), ...) when v is not finite or out of bounds.
void check_setting(const KeyDecl& k, double v);
void check_setting(const KeyDecl& k, std::int64_t v);

/// Check helpers for settings validate() functions: each throws SettingError(key, ...) with
/// the offending value. One copy for every controller's settings.
void require_finite(const char* key, double value);
void require_positive(const char* key, double value);                   ///< finite and > 0
void require_non_negative(const char* key, double value);               ///< finite and >= 0
void require_in(const char* key, double value, double lo, double hi);   ///< finite, lo <= v <= hi
void require_greater(const char* key, double value, double bound);      ///< finite and > bound
void require_at_least(const char* key, long long value, long long lo);  ///< integer >= lo

}  // namespace cdlab::core
