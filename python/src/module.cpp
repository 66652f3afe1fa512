// diffeomap._core: the runtime from Python (Map, Swarm). The compiler is a separate extension
// (_compiler) so that this one never loads CGAL, GMP or MPFR.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "diffeomap/error.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "Diffeomap runtime: compiled maps (phi, phi_inv, Jacobians) and the cooperative search";
  // The C++ library's one exception type for bad input; its message is the CLI's line without
  // the program name ("PATH: problem").
  pybind11::register_exception<diffeomap::Error>(m, "Error", PyExc_ValueError);
  diffeomap::python::bind_map(m);
  diffeomap::python::bind_swarm(m);
}
