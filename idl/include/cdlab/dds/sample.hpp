#pragma once
// An owned IDL sample (RAII around the generated C struct) and allocation-free copies
// between IDL sequences and Eigen vectors.
//
// A Sample<T> is zero-initialised; its sequences and strings are allocated by reserve() or
// the first assignment and then reused: assigning a vector of the same length, or taking a
// sample of the same shape into it, allocates nothing.

#include <dds/dds.h>

#include <Eigen/Dense>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>

#include "cdlab/dds/topics.hpp"

namespace cdlab::dds {

template <class T>
class Sample {
 public:
  Sample() { std::memset(&data_, 0, sizeof(data_)); }
  ~Sample() { dds_sample_free(&data_, TopicTraits<T>::descriptor(), DDS_FREE_CONTENTS); }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  T& operator*() { return data_; }
  const T& operator*() const { return data_; }
  T* operator->() { return &data_; }
  const T* operator->() const { return &data_; }
  T* get() { return &data_; }
  const T* get() const { return &data_; }

 private:
  T data_;
};

/// Grows an IDL sequence's buffer to hold `count` elements (never shrinks); after this,
/// assignments of up to `count` elements do not allocate.
template <class Seq>
void reserve(Seq& seq, std::uint32_t count) {
  using Elem = std::remove_pointer_t<decltype(seq._buffer)>;
  if (seq._buffer != nullptr && seq._maximum >= count) return;
  Elem* buffer = static_cast<Elem*>(dds_alloc(sizeof(Elem) * (count > 0 ? count : 1)));
  if (seq._buffer != nullptr && seq._release) dds_free(seq._buffer);
  seq._buffer = buffer;
  seq._maximum = count;
  seq._release = true;
  if (seq._length > count) seq._length = count;
}

template <class Seq, class Derived>
void assign(Seq& seq, const Eigen::DenseBase<Derived>& values) {
  const auto count = static_cast<std::uint32_t>(values.size());
  reserve(seq, count);
  using Elem = std::remove_pointer_t<decltype(seq._buffer)>;
  for (std::uint32_t i = 0; i < count; ++i)
    seq._buffer[i] = static_cast<Elem>(values.derived().coeff(static_cast<Eigen::Index>(i)));
  seq._length = count;
}

/// A read-only Eigen view of a sequence of doubles (no copy).
inline Eigen::Map<const Eigen::VectorXd> view(const dds_sequence_double& seq) {
  return {seq._buffer, static_cast<Eigen::Index>(seq._length)};
}

/// Copies a sequence into an Eigen vector of the same length (throws on length mismatch so
/// a wrong-length message can never be read as a valid one).
template <class Seq, class Derived>
void copy_to(const Seq& seq, Eigen::DenseBase<Derived>& out) {
  if (static_cast<Eigen::Index>(seq._length) != out.size())
    throw std::length_error("sequence of length " + std::to_string(seq._length) + " where " +
                            std::to_string(out.size()) + " were expected");
  for (std::uint32_t i = 0; i < seq._length; ++i)
    out.derived().coeffRef(static_cast<Eigen::Index>(i)) = seq._buffer[i];
}

/// Replaces an IDL string (reuses its buffer when the new text fits).
void assign_string(char*& field, std::string_view text);

}  // namespace cdlab::dds
