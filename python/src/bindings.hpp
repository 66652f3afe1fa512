#pragma once
/// @file bindings.hpp
/// What the binding files of diffeomap._core share: the Python Map object and the entry points
/// that register each part of the module.

#include <pybind11/pybind11.h>

#include <memory>
#include <string>

#include "diffeomap/runtime/map.hpp"

namespace diffeomap::python {

namespace py = pybind11;

/// diffeomap.Map: a loaded .dmap and the path it came from (pickled swarms keep the path and the
/// fingerprint, never the tables).
struct MapHandle {
  std::shared_ptr<const runtime::Map> map;  ///< the immutable map (shared with swarms)
  std::string path;                         ///< absolute path of the .dmap file
};

/// Loads a map; the path is made absolute. @throws diffeomap::Error (one line, no prefix)
MapHandle load_map(const std::string& path, double requalify_tol);

/// Registers diffeomap.Map.
void bind_map(py::module_& m);
/// Registers diffeomap.Swarm and the scenario helpers.
void bind_swarm(py::module_& m);

}  // namespace diffeomap::python
