#pragma once
// Bounded, decimating containers of the live dashboard (docs/DESIGN.md "Dashboard"). The
// dashboard watches runs of any length at a bounded memory and a bounded page size, so
// everything it keeps per sample goes through one of these.
//
//   bin_mean / bin_extreme   n values -> at most B bins. Bin b covers [floor(b n / B),
//                            floor((b + 1) n / B)); n <= B keeps every value. The mean for
//                            profiles and inputs, the value of largest magnitude for
//                            quantities shown against a limit (bending), so a violation is
//                            never averaged away.
//   DecimatingSeries         keeps the first sample k of each bucket [m s, (m + 1) s) of a
//                            stride s (1, 2, 4, ...). When it holds `capacity` samples it
//                            keeps the first of each bucket of 2s and doubles s: the whole arm
//                            at a bounded number of points, its resolution halving as the arm
//                            grows. Fed every sample, it keeps the multiples of s, whatever
//                            the arrival timing; fed a decimated stream (the display topics,
//                            about 20 samples a second at whatever k), one point per bucket
//                            that holds any.

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

namespace cdlab::dashboard {

/// Means of at most `bins` contiguous bins of `values` (bins >= 1); `out` is replaced.
void bin_mean(std::span<const double> values, std::size_t bins, std::vector<double>& out);
/// Per bin the value of largest magnitude (the first of equal magnitudes); `out` is replaced.
void bin_extreme(std::span<const double> values, std::size_t bins, std::vector<double>& out);

template <class T>
class DecimatingSeries {
 public:
  /// capacity >= 2 (halving needs two points to keep one).
  explicit DecimatingSeries(std::size_t capacity) : capacity_(capacity) {
    if (capacity < 2) throw std::invalid_argument("DecimatingSeries: capacity must be >= 2");
    k_.reserve(capacity);
    values_.reserve(capacity);
  }

  /// Whether a sample k would be kept now (lets callers skip computing a value that is not):
  /// it is in a later bucket than the last kept one.
  bool wants(std::uint64_t k) const { return k_.empty() || k / stride_ > k_.back() / stride_; }
  /// Adds sample k when it is the first of its bucket. Returns whether it was kept.
  bool push(std::uint64_t k, T value) {
    if (!wants(k)) return false;
    // Samples with gaps (a page that joined late, a hostile k) may all lie in distinct buckets
    // of the doubled stride: halve until there is room.
    while (k_.size() == capacity_) halve();
    // After halving, k may share the last kept sample's bucket.
    if (!wants(k)) return false;
    k_.push_back(k);
    values_.push_back(std::move(value));
    return true;
  }
  void clear() {
    k_.clear();
    values_.clear();
    stride_ = 1;
  }
  std::uint64_t stride() const { return stride_; }
  std::size_t size() const { return k_.size(); }
  std::size_t capacity() const { return capacity_; }
  const std::vector<std::uint64_t>& samples() const { return k_; }
  const std::vector<T>& values() const { return values_; }

 private:
  void halve() {
    // k values near 2^64 would overflow the stride: keep only the newest sample then.
    if (stride_ > (std::uint64_t{1} << 62)) {
      k_.erase(k_.begin(), k_.end() - 1);
      values_.erase(values_.begin(), values_.end() - 1);
      return;
    }
    stride_ *= 2;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < k_.size(); ++i)
      if (kept == 0 || k_[i] / stride_ > k_[kept - 1] / stride_) {
        // Never a self-move: it would empty a kept vector value.
        if (kept != i) {
          k_[kept] = k_[i];
          values_[kept] = std::move(values_[i]);
        }
        ++kept;
      }
    k_.resize(kept);
    values_.erase(values_.begin() + static_cast<std::ptrdiff_t>(kept), values_.end());
  }

  std::size_t capacity_;
  std::uint64_t stride_ = 1;
  std::vector<std::uint64_t> k_;
  std::vector<T> values_;
};

}  // namespace cdlab::dashboard
