#pragma once
/// @file span.hpp
/// A minimal C++17 stand-in for std::span: a non-owning view of contiguous elements, used by the
/// batch APIs of the runtime.
/// Units: none (a view of elements).

#include <array>
#include <cstddef>
#include <vector>

namespace diffeomap::runtime {

/// Non-owning view of `size()` contiguous elements of type T (const T for read-only views).
template <class T>
class Span {
 public:
  /// An empty view.
  constexpr Span() = default;
  /// A view of `n` elements starting at `data`.
  constexpr Span(T* data, std::size_t n) : data_(data), size_(n) {}
  /// A view of a whole vector (read-only or mutable, following T).
  template <class U, class A>
  Span(std::vector<U, A>& v) : data_(v.data()), size_(v.size()) {}  // NOLINT: implicit by design
  /// A read-only view of a whole vector.
  template <class U, class A>
  Span(const std::vector<U, A>& v) : data_(v.data()), size_(v.size()) {}  // NOLINT
  /// A view of a whole std::array.
  template <class U, std::size_t N>
  Span(std::array<U, N>& a) : data_(a.data()), size_(N) {}  // NOLINT

  /// Pointer to the first element.
  constexpr T* data() const { return data_; }
  /// Number of elements.
  constexpr std::size_t size() const { return size_; }
  /// True when the view holds no element.
  constexpr bool empty() const { return size_ == 0; }
  /// Element i (requires i < size()).
  constexpr T& operator[](std::size_t i) const { return data_[i]; }
  /// Iterator to the first element.
  constexpr T* begin() const { return data_; }
  /// Iterator past the last element.
  constexpr T* end() const { return data_ + size_; }

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace diffeomap::runtime
