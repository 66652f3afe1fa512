#pragma once
/// @file arrays.hpp
/// numpy ⇄ runtime conversions of the bindings: any array-like of points becomes a C-contiguous,
/// aligned float64 (N, 2) buffer (a copy only when needed), and wrong shapes or dtypes raise
/// ValueError / TypeError naming the argument.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "diffeomap/types.hpp"

namespace diffeomap::python {

namespace py = pybind11;

/// A float64, C-contiguous array aligned for Point2 (16 bytes), as the batch calls read it.
using DoubleArray = py::array_t<double, py::array::c_style>;

/// Points given from Python, in the map's unit (km for the samples).
struct Points {
  DoubleArray array;    ///< (n, 2) float64, C-contiguous, 16-byte aligned (owned or borrowed)
  std::size_t n = 0;    ///< number of points
  bool single = false;  ///< the input was one point of shape (2,)
  /// The points as Point2 (valid while `array` lives).
  const Point2* data() const { return reinterpret_cast<const Point2*>(array.data()); }
};

/// Converts `obj` (array-like of shape (2,) or (N, 2), real numbers) for the batch calls.
/// @param name the argument's name, used in the error messages
/// @throws py::type_error when the values are not real numbers (complex, strings, objects, bool)
/// @throws py::value_error when the shape is neither (2,) nor (N, 2)
Points as_points(const py::handle& obj, const char* name);

/// Converts `obj` to a C-contiguous float64 array of any shape (a copy only when needed).
/// @throws py::type_error when the values are not real numbers
DoubleArray as_doubles(const py::handle& obj, const char* name);

/// A new float64 array of `shape`, 16-byte aligned (numpy allocates so on glibc; checked).
DoubleArray new_doubles(std::vector<py::ssize_t> shape);

/// A list of rings (polygons, unit) as a list of (M, 2) float64 arrays (copies).
py::list rings_to_list(const std::vector<Ring>& rings);
/// One ring (unit) as an (M, 2) float64 array (a copy).
DoubleArray ring_to_array(const Ring& ring);

}  // namespace diffeomap::python
