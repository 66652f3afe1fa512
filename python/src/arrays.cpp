// numpy conversions of the bindings (see arrays.hpp).
#include "arrays.hpp"

#include <cstdint>
#include <cstring>

namespace diffeomap::python {

namespace {

bool aligned(const void* p) { return reinterpret_cast<std::uintptr_t>(p) % alignof(Point2) == 0; }

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

}  // namespace

DoubleArray as_doubles(const py::handle& obj, const char* name) {
  py::array a = py::module_::import("numpy").attr("asarray")(obj);
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::type_error(std::string(name) + ": expected real numbers, got an array of dtype " +
                         py::str(a.dtype()).cast<std::string>());
  // forcecast converts other real dtypes; c_style copies non-contiguous (and strided) inputs.
  DoubleArray d = DoubleArray::ensure(a);
  if (!d) throw py::error_already_set();
  if (!aligned(d.data())) {  // e.g. a view at an odd offset into a byte buffer: copy once
    std::vector<py::ssize_t> shape(d.shape(), d.shape() + d.ndim());
    DoubleArray c = new_doubles(shape);
    if (d.size()) std::memcpy(c.mutable_data(), d.data(), sizeof(double) * d.size());
    d = c;
  }
  return d;
}

Points as_points(const py::handle& obj, const char* name) {
  Points p;
  p.array = as_doubles(obj, name);
  const py::array& a = p.array;
  if (a.ndim() == 1 && a.shape(0) == 2) {
    p.single = true;
    p.n = 1;
  } else if (a.ndim() == 2 && a.shape(1) == 2) {
    p.n = static_cast<std::size_t>(a.shape(0));
  } else {
    throw py::value_error(std::string(name) + ": expected shape (2,) or (N, 2), got " + shape_of(a));
  }
  return p;
}

DoubleArray new_doubles(std::vector<py::ssize_t> shape) {
  DoubleArray a(shape);
  if (!aligned(a.data())) throw std::runtime_error("numpy returned a buffer not aligned to 16 bytes");
  return a;
}

DoubleArray ring_to_array(const Ring& ring) {
  DoubleArray a = new_doubles({static_cast<py::ssize_t>(ring.size()), 2});
  double* d = a.mutable_data();
  for (std::size_t i = 0; i < ring.size(); ++i) {
    d[2 * i] = ring[i].x();
    d[2 * i + 1] = ring[i].y();
  }
  return a;
}

py::list rings_to_list(const std::vector<Ring>& rings) {
  py::list l;
  for (const Ring& r : rings) l.append(ring_to_array(r));
  return l;
}

}  // namespace diffeomap::python
