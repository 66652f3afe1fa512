// diffeomap.Swarm (see bindings.hpp): the cooperative search from Python, with read-only numpy
// views of the UAV states and probability maps, Python sensor callbacks and checkpoints.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <cstring>
#include <functional>
#include <map>
#include <sstream>

#include "arrays.hpp"
#include "bindings.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/scenario/scenario_search.hpp"

namespace diffeomap::python {

namespace {

namespace rt = runtime;

/// diffeomap.Swarm: either a scenario's run (ScenarioSearch: true sensor, sensing stream) or a
/// swarm built from keyword parameters (built-in simulated sensor on `targets`).
struct SwarmHandle {
  MapHandle map;
  std::unique_ptr<diffeomap::scenario::ScenarioSearch> run;  // from_scenario
  std::unique_ptr<rt::Swarm> own;           // keyword parameters
  std::vector<Point2> targets;              // keyword swarms: targets of the built-in sensor

  rt::Swarm& swarm() { return run ? run->swarm() : *own; }
};

MapHandle map_of(const py::object& map) {
  if (py::isinstance<MapHandle>(map)) return map.cast<MapHandle>();
  if (py::isinstance<py::str>(map) || py::hasattr(map, "__fspath__"))
    return load_map(py::str(py::module_::import("os").attr("fspath")(map)).cast<std::string>(),
                    rt::MapOptions{}.requalify_tol);
  throw py::type_error("map: expected a diffeomap.Map or the path of a .dmap file");
}

std::vector<Point2> points_of(const py::object& obj, const char* name) {
  if (obj.is_none()) return {};
  py::array a = py::module_::import("numpy").attr("asarray")(obj);
  if (a.size() == 0) return {};
  const Points p = as_points(obj, name);
  return std::vector<Point2>(p.data(), p.data() + p.n);
}

// ---- keyword parameters: one setter per name ----

using Setter = std::function<void(rt::SwarmParams&, const py::handle&)>;

template <class T>
Setter field(T rt::SwarmParams::*member) {
  return [member](rt::SwarmParams& p, const py::handle& v) { p.*member = v.cast<T>(); };
}
template <class S, class T>
Setter nested(S rt::SwarmParams::*outer, T S::*member) {
  return [outer, member](rt::SwarmParams& p, const py::handle& v) { (p.*outer).*member = v.cast<T>(); };
}

// A keyword in degrees (as scenario files have them) for a parameter held in radians.
template <class S>
Setter degrees(S rt::SwarmParams::*outer, double S::*member_rad) {
  return [outer, member_rad](rt::SwarmParams& p, const py::handle& v) {
    (p.*outer).*member_rad = v.cast<double>() * diffeomap::kPi / 180.0;
  };
}

const std::map<std::string, Setter>& setters() {
  static const std::map<std::string, Setter> s = {
      {"cell_size", field(&rt::SwarmParams::cell_size)},
      {"density_side", field(&rt::SwarmParams::density_side)},
      {"comm_range", field(&rt::SwarmParams::comm_range)},
      {"sigma", field(&rt::SwarmParams::sigma)},
      {"stop_tolerance", nested(&rt::SwarmParams::stage, &rt::StageSwitchOptions::stop_tolerance)},
      {"stop_steps", nested(&rt::SwarmParams::stage, &rt::StageSwitchOptions::stop_steps)},
      {"seed", field(&rt::SwarmParams::seed)},
      {"gain", nested(&rt::SwarmParams::control, &rt::ControlParams::gain)},
      {"dt_s", nested(&rt::SwarmParams::control, &rt::ControlParams::dt_s)},
      {"v_max", nested(&rt::SwarmParams::control, &rt::ControlParams::v_max)},
      {"max_turn_deg", degrees(&rt::SwarmParams::control, &rt::ControlParams::max_turn_rad)},
      {"clearance", nested(&rt::SwarmParams::control, &rt::ControlParams::clearance)},
      {"height", nested(&rt::SwarmParams::sensor, &rt::SensorParams::height)},
      {"alpha_deg", degrees(&rt::SwarmParams::sensor, &rt::SensorParams::alpha_rad)},
      {"beta_deg", degrees(&rt::SwarmParams::sensor, &rt::SensorParams::beta_rad)},
      {"gamma_deg", degrees(&rt::SwarmParams::sensor, &rt::SensorParams::gamma_rad)},
      {"p0", nested(&rt::SwarmParams::sensor, &rt::SensorParams::p0)},
      {"false_alarm", nested(&rt::SwarmParams::sensor, &rt::SensorParams::false_alarm)},
      {"lambda_", nested(&rt::SwarmParams::sensor, &rt::SensorParams::lambda)},
      {"p_max", nested(&rt::SwarmParams::sensor, &rt::SensorParams::p_max)},
      {"confirm_looks", nested(&rt::SwarmParams::probability_map, &rt::MapParams::confirm_looks)},
      {"found_clear_radius", nested(&rt::SwarmParams::probability_map, &rt::MapParams::found_clear_radius)},
      {"drift",
       [](rt::SwarmParams& p, const py::handle& v) {
         const auto d = v.cast<std::vector<double>>();
         if (d.size() != 2) throw py::value_error("drift: expected (vx, vy), unit/s");
         p.motion.drift = diffeomap::Vector2(d[0], d[1]);
       }},
      {"diffusion", nested(&rt::SwarmParams::motion, &rt::MotionParams::diffusion)},
      {"predict", nested(&rt::SwarmParams::prediction, &rt::PredictionOptions::on)},
      {"predict_every", nested(&rt::SwarmParams::prediction, &rt::PredictionOptions::every_steps)},
  };
  return s;
}

std::unique_ptr<SwarmHandle> make_keyword(const py::object& map, const py::object& positions,
                                          const py::object& headings, const py::object& means,
                                          const py::object& targets, const py::kwargs& kwargs) {
  auto h = std::make_unique<SwarmHandle>();
  h->map = map_of(map);
  rt::SwarmParams p;
  for (const auto& kv : kwargs) {
    const std::string key = py::str(kv.first).cast<std::string>();
    const auto it = setters().find(key);
    if (it == setters().end()) {
      // Keywords renamed when lengths stopped claiming km (CHANGELOG.md, 2026-12-25).
      static const std::map<std::string, std::string> renamed = {
          {"cell_km", "cell_size"}, {"comm_range_km", "comm_range"}, {"sigma_km", "sigma"},
          {"stop_tolerance_km", "stop_tolerance"}, {"v_max_km_s", "v_max"}, {"clearance_km", "clearance"},
          {"height_km", "height"}, {"found_clear_radius_km", "found_clear_radius"}};
      const auto r = renamed.find(key);
      if (r != renamed.end())
        throw py::type_error("Swarm: parameter '" + key + "' was renamed '" + r->second +
                             "' (lengths are in the map's unit; CHANGELOG.md)");
      throw py::type_error("Swarm: unknown parameter '" + key + "'");
    }
    try {
      it->second(p, kv.second);
    } catch (const py::cast_error&) {
      throw py::type_error(key + ": expected a number, got " + py::str(py::type::of(kv.second)).cast<std::string>());
    }
  }
  p.target_means = points_of(means, "means");
  h->targets = points_of(targets, "targets");
  const std::vector<Point2> pos = points_of(positions, "positions");
  std::vector<double> head(pos.size(), 0.0);
  if (!headings.is_none()) {
    const DoubleArray a = as_doubles(headings, "headings");
    if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != pos.size())
      throw py::value_error("headings: expected shape (" + std::to_string(pos.size()) + ",)");
    std::memcpy(head.data(), a.data(), sizeof(double) * pos.size());
  }
  std::vector<rt::UavState> uavs(pos.size());
  for (std::size_t i = 0; i < pos.size(); ++i) {
    uavs[i].position = pos[i];
    uavs[i].heading_rad = head[i];
  }
  // The runtime checks what the swarm is given (diffeomap.Error, a ValueError, naming the value).
  py::gil_scoped_release release;
  h->own = std::make_unique<rt::Swarm>(h->map.map, p, std::move(uavs));
  return h;
}

std::unique_ptr<SwarmHandle> make_scenario(const std::string& path, const py::object& map, std::uint64_t seed) {
  auto h = std::make_unique<SwarmHandle>();
  h->map = map_of(map);
  std::optional<formats::Scenario> s;
  {
    py::gil_scoped_release release;
    s = formats::read_scenario(path);
  }
  // Python's warnings module, so that filters and pytest see them.
  for (const auto& w : s->warnings)
    if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 1) < 0) throw py::error_already_set();
  py::gil_scoped_release release;
  h->run = std::make_unique<diffeomap::scenario::ScenarioSearch>(*s, h->map.map, seed);
  return h;
}

// ---- views: numpy arrays over the swarm's own storage, read-only, kept alive by the swarm ----

py::array readonly(py::array a) {
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

template <class T>
py::array vector_view(const std::vector<T>& v, const rt::CellGrid& g, const py::object& owner) {
  return readonly(py::array_t<T>({g.ny, g.nx}, {sizeof(T) * g.nx, sizeof(T)}, v.data(), owner));
}

int checked_uav(SwarmHandle& h, int i) {
  const int n = h.swarm().size();
  if (i < 0) i += n;
  if (i < 0 || i >= n) throw py::index_error("uav: " + std::to_string(i) + " is outside [0, " + std::to_string(n) + ")");
  return i;
}

/// A method (self, uav) returning a read-only grid view of one of UAV uav's per-cell vectors.
template <class Get>
auto map_view(Get get) {
  return [get](py::object self, int uav) {
    SwarmHandle& h = self.cast<SwarmHandle&>();
    return vector_view(get(h.swarm().probability_map(checked_uav(h, uav))), h.swarm().search_grid().grid, self);
  };
}

py::dict report_dict(const rt::StepReport& r) {
  py::list declared;
  for (const rt::Declaration& d : r.declared) {
    py::dict e;
    e["step"] = d.step, e["uav"] = d.uav, e["cell"] = d.cell;
    e["position"] = py::make_tuple(d.position.x(), d.position.y());
    declared.append(e);
  }
  const py::ssize_t n = static_cast<py::ssize_t>(r.moves.size());
  DoubleArray moves = new_doubles({n, 2, 2});
  double* m = moves.mutable_data();
  py::list safety;
  for (py::ssize_t i = 0; i < n; ++i) {
    const Segment2& s = r.moves[i];
    m[4 * i] = s.a.x(), m[4 * i + 1] = s.a.y(), m[4 * i + 2] = s.b.x(), m[4 * i + 3] = s.b.y();
    safety.append(static_cast<int>(r.safety[i]));
  }
  py::dict d;
  d["step"] = r.step;
  d["declared"] = declared;
  d["neighbours"] = py::array_t<int>(r.neighbours.size(), r.neighbours.data());
  d["moves"] = moves;
  d["safety"] = safety;
  return d;
}

/// The outcomes of a Python sensor callback for every UAV, on the cells it sees now (all callbacks
/// run before the step, so an exception raised by one leaves the swarm untouched).
std::vector<std::vector<std::uint8_t>> callback_outcomes(SwarmHandle& h, const py::function& sensor) {
  rt::Swarm& s = h.swarm();
  std::vector<std::vector<std::uint8_t>> outcomes(s.size());
  for (int i = 0; i < s.size(); ++i) {
    const std::vector<rt::FovCell> view = s.view(i);
    py::array_t<std::int32_t> cells(view.size());
    py::array_t<double> p(view.size());
    for (std::size_t k = 0; k < view.size(); ++k) cells.mutable_data()[k] = view[k].cell, p.mutable_data()[k] = view[k].p_detect;
    const py::object r = sensor(i, cells, p);
    py::array a = py::module_::import("numpy").attr("asarray")(r);
    const char kind = a.dtype().kind();
    if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f')
      throw py::type_error("sensor: must return booleans or 0/1 per cell, got dtype " + py::str(a.dtype()).cast<std::string>());
    if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != view.size())
      throw py::value_error("sensor: UAV " + std::to_string(i) + " sees " + std::to_string(view.size()) +
                            " cells, the callback returned shape " + py::str(a.attr("shape")).cast<std::string>());
    const auto b = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(
        a.attr("astype")("bool"));
    outcomes[i].assign(b.data(), b.data() + view.size());
  }
  return outcomes;
}

/// The desired velocities of step(velocities=...): (N, 2) unit/s (the runtime refuses non-finite ones).
std::vector<Vector2> desired_velocities(SwarmHandle& h, const py::object& velocities) {
  const int n = h.swarm().size();
  const DoubleArray a = as_doubles(velocities, "velocities");
  if (a.ndim() != 2 || a.shape(0) != n || a.shape(1) != 2)
    throw py::value_error("velocities: expected shape (" + std::to_string(n) + ", 2), got " +
                          py::str(py::module_::import("numpy").attr("shape")(velocities)).cast<std::string>());
  std::vector<Vector2> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    v[i] = Vector2(a.at(i, 0), a.at(i, 1));  // finite: the runtime checks
  }
  return v;
}

/// One step: detections from the built-in sensor or a Python callback, motion from the Lloyd
/// control or from the caller's desired velocities.
rt::StepReport step(SwarmHandle& h, const py::object& sensor, const py::object& velocities) {
  std::vector<std::vector<std::uint8_t>> outcomes;
  if (!sensor.is_none()) outcomes = callback_outcomes(h, sensor.cast<py::function>());
  std::vector<Vector2> desired;
  if (!velocities.is_none()) desired = desired_velocities(h, velocities);
  py::gil_scoped_release release;
  rt::Swarm& s = h.swarm();
  const rt::StepOptions options{desired};  // empty: the swarm's own control
  if (!sensor.is_none()) {
    // The callback's outcomes were drawn for the cells view(i) returns now (callback_outcomes).
    const rt::Sensor given = [&](int i, auto, auto out) {
      std::copy(outcomes[i].begin(), outcomes[i].end(), out.begin());
    };
    return h.run ? h.run->step(given, options) : s.step(given, options);  // a scenario's truth moves on
  }
  return h.run ? h.run->step(options) : s.step(s.cell_centre_sensor(h.targets), options);
}

// ---- checkpoints: the runtime's own (Swarm::save / ScenarioSearch::save), extras included ----

/// The magic of the Python-only container of earlier versions (its own layout, host-endian).
constexpr char kOldPythonMagic[8] = {'D', 'M', 'P', 'Y', 'S', 'W', '0', '1'};

py::bytes checkpoint(SwarmHandle& h) {
  std::ostringstream out;
  if (h.run) {
    h.run->save(out);
  } else {
    rt::RunExtras extras;
    extras.kind = rt::RunExtras::Kind::simulated;
    extras.targets = h.targets;
    h.swarm().save(out, extras);
  }
  return py::bytes(out.str());
}

std::unique_ptr<SwarmHandle> restore(const py::object& map, const py::bytes& data) {
  auto h = std::make_unique<SwarmHandle>();
  h->map = map_of(map);
  const std::string s = data;
  if (s.size() >= 8 && std::equal(s.begin(), s.begin() + 8, kOldPythonMagic))
    throw Error("checkpoint: byte 0: an old diffeomap.Swarm checkpoint (DMPYSW01), which this version no longer "
                "reads: it reads the runtime's versioned checkpoints (Swarm.checkpoint() of this version)");
  std::istringstream in(s);
  rt::RunExtras extras;
  rt::Swarm swarm = rt::Swarm::restore(h->map.map, in, &extras);
  if (in.peek() != std::char_traits<char>::eof())  // the bytes are one checkpoint, not a stream of them
    throw Error("checkpoint: byte " + std::to_string(static_cast<long long>(in.tellg())) + ": trailing bytes after the checkpoint");
  if (extras.kind == rt::RunExtras::Kind::scenario) {
    h->run = std::make_unique<diffeomap::scenario::ScenarioSearch>(diffeomap::scenario::ScenarioSearch::from_checkpoint(std::move(swarm), extras));
  } else {
    h->targets = std::move(extras.targets);
    h->own = std::make_unique<rt::Swarm>(std::move(swarm));
  }
  return h;
}

}  // namespace

void bind_swarm(py::module_& m) {
  py::class_<SwarmHandle>(m, "Swarm", R"doc(
A swarm of UAVs running the cooperative search on a Map (runtime::Swarm).

Units: the map's length unit (km for the samples), seconds, radians. Build it from a scenario
(Swarm.from_scenario, which reproduces `searchsim run SCENARIO --seed S` step for step) or from
keyword parameters (Swarm(map, positions, ...)). Not thread-safe; the Map may be shared.)doc")
      .def(py::init(&make_keyword), py::arg("map"), py::arg("positions"), py::arg("headings") = py::none(),
           py::arg("means") = py::none(), py::arg("targets") = py::none(),
           R"doc(A swarm from keyword parameters.

map: a diffeomap.Map or a .dmap path. positions: (N, 2) start positions in F. headings: (N,)
radians from +x (default 0). means: (K, 2) expected target positions mu_k of the prior (eq. 38).
targets: (T, 2) true target positions seen by the built-in simulated sensor of step().
Other keywords (runtime::SwarmParams): cell_size, density_side, comm_range, sigma,
stop_tolerance, stop_steps, seed, gain (1/s), dt_s, v_max, max_turn_deg, clearance,
height, alpha_deg, beta_deg, gamma_deg, p0, false_alarm, lambda_ (1/unit^2), p_max,
confirm_looks, found_clear_radius; for targets that move, drift ((vx, vy), unit/s), diffusion
(unit^2/s), predict (bool) and predict_every (steps). An unknown keyword raises TypeError.)doc")
      .def_static("from_scenario",
                  [](const py::object& path, const py::object& map, std::uint64_t seed) {
                    const std::string p = py::str(py::module_::import("os").attr("fspath")(path));
                    return make_scenario(p, map, seed);
                  },
                  py::arg("path"), py::arg("map"), py::arg("seed") = 1,
                  R"doc(The coverage search of a scenario file, exactly as `searchsim run PATH --seed SEED`
runs it (same truth, parameters, sensor and random streams: the same poses at every step).
map: a diffeomap.Map or a .dmap path. Raises diffeomap.Error for a bad scenario.)doc")
      .def_static("restore", &restore, py::arg("map"), py::arg("data"),
                  "Rebuilds a swarm from checkpoint() bytes on the same map; it continues bit for bit. "
                  "Raises diffeomap.Error when the bytes are damaged or were saved on another map.")
      .def("checkpoint", &checkpoint, "The whole search state as bytes (restore() reads them).")
      .def(
          "step",
          [](SwarmHandle& h, const py::object& sensor, const py::object& velocities) {
            return report_dict(step(h, sensor, velocities));
          },
          py::arg("sensor") = py::none(), py::arg("velocities") = py::none(),
          R"doc(One step: sensing, fusion, the Lloyd step and the control law (speed and turn
limits, safety step). Without `sensor` the built-in sensor reports detections (a scenario's true
sensor, or P(D|Z) on `targets` for a keyword swarm). With `sensor`, a callable
sensor(uav, cells, p_detect) -> (n,) booleans is called for every UAV first, with the cells it
sees (int32 storage indices of the probability grid) and their P(D|Z); an exception it raises
propagates and leaves the swarm unchanged. With `velocities`, an (N, 2) array of desired
velocities (map frame, unit/s), the caller flies the UAVs instead of the Lloyd control: each goes
through the speed limit v_max, the turn limit theta_max and the safety step, so no input leaves F
(runtime::Swarm::step with StepOptions::velocities; stages are not switched). Returns {"step", "declared" (list of {"step", "uav",
"cell", "position"}), "neighbours" (N,), "moves" (N, 2, 2) segments flown, "safety" (N,)}.)doc")
      .def("view",
           [](SwarmHandle& h, int uav) {
             const auto v = h.swarm().view(checked_uav(h, uav));
             py::array_t<std::int32_t> cells(v.size());
             py::array_t<double> p(v.size());
             for (std::size_t k = 0; k < v.size(); ++k) cells.mutable_data()[k] = v[k].cell, p.mutable_data()[k] = v[k].p_detect;
             return py::make_tuple(cells, p);
           },
           py::arg("uav"), "(cells, p_detect): the cells UAV `uav` sees now and their P(D|Z).")
      .def_property_readonly("size", [](SwarmHandle& h) { return h.swarm().size(); }, "Number of UAVs.")
      .def("__len__", [](SwarmHandle& h) { return h.swarm().size(); })
      .def_property_readonly("steps", [](SwarmHandle& h) { return h.swarm().steps(); }, "Steps done so far.")
      .def_readonly("map", &SwarmHandle::map, "The diffeomap.Map the swarm runs on.")
      .def_property_readonly(
          "positions",
          [](py::object self) {
            const auto& u = self.cast<SwarmHandle&>().swarm().uavs();
            return readonly(py::array_t<double>({static_cast<py::ssize_t>(u.size()), py::ssize_t{2}},
                                                {static_cast<py::ssize_t>(sizeof(rt::UavState)), py::ssize_t{8}},
                                                u[0].position.data(), self));
          },
          "UAV positions p_i, (N, 2), map unit: a read-only view of the swarm's state (no copy).")
      .def_property_readonly(
          "headings",
          [](py::object self) {
            const auto& u = self.cast<SwarmHandle&>().swarm().uavs();
            return readonly(py::array_t<double>({static_cast<py::ssize_t>(u.size())},
                                                {static_cast<py::ssize_t>(sizeof(rt::UavState))},
                                                &u[0].heading_rad, self));
          },
          "UAV headings theta_i, (N,), radians from +x: a read-only view (no copy).")
      .def_property_readonly("stages",
                             [](SwarmHandle& h) {
                               std::vector<int> s;
                               for (const auto& u : h.swarm().uavs()) s.push_back(static_cast<int>(u.stage));
                               return s;
                             },
                             "Search stage of every UAV (1 = T1, 2 = T2; a copy).")
      .def("probability", map_view([](const rt::ProbabilityMap& m) -> auto& { return m.tp(); }), py::arg("uav"),
           "UAV `uav`'s target probability TP per cell, (ny, nx) float64, row j at y = origin_y + (j + 1/2) "
           "cell: a read-only view that follows the swarm (no copy).")
      .def("density", map_view([](const rt::ProbabilityMap& m) -> auto& { return m.density(); }), py::arg("uav"),
           "UAV `uav`'s density gamma (eq. 8), (ny, nx) float32, read-only view.")
      .def("flags", map_view([](const rt::ProbabilityMap& m) -> auto& { return m.flags(); }), py::arg("uav"),
           "UAV `uav`'s cell flags (1 observed, 2 found, 4 cleared, 8 touched), (ny, nx) uint8 view.")
      .def_property_readonly("blocked",
                             [](py::object self) {
                               const auto& g = self.cast<SwarmHandle&>().swarm().search_grid();
                               return vector_view(g.blocked, g.grid, self);
                             },
                             "Per cell, 1 when its centre is not in F (never searched), (ny, nx) uint8 view.")
      .def_property_readonly("grid",
                             [](SwarmHandle& h) {
                               const auto& g = h.swarm().search_grid().grid;
                               py::dict d;
                               d["origin"] = py::make_tuple(g.origin.x(), g.origin.y());
                               d["cell"] = py::make_tuple(g.dx, g.dy);
                               d["shape"] = py::make_tuple(g.ny, g.nx);
                               return d;
                             },
                             "The probability grid: origin (lower-left corner), cell size (dx, dy), shape (ny, nx).")
      .def_property_readonly("declarations",
                             [](SwarmHandle& h) {
                               py::list l;
                               for (const auto& d : h.swarm().declarations())
                                 l.append(py::make_tuple(d.step, d.uav, d.cell, d.position.x(), d.position.y()));
                               return l;
                             },
                             "Every declaration so far: (step, uav, cell, x, y).")
      .def_property_readonly("targets",
                             [](SwarmHandle& h) {
                               const auto& t = h.run ? h.run->truth().targets : h.targets;
                               return ring_to_array(t);
                             },
                             "True target positions of the built-in sensor, (T, 2) (a copy).")
      .def_property_readonly("target_cells",
                             [](SwarmHandle& h) {
                               std::vector<int> c;
                               const auto& g = h.swarm().search_grid().grid;
                               for (const Point2& t : h.run ? h.run->truth().targets : h.targets) {
                                 const auto k = g.cell_of(t);
                                 c.push_back(k ? *k : -1);
                               }
                               return c;
                             },
                             "Probability-grid cell of every true target (-1 outside the grid).")
      .def_property_readonly("params",
                             [](SwarmHandle& h) {
                               const rt::SwarmParams& p = h.swarm().params();
                               py::dict d;
                               d["dt_s"] = p.control.dt_s, d["v_max"] = p.control.v_max;
                               d["max_turn_deg"] = p.control.max_turn_rad * 180.0 / diffeomap::kPi, d["gain"] = p.control.gain;
                               d["clearance"] = p.control.clearance, d["cell_size"] = p.cell_size;
                               d["comm_range"] = p.comm_range, d["p_max"] = p.sensor.p_max;
                               d["seed"] = p.seed;
                               return d;
                             },
                             "The main search parameters (a copy).")
      .def(py::pickle(
          [](SwarmHandle& h) {
            return py::make_tuple(h.map.path, h.map.map->fingerprint(), checkpoint(h));
          },
          [](const py::tuple& t) {
            if (t.size() != 3) throw Error("pickle: not a diffeomap.Swarm state");
            const std::string path = t[0].cast<std::string>(), fp = t[1].cast<std::string>();
            const MapHandle map = load_map(path, rt::MapOptions{}.requalify_tol);
            if (map.map->fingerprint() != fp)
              throw Error(path + ": the map changed since the swarm was pickled (fingerprint " + fp + ", now " +
                          map.map->fingerprint() + ")");
            return restore(py::cast(map), t[2].cast<py::bytes>());
          }));
}

}  // namespace diffeomap::python
