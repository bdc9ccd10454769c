#include "cdlab/core/key_decl.hpp"

#include <algorithm>
#include <cmath>

#include "cdlab/core/settings_table.hpp"

namespace cdlab::core {
namespace {

std::string bound(double v) { return format_number(v == 0 ? 0.0 : v); }

}  // namespace

std::int64_t integer_bound(double b) {
  if (b <= -9.2e18) return INT64_MIN;
  if (b >= 9.2e18) return INT64_MAX;
  return static_cast<std::int64_t>(b);
}

std::string with_note(std::string_view note) {
  std::string out;
  if (note.empty()) return out;
  out += " (";
  out += note;
  out += ')';
  return out;
}

std::string interval_text(const KeyDecl& k) {
  std::string out = k.lo_open ? "(" : "[";
  out += bound(k.lo);
  out += ", ";
  out += bound(k.hi);
  out += k.hi_open ? ")" : "]";
  return out;
}

std::string bound_problem(const KeyDecl& k, double v) {
  const bool low = k.lo_open ? !(v > k.lo) : !(v >= k.lo);
  const bool high = k.hi_open ? !(v < k.hi) : !(v <= k.hi);
  if (!low && !high) return {};
  std::string out = "must be ";
  if (k.interval_message) {
    out += "in ";
    out += interval_text(k);
  } else if (low) {
    out += k.lo_open ? "> " : ">= ";
    out += bound(k.lo);
  } else {
    out += k.hi_open ? "< " : "<= ";
    out += bound(k.hi);
  }
  out += with_note(low ? k.lo_note : k.hi_note);
  out += ", got ";
  out += bound(v);
  return out;
}

std::string choice_problem(const KeyDecl& k, std::string_view v) {
  if (k.choices.empty() || std::find(k.choices.begin(), k.choices.end(), v) != k.choices.end())
    return {};
  std::string out = "must be ";
  for (std::size_t i = 0; i < k.choices.size(); ++i) {
    if (i > 0) out += i + 1 == k.choices.size() ? " or " : ", ";
    out += '"';
    out += k.choices[i];
    out += '"';
  }
  // Quoted only when short and printable, so a message stays one readable line.
  bool printable = v.size() <= 64;
  for (const char c : v) printable = printable && c >= 0x20 && c < 0x7f && c != '"' && c != '\\';
  out += ", got ";
  if (printable) {
    out += '"';
    out += v;
    out += '"';
  } else {
    out += "a string of " + std::to_string(v.size()) + " bytes";
  }
  return out;
}

}  // namespace cdlab::core
