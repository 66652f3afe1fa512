// diffeomap._compiler: mapcompiler's compile from Python. A separate extension from _core: it
// links the GPL compiler (CGAL, GMP, MPFR), which `import diffeomap` must never load.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <thread>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/formats/io.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/compile.hpp"

namespace py = pybind11;

namespace {

std::string fspath(const py::object& p) { return py::str(py::module_::import("os").attr("fspath")(p)); }

/// `mapcompiler compile ENV -o OUT --grid N --method M` in-process; the same checks and messages.
py::dict compile(const py::object& env_path, const py::object& out_path, int grid, const std::string& method,
                 int density, bool verify, int threads) {
  using namespace diffeomap;
  if (grid < 3 || grid > 8192) throw py::value_error("grid: " + std::to_string(grid) + " is outside [3, 8192]");
  if (density < 0 || density > 8192)
    throw py::value_error("density: " + std::to_string(density) + " is outside [0, 8192]");
  mapcompiler::CompileOptions co;
  try {
    co.method = mapcompiler::parse_method(method);
  } catch (const Error& e) {
    throw py::value_error(std::string("method: ") + e.what());
  }
  co.tabulate.grid_n = grid;
  co.tabulate.density_n = density;
  co.verify = verify;
  co.tabulate.threads = threads > 0 ? threads : mapcompiler::default_threads();
  const std::string in = fspath(env_path), out = fspath(out_path);
  std::vector<std::string> notes, warnings;
  formats::DmapFile m;
  std::size_t bytes = 0;
  {
    py::gil_scoped_release release;
    const formats::Environment env = mapcompiler::load_environment(in);
    warnings = env.warnings;
    m = mapcompiler::compile_environment(env, co, &notes);
    const std::string data = formats::serialize_dmap(m);
    bytes = data.size();
    formats::write_file_atomically(out, data);
  }
  int point = 0, edge = 0;
  for (const auto& s : m.steps) (formats::is_point_collapse(s.kind) ? point : edge)++;
  py::dict d;
  d["output"] = out;
  d["bytes"] = bytes;
  d["steps"] = m.steps.size();
  d["point_collapses"] = point;
  d["edge_collapses"] = edge;
  d["collapse_points"] = m.collapse_points.size();
  d["seconds"] = m.stats.compile_seconds;
  d["notes"] = notes;
  d["warnings"] = warnings;
  return d;
}

}  // namespace

PYBIND11_MODULE(_compiler, m) {
  m.doc() = "The Diffeomap map compiler (GPL through CGAL): environment -> .dmap";
  // Errors are diffeomap.Error, the class of diffeomap._core (imported, not redefined).
  static py::handle error = py::object(py::module_::import("diffeomap._core").attr("Error")).release();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const diffeomap::Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });
  m.def("compile", &compile, py::arg("env_path"), py::arg("out_path"), py::arg("grid") = 512,
        py::arg("method") = "auto", py::arg("density") = 0, py::arg("verify") = true, py::arg("threads") = 0,
        R"doc(Compiles an environment (.geojson, .json or .wkt) into a .dmap, as
`mapcompiler compile ENV -o OUT --grid GRID --method METHOD` does (written atomically).

grid: table nodes on the longer side of the bounding box (3..8192). method: the decomposition
method (auto, paper, ... as the CLI's --method). density: resampling cells on the longer side (0:
grid/2). verify: reject a map that fails the built-in contract check. threads: 0 = hardware (<= 8).
Returns a summary dict. Raises diffeomap.Error with the CLI's one-line message on a bad input.)doc");
}
