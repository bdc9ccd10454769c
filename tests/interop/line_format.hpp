#pragma once
// The line format cdlab-fastdds-peer writes and interop_test reads (fastdds_peer.cpp lists the
// lines): doubles as the hex of their bits, strings as the hex of their bytes ("-" when empty).
// Standard C++ only: the peer links Fast DDS and nothing of cdlab or Cyclone.

#include <cstdint>
#include <cstring>
#include <string>

namespace interop {

inline std::uint64_t bits_of(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

/// The 16 hex digits of x's bits.
inline std::string hex_bits(double x) {
  static const char* digits = "0123456789abcdef";
  const std::uint64_t b = bits_of(x);
  std::string out(16, '0');
  for (int i = 0; i < 16; ++i) out[static_cast<std::size_t>(i)] = digits[(b >> (60 - 4 * i)) & 15];
  return out;
}

/// The hex of s's bytes, "-" for the empty string (a line's fields are space-separated).
inline std::string hex_text(const std::string& s) {
  static const char* digits = "0123456789abcdef";
  std::string out = s.empty() ? "-" : "";
  for (unsigned char c : s) {
    out += digits[c >> 4];
    out += digits[c & 15];
  }
  return out;
}

}  // namespace interop
