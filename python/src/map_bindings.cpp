// diffeomap.Map (see bindings.hpp): φ, φ⁻¹, Jacobians and free-space queries on numpy arrays.
#include <cmath>
#include <filesystem>
#include <limits>

#include "arrays.hpp"
#include "bindings.hpp"

namespace diffeomap::python {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<py::ssize_t> shape_for(const Points& p, std::vector<py::ssize_t> tail) {
  if (!p.single) tail.insert(tail.begin(), static_cast<py::ssize_t>(p.n));
  return tail;
}

/// Applies `f(point, out)` to every point with the GIL released; `width` doubles per point.
template <class F>
py::object per_point(const Points& p, std::vector<py::ssize_t> tail, F f) {
  std::size_t width = 1;
  for (auto t : tail) width *= static_cast<std::size_t>(t);
  DoubleArray out = new_doubles(shape_for(p, tail));
  double* o = out.mutable_data();
  const Point2* in = p.data();
  {
    py::gil_scoped_release release;
    for (std::size_t k = 0; k < p.n; ++k) f(in[k], o + width * k);
  }
  if (p.single && tail.empty()) return py::float_(o[0]);
  return std::move(out);
}

void put_point(const std::optional<Point2>& q, double* o) {
  o[0] = q ? q->x() : kNaN;
  o[1] = q ? q->y() : kNaN;
}

void put_matrix(const std::optional<Matrix2>& J, double* o) {  // row-major [[du/dx, du/dy], ...]
  for (int e = 0; e < 4; ++e) o[e] = J ? (*J)(e / 2, e % 2) : kNaN;
}

/// φ or φ⁻¹ of many points through the runtime's batch call (one call, GIL released).
template <class Batch>
py::object batch_points(const Points& p, Batch batch) {
  DoubleArray out = new_doubles(shape_for(p, {2}));
  {
    py::gil_scoped_release release;
    batch(runtime::Span<const Point2>(p.data(), p.n),
          runtime::Span<Point2>(reinterpret_cast<Point2*>(out.mutable_data()), p.n));
  }
  return std::move(out);
}

py::array bool_result(const Points& p, const std::vector<std::uint8_t>& v) {
  py::array_t<bool> out(shape_for(p, {}));
  bool* o = out.mutable_data();
  for (std::size_t k = 0; k < v.size(); ++k) o[k] = v[k] != 0;
  return std::move(out);
}

DoubleArray box_array(const Box2& b) {
  DoubleArray a = new_doubles({2, 2});
  double* d = a.mutable_data();
  d[0] = b.min.x(), d[1] = b.min.y(), d[2] = b.max.x(), d[3] = b.max.y();
  return a;
}

}  // namespace

MapHandle load_map(const std::string& path, double requalify_tol) {
  runtime::MapOptions o;
  o.requalify_tol = requalify_tol;
  MapHandle h;
  {
    py::gil_scoped_release release;
    h.map = runtime::Map::load(path, o);
  }
  std::error_code ec;
  const auto abs = std::filesystem::absolute(path, ec);
  h.path = ec ? path : abs.lexically_normal().string();
  return h;
}

void bind_map(py::module_& m) {
  using runtime::Map;
  py::class_<formats::GeoFrame>(m, "GeoFrame", R"doc(
The local metric frame of a geographic map: a WGS84 transverse Mercator projection centred on
the region (scale 1 on the origin's meridian); x east, y north, metres, (0, 0) at `origin`.
Every position of such a map (phi's domain, obstacles, the search) is in this frame.)doc")
      .def_property_readonly("origin",
                             [](const formats::GeoFrame& g) { return py::make_tuple(g.origin().lon_deg, g.origin().lat_deg); },
                             "(lon, lat) of the local origin, degrees.")
      .def_property_readonly("projection", [](const formats::GeoFrame& g) { return formats::to_string(g.projection()); },
                             "\"transverse_mercator\".")
      .def("to_local",
           [](const formats::GeoFrame& g, const py::object& lonlat) {
             return per_point(as_points(lonlat, "lonlat"), {2}, [&g](const Point2& p, double* o) {
               const Point2 q = g.to_local({p.x(), p.y()});
               o[0] = q.x(), o[1] = q.y();
             });
           },
           py::arg("lonlat"), "[lon, lat] degrees, (N, 2) or (2,) -> local metres, same shape.")
      .def("to_lonlat",
           [](const formats::GeoFrame& g, const py::object& points) {
             return per_point(as_points(points, "points"), {2}, [&g](const Point2& p, double* o) {
               const formats::LonLat q = g.to_lonlat(p);
               o[0] = q.lon_deg, o[1] = q.lat_deg;
             });
           },
           py::arg("points"), "Local metres, (N, 2) or (2,) -> [lon, lat] degrees, same shape.")
      .def("__repr__", [](const formats::GeoFrame& g) {
        return "<diffeomap.GeoFrame transverse_mercator at " + formats::format_lonlat(g.origin()) + ">";
      });
  py::class_<MapHandle>(m, "Map", R"doc(
A compiled transformation map (.dmap) loaded for lookups of phi : F -> Q^ and its inverse.

Points are in the map's length unit (km for the samples), in the environment's frame (x east,
y north). Every lookup takes one point (shape (2,)) or many (any array-like of shape (N, 2),
converted to float64; non-contiguous and read-only arrays are fine) and returns NaN where the
point is outside the function's domain. Batch calls release the GIL. The object is immutable:
several threads may query it at once.)doc")
      .def_static("load", &load_map, py::arg("path"), py::arg("requalify_tol") = runtime::MapOptions{}.requalify_tol,
                  R"doc(Loads and validates a .dmap file.

requalify_tol: table cells whose bilinear value misses the exact one by at most this times
diam(Q) are served from the table (runtime::MapOptions; 0 = exact in every flagged cell).
Raises diffeomap.Error with a one-line message "PATH: problem" on any defect.)doc")
      .def_readonly("path", &MapHandle::path, "Absolute path of the .dmap file.")
      .def_property_readonly("fingerprint", [](const MapHandle& h) { return h.map->fingerprint(); },
                             "The map's identifier (stored in checkpoints).")
      .def("phi",
           [](const MapHandle& h, const py::object& points) {
             const Points p = as_points(points, "points");
             return batch_points(p, [&](auto in, auto out) { h.map->phi(in, out); });
           },
           py::arg("points"), "phi(p) (table, exact fallback): (N, 2) or (2,) in Q^; NaN where p is not in F.")
      .def("phi_inv",
           [](const MapHandle& h, const py::object& points) {
             const Points p = as_points(points, "points");
             return batch_points(p, [&](auto in, auto out) { h.map->phi_inv(in, out); });
           },
           py::arg("points"), "phi^-1(q): (N, 2) or (2,) in F; NaN where q is outside Q^ (or a collapse point).")
      .def("jacobian",
           [](const MapHandle& h, const py::object& points) {
             return per_point(as_points(points, "points"), {2, 2},
                              [&](const Point2& x, double* o) { put_matrix(h.map->jacobian(x), o); });
           },
           py::arg("points"), "J_phi(p) = [[du/dx, du/dy], [dv/dx, dv/dy]]: (N, 2, 2) or (2, 2); NaN where p is not in F.")
      .def("det_jacobian_inv",
           [](const MapHandle& h, const py::object& points) {
             return per_point(as_points(points, "points"), {}, [&](const Point2& q, double* o) {
               const auto d = h.map->det_jacobian_inv(q);
               *o = d ? *d : kNaN;
             });
           },
           py::arg("points"), "|det J_phi^-1(q)|: (N,) or a float; NaN where q is outside Q^.")
      .def("phi_exact",
           [](const MapHandle& h, const py::object& points) {
             return per_point(as_points(points, "points"), {2},
                              [&](const Point2& x, double* o) { put_point(h.map->phi_exact(x), o); });
           },
           py::arg("points"), "phi(p) by the exact chain of elementary maps; NaN where p is not in F.")
      .def("phi_inv_exact",
           [](const MapHandle& h, const py::object& points) {
             return per_point(as_points(points, "points"), {2},
                              [&](const Point2& q, double* o) { put_point(h.map->phi_inv_exact(q), o); });
           },
           py::arg("points"), "phi^-1(q) by the exact chain; NaN where q is outside conv(Q) or on a collapse point.")
      .def("jacobian_exact",
           [](const MapHandle& h, const py::object& points) {
             return per_point(as_points(points, "points"), {2, 2},
                              [&](const Point2& x, double* o) { put_matrix(h.map->jacobian_exact(x), o); });
           },
           py::arg("points"), "J_phi(p) by the chain rule over the elementary maps; NaN where p is not in F.")
      .def("det_jacobian_inv_exact",
           [](const MapHandle& h, const py::object& points) {
             return per_point(as_points(points, "points"), {}, [&](const Point2& q, double* o) {
               const auto d = h.map->det_jacobian_inv_exact(q);
               *o = d ? *d : kNaN;
             });
           },
           py::arg("points"), "|det J_phi^-1(q)| by the exact chain (runtime::Map::det_jacobian_inv_exact); NaN where q is outside Q^, on a collapse point or where it is not finite.")
      .def("contains",
           [](const MapHandle& h, const py::object& points) -> py::object {
             const Points p = as_points(points, "points");
             std::vector<std::uint8_t> v(p.n);
             {
               py::gil_scoped_release release;
               for (std::size_t k = 0; k < p.n; ++k) v[k] = h.map->free_space().contains(p.data()[k]);
             }
             if (p.single) return py::bool_(v[0] != 0);
             return bool_result(p, v);
           },
           py::arg("points"), "True where p is in the free space F (inside Q, outside every obstacle).")
      .def("clearance",
           [](const MapHandle& h, const py::object& points) {
             return per_point(as_points(points, "points"), {},
                              [&](const Point2& x, double* o) { *o = h.map->free_space().clearance(x); });
           },
           py::arg("points"), "Distance from p to the boundary of F (region and obstacle edges), map unit.")
      .def("segment_clearance",
           [](const MapHandle& h, const py::object& a, const py::object& b) {
             const Points pa = as_points(a, "a"), pb = as_points(b, "b");
             if (pa.n != pb.n || pa.single != pb.single)
               throw py::value_error("b: expected as many points as a (" + std::to_string(pa.n) + "), got " +
                                     std::to_string(pb.n));
             const Point2* bb = pb.data();
             const Point2* aa = pa.data();
             return per_point(pa, {}, [&](const Point2& x, double* o) {
               *o = h.map->free_space().segment_clearance(x, bb[&x - aa]);
             });
           },
           py::arg("a"), py::arg("b"),
           "Smallest distance between each segment a[k] -> b[k] and the boundary of F (0 when they meet).")
      .def_property_readonly("region", [](const MapHandle& h) { return ring_to_array(h.map->file().region); },
                             "Q as an (M, 2) array (counter-clockwise, open ring), map unit.")
      .def_property_readonly("hull", [](const MapHandle& h) { return ring_to_array(h.map->file().hull); },
                             "conv(Q), the closure of Q^ = phi(F), as an (M, 2) array.")
      .def_property_readonly("obstacles", [](const MapHandle& h) { return rings_to_list(h.map->file().obstacles); },
                             "The obstacle polygons, a list of (M_i, 2) arrays (counter-clockwise).")
      .def_property_readonly("collapse_points",
                             [](const MapHandle& h) { return ring_to_array(h.map->file().collapse_points); },
                             "K, the points obstacles collapse to in Q^, as a (K, 2) array.")
      .def_property_readonly("box", [](const MapHandle& h) { return box_array(h.map->free_space().box()); },
                             "Bounding box of Q: [[xmin, ymin], [xmax, ymax]].")
      .def_property_readonly("image_box", [](const MapHandle& h) { return box_array(h.map->image_box()); },
                             "Bounding box of Q^: [[umin, vmin], [umax, vmax]].")
      .def_property_readonly("free_area", [](const MapHandle& h) { return h.map->free_space().area(); },
                             "Area of F, unit^2.")
      .def_property_readonly("exact_cell_fraction", [](const MapHandle& h) { return h.map->exact_cell_fraction(); },
                             "Share of phi-table cells evaluated by the exact chain, 0..1.")
      .def_property_readonly(
          "geo", [](const MapHandle& h) -> py::object {
            if (!h.map->geo()) return py::none();
            return py::cast(*h.map->geo());
          },
          "The map's GeoFrame (to_local / to_lonlat) when it was compiled from a lon/lat environment, else None.")
      .def("__repr__", [](const MapHandle& h) { return "<diffeomap.Map " + h.path + ">"; });
}

}  // namespace diffeomap::python
