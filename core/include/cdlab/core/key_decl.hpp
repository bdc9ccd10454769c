#pragma once
// One declared key of a settings table: its name (or dotted path), type, default, bounds or
// choices, unit and one line of documentation. The scenario's own keys
// (config/scenario_keys.hpp) and every controller's settings (svd/settings.hpp, ...; an SDK
// controller's too) are declared with it, so the reading, the error messages, docs/SCENARIO.md
// and the JSON Schema all follow from one declaration per key.

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>

namespace cdlab::core {

enum class KeyType {
  integer,      ///< a TOML integer
  number,       ///< a finite TOML float or integer
  boolean,      ///< true / false
  string,       ///< a TOML string (choices: one of them)
  numbers,      ///< an array of finite numbers
  matrix,       ///< an array of arrays of finite numbers
  indices,      ///< an array of 0-based actuator indices
  index_lists,  ///< an array of arrays of 0-based actuator indices
  strings,      ///< an array of strings
};

/// One key. A scenario key's `path` is dotted; a table of named tables has a segment "<name>"
/// ("constraint_sets.<name>.u_max"), an array of tables a "[]" ("arms[].swaps[].at"). A
/// controller's setting is its name inside the [controllers.NAME] table ("beta").
struct KeyDecl {
  std::string_view path;
  KeyType type;
  std::string_view doc;
  /// The default as docs print it; empty: required or no default (see `required`).
  std::string_view default_text = {};
  /// The default of number, integer and boolean keys (what the struct and parser use).
  double default_number = 0;
  /// Bounds of number and integer keys (and of each element of numbers/matrix keys).
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  ///< true: value > lo; false: value >= lo
  bool hi_open = false;  ///< true: value < hi; false: value <= hi
  /// Said after a refused value below lo / above hi ("0: largest allowed").
  std::string_view lo_note = {};
  std::string_view hi_note = {};
  /// A refused value reads "must be in (lo, hi)" rather than naming the side it left.
  bool interval_message = false;
  std::span<const std::string_view> choices = {};  ///< allowed strings (empty: any)
  std::string_view unit = {};
  bool required = false;
  /// `cdlab sweep --set` may sweep it (number and integer keys only).
  bool sweepable = false;
  /// Why it cannot be swept, for --set's refusal (numeric keys that are not sweepable).
  std::string_view sweep_note = {};

  /// The last segment of the path: the key inside its table.
  constexpr std::string_view leaf() const {
    const auto dot = path.rfind('.');
    return dot == std::string_view::npos ? path : path.substr(dot + 1);
  }
  constexpr bool numeric() const { return type == KeyType::number || type == KeyType::integer; }
  constexpr bool has_lo() const { return lo > -std::numeric_limits<double>::infinity(); }
  constexpr bool has_hi() const { return hi < std::numeric_limits<double>::infinity(); }
};

/// The declarations of one settings table, in the order docs print them.
using KeyDecls = std::span<const KeyDecl* const>;

/// The default of a string key: its default_text without the quotes (empty when the default
/// is described, not a string).
constexpr std::string_view default_string(const KeyDecl& k) {
  const std::string_view t = k.default_text;
  if (t.size() < 2 || t.front() != '"' || t.back() != '"') return {};
  const std::string_view inner = t.substr(1, t.size() - 2);
  return inner.find('"') == std::string_view::npos ? inner : std::string_view{};
}

/// A bound of an integer key as an integer (beyond +-9.2e18: the int64 limits).
std::int64_t integer_bound(double b);

/// " (note)", or "" without a note: the side's note a refusal adds after its bound.
std::string with_note(std::string_view note);

/// The bounds as a refusal says them: "[0, 1)", "(-1, 1)".
std::string interval_text(const KeyDecl& k);

/// Empty when v meets the declaration's bounds, else the problem: "must be > 0, got -1",
/// "must be in (0, 1], got 1.5", with the side's note ("(0: largest allowed)"). NaN is refused
/// by every bound.
std::string bound_problem(const KeyDecl& k, double v);

/// Empty when v is one of the declaration's choices (or it has none), else the problem:
/// `must be "a", "b" or "c", got "d"` (a long or unprintable v is given by its size).
std::string choice_problem(const KeyDecl& k, std::string_view v);

}  // namespace cdlab::core
