#pragma once
// Structured values from a fuzzer's byte string (docs/FUZZING.md). Every take_* is total: past
// the end it returns zeros, so any input decodes to something and the targets stay
// deterministic. Doubles are tagged so the mutator reaches the values that matter (NaN, the
// infinities, the extremes of the range, signed zero) in one byte instead of eight.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

namespace cdlab::fuzz {

class FuzzInput {
 public:
  FuzzInput(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  bool empty() const { return pos_ >= size_; }
  std::size_t remaining() const { return pos_ < size_ ? size_ - pos_ : 0; }

  std::uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }

  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(byte()) << (8 * i);
    return v;
  }

  /// An integer in [lo, hi] from one byte.
  int small(int lo, int hi) {
    return lo + static_cast<int>(byte() % static_cast<unsigned>(hi - lo + 1));
  }

  /// Eight raw bytes: every bit pattern, including signalling NaNs and subnormals.
  double raw_double() {
    // Assembled in an integer: GCC 12 -O3 misreads a byte-array loop here as an overflow
    // (-Wstringop-overflow, an error with -Werror).
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits |= static_cast<std::uint64_t>(byte()) << (8 * i);
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }

  /// One tag byte: a special value, a small multiple of 1/8 in [-8, 8), or (tags 240..255)
  /// eight raw bytes.
  double number() {
    const std::uint8_t tag = byte();
    constexpr double inf = std::numeric_limits<double>::infinity();
    switch (tag) {
      case 0:
        return 0.0;
      case 1:
        return -0.0;
      case 2:
        return std::numeric_limits<double>::quiet_NaN();
      case 3:
        return -std::numeric_limits<double>::quiet_NaN();
      case 4:
        return inf;
      case 5:
        return -inf;
      case 6:
        return std::numeric_limits<double>::max();
      case 7:
        return -std::numeric_limits<double>::max();
      case 8:
        return std::numeric_limits<double>::min();
      case 9:
        return std::numeric_limits<double>::denorm_min();
      case 10:
        return 1e300;
      case 11:
        return -1e300;
      case 12:
        return 1e-300;
      case 13:
        return 1e150;
      case 14:
        return -1e150;
      case 15:
        return std::numeric_limits<double>::epsilon();
      default:
        break;
    }
    if (tag >= 240) return raw_double();
    return (static_cast<double>(tag) - 128.0) / 8.0;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace cdlab::fuzz
