// Scenario files (docs/scenarios.md): nlohmann-json, one-line errors naming file and JSON path.
#include "diffeomap/formats/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/text.hpp"
#include "json_text.hpp"

namespace diffeomap::formats {

const char* to_string(TargetTruth v) { return v == TargetTruth::mean ? "mean" : "sampled"; }
const char* to_string(TargetPrior v) { return v == TargetPrior::paper ? "paper" : "mass"; }
const char* to_string(FovFrame v) { return v == FovFrame::rotated ? "rotated" : "axis"; }
const char* to_string(MapUpdate v) { return v == MapUpdate::cell ? "cell" : "fov"; }
Vector2 TargetMotion::mean_drift(std::size_t targets) const {
  if (drift.size() <= 1 || targets == 0) return drift.empty() ? Vector2(0.0, 0.0) : drift[0];
  Vector2 sum(0.0, 0.0);
  for (std::size_t k = 0; k < targets && k < drift.size(); ++k) sum += drift[k];
  return sum / static_cast<double>(std::min(targets, drift.size()));
}

const char* to_string(CoveragePreset v) {
  switch (v) {
    case CoveragePreset::paper: return "paper";
    case CoveragePreset::paper_min: return "paper-min";
    case CoveragePreset::engineered: break;
  }
  return "engineered";
}

namespace {

using nlohmann::json;
constexpr double kDeg = kPi / 180.0;

/// A JSON object being read, with its path for messages. Tracks which members were read so that
/// unknown (misspelt) members can be rejected.
class Node {
 public:
  Node(const json& j, std::string file, std::string where)
      : j_(j), file_(std::move(file)), where_(std::move(where)) {
    if (!j_.is_object()) fail("", "must be an object");
  }

  [[noreturn]] void fail(const std::string& member, const std::string& problem) const {
    throw Error(file_ + ": " + at(member) + ": " + problem);
  }

  std::string at(const std::string& member) const {
    if (member.empty()) return where_.empty() ? std::string("(top level)") : where_;
    return where_.empty() ? member : where_ + "." + member;
  }

  bool has(const std::string& member) const { return j_.contains(member); }

  const json& get(const std::string& member) {
    seen_.insert(member);
    auto it = j_.find(member);
    if (it == j_.end()) fail(member, "missing");
    return *it;
  }

  Node child(const std::string& member) {
    const json& c = get(member);
    if (!c.is_object()) fail(member, "must be an object");
    return Node(c, file_, at(member));
  }

  double number(const std::string& member) {
    const json& v = get(member);
    if (!v.is_number()) fail(member, "must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(member, "must be finite");
    return d;
  }

  /// A number with an open/closed interval check; the message names the interval.
  double number_in(const std::string& member, double lo, bool lo_closed, double hi, bool hi_closed) {
    const double d = number(member);
    const bool ok_lo = lo_closed ? d >= lo : d > lo;
    const bool ok_hi = hi_closed ? d <= hi : d < hi;
    if (!ok_lo || !ok_hi) {
      std::ostringstream os;
      os << "must be in " << (lo_closed ? "[" : "(") << fmt(lo) << "," << fmt(hi)
         << (hi_closed ? "]" : ")");
      fail(member, os.str());
    }
    return d;
  }

  double positive(const std::string& member) {
    const double d = number(member);
    if (!(d > 0.0)) fail(member, "must be > 0");
    return d;
  }

  double non_negative(const std::string& member) {
    const double d = number(member);
    if (!(d >= 0.0)) fail(member, "must be >= 0");
    return d;
  }

  int integer_in(const std::string& member, int lo, int hi) {
    const json& v = get(member);
    if (!v.is_number_integer() && !v.is_number_unsigned())
      fail(member, "must be an integer");
    const auto i = v.get<long long>();
    if (i < lo || i > hi)
      fail(member, "must be an integer in [" + std::to_string(lo) + "," + std::to_string(hi) + "]");
    return static_cast<int>(i);
  }

  bool boolean(const std::string& member) {
    const json& v = get(member);
    if (!v.is_boolean()) fail(member, "must be true or false");
    return v.get<bool>();
  }

  std::string string(const std::string& member) {
    const json& v = get(member);
    if (!v.is_string()) fail(member, "must be a string");
    return v.get<std::string>();
  }

  /// A string from a fixed set; `def` when the member is absent (nullptr = required).
  std::string choice(const std::string& member, std::initializer_list<const char*> options,
                     const char* def = nullptr) {
    if (def && !has(member)) {
      seen_.insert(member);
      return def;
    }
    const std::string s = string(member);
    std::string list;
    for (const char* o : options) {
      if (s == o) return s;
      list += (list.empty() ? "\"" : ", \"") + std::string(o) + "\"";
    }
    fail(member, "must be one of " + list + " (got \"" + s + "\")");
  }

  /// Rejects members that were never read: they are typos or unsupported options.
  /// Members whose name starts with '_' or equals "comment" are free-form notes.
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      const std::string& k = it.key();
      if (seen_.count(k) || k == "comment" || (!k.empty() && k[0] == '_')) continue;
      fail(k, "unknown field");
    }
  }

  const std::string& file() const { return file_; }

 private:
  static std::string fmt(double d) {
    std::ostringstream os;
    os << d;
    return os.str();
  }

  const json& j_;
  std::string file_;
  std::string where_;
  std::set<std::string> seen_;
};

/// Reads [x, y] (or [x, y, heading_deg] when allow_heading) at `where`.
std::vector<double> read_tuple(const json& v, const std::string& file, const std::string& where,
                               bool allow_heading) {
  const size_t max = allow_heading ? 3 : 2;
  if (!v.is_array() || v.size() < 2 || v.size() > max)
    throw Error(file + ": " + where + ": must be [x, y]" + (allow_heading ? " or [x, y, heading_deg]" : ""));
  std::vector<double> out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      throw Error(file + ": " + where + "[" + std::to_string(i) + "]: must be a finite number");
    const double d = v[i].get<double>();
    if (i < 2 && std::abs(d) > kMaxAbsCoordinate)
      throw Error(file + ": " + where + "[" + std::to_string(i) + "]: coordinate beyond 1e7");
    out.push_back(d);
  }
  return out;
}

/// The local frame of the scenario's environment when it is a geographic file, else empty.
/// `required` ("units": "deg"): the environment must be readable and geographic.
std::optional<GeoFrame> environment_frame(const std::string& environment_path, bool required, Node& top,
                                          std::optional<RawEnvironment>& read) {
  std::error_code ec;
  const bool regular = std::filesystem::is_regular_file(environment_path, ec);
  if (!regular) {
    if (required) top.fail("environment", "file not found (" + environment_path + "); \"units\": \"deg\" needs it");
    return std::nullopt;
  }
  std::optional<RawEnvironment> env;
  try {
    env = read_environment(environment_path);
  } catch (const Error& e) {
    // A planar reading keeps today's behaviour: the environment's own reader reports its defect
    // when the map is compiled.
    if (required) top.fail("environment", e.what());
    return std::nullopt;
  }
  if (required && !env->geo)
    top.fail("units", "\"deg\" but the environment is planar (" + std::string(to_string(env->units)) + ")");
  read = env;
  return env->geo;
}

/// A warning when the environment was prepared (`prepare --above`) for another flight height
/// than `uavs.height_m`, counting the obstacles that this changes; none when nothing changes.
std::optional<std::string> height_warning(const RawEnvironment& env, double flight_m, const std::string& file) {
  if (!env.prepared_for_height_m || *env.prepared_for_height_m == flight_m) return std::nullopt;
  const double prepared_m = *env.prepared_for_height_m, margin = env.prepared.vertical_margin_m;
  const std::string head = file + ": the environment was prepared for flight at " + printf_string("%g m", prepared_m) +
                           " (prepare --above), the UAVs fly at uavs.height_m " + printf_string("%g m", flight_m) + ": ";
  const std::string fix = "; prepare it again with --above " + printf_string("%g", flight_m);
  if (prepared_m > flight_m) {  // parts were left out that reach the lower flight height: unsafe
    const auto n = std::count_if(env.prepared.dropped_heights_m.begin(), env.prepared.dropped_heights_m.end(),
                                 [&](double h) { return h >= flight_m - margin; });
    if (n == 0) return std::nullopt;
    return head + std::to_string(n) + " parts it left out reach the flight height and are not obstacles (unsafe)" + fix;
  }
  const auto n = std::count_if(env.obstacles.begin(), env.obstacles.end(), [&](const SourceRing& o) {
    return o.height_m && *o.height_m < flight_m - margin;
  });
  if (n == 0) return std::nullopt;
  return head + std::to_string(n) + " obstacles are lower than the flight height and could be free space" + fix;
}

/// The scenario text as JSON (an empty file is said to be empty); `file` is the base name.
json parse_json(const std::string& text, const std::string& file) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw Error(file + ": file is empty");
  return detail::parse_json_text(text, file);
}

/// `environment`, resolved relative to the scenario file.
std::string environment_path(Node& top, const std::string& scenario_path) {
  const std::string env = top.string("environment");
  if (env.empty()) top.fail("environment", "must not be empty");
  namespace fs = std::filesystem;
  fs::path p(env);
  if (p.is_relative()) p = fs::path(scenario_path).parent_path() / p;
  return p.lexically_normal().string();
}

/// The scenario's frame: its unit and, for a geographic environment, the local frame.
struct Frame {
  Units units = Units::km;
  std::optional<GeoFrame> geo;
  std::optional<RawEnvironment> environment;  ///< the environment as read, when it could be
  double unit_per_km() const { return units == Units::km ? 1.0 : 1000.0; }
};

/// A geographic environment (lon/lat) makes a geographic scenario: positions [lon, lat], lengths
/// in metres of the environment's local frame. The environment is peeked at here, so that every
/// reader of scenarios (searchsim, the Python package) sees the same positions.
Frame read_frame(Node& top, const std::string& environment) {
  const bool units_given = top.has("units");
  const std::string units = top.choice("units", {"km", "m", "deg"}, "km");
  std::optional<RawEnvironment> read;
  const std::optional<GeoFrame> env_geo = environment_frame(environment, units == "deg", top, read);
  if (units_given && units != "deg" && env_geo)
    top.fail("units", "the environment is geographic (WGS84 lon/lat): say \"deg\" or leave \"units\" out "
                      "(positions are then [lon, lat], lengths stay metric)");
  return Frame{env_geo || units == "m" ? Units::m : Units::km, env_geo, std::move(read)};
}

/// A position of the file in the scenario's frame: [lon, lat] projected when geographic.
Point2 position_in(const Frame& frame, const std::vector<double>& t, const std::string& file,
                   const std::string& where) {
  if (!frame.geo) return Point2(t[0], t[1]);
  if (std::abs(t[0]) > 180.0 || std::abs(t[1]) > 90.0)
    throw Error(file + ": " + where + ": [lon, lat] outside [-180, 180] x [-90, 90] (a geographic scenario)");
  return frame.geo->to_local({t[0], t[1]});
}

/// `time`: control period and mission length, seconds.
struct TimeSection {
  double dt_s = 0.0;
  double horizon_s = 0.0;
};
TimeSection read_time(Node t) {
  TimeSection r;
  r.dt_s = t.positive("dt_s");
  r.horizon_s = t.positive("horizon_s");
  if (r.horizon_s < r.dt_s) t.fail("horizon_s", "must be >= time.dt_s");
  if (r.horizon_s / r.dt_s > 1e7) t.fail("horizon_s", "more than 1e7 steps");
  t.finish();
  return r;
}

/// A section that holds one length, `member` (in km, or the environment's unit): `grid.cell_km`
/// (> 0) and `comms.range_km` (≥ 0); returned in the environment unit.
double read_length_section(Node n, const std::string& member, bool zero_allowed, const Frame& frame) {
  const double length = (zero_allowed ? n.non_negative(member) : n.positive(member)) * frame.unit_per_km();
  n.finish();
  return length;
}

/// `uavs`: count, initial poses (empty: random), v_max, θ_max and flight height.
struct UavSection {
  int count = 0;
  std::vector<Pose2> poses;
  double speed = 0.0;
  double max_turn_rad = 0.0;
  double height_m = 0.0;
};
UavSection read_uavs(Node u, const Frame& frame) {
  UavSection r;
  r.count = u.integer_in("count", 1, 1000);
  const json& init = u.get("initial");
  if (init.is_string()) {
    if (init.get<std::string>() != "random")
      u.fail("initial", "must be \"random\" or a list of [x, y] or [x, y, heading_deg]");
  } else if (init.is_array()) {
    if (static_cast<int>(init.size()) != r.count)
      u.fail("initial", "has " + std::to_string(init.size()) + " poses but uavs.count is " +
                            std::to_string(r.count));
    for (size_t i = 0; i < init.size(); ++i) {
      const std::string where = u.at("initial") + "[" + std::to_string(i) + "]";
      const auto t = read_tuple(init[i], u.file(), where, true);
      Pose2 p;
      p.position = position_in(frame, t, u.file(), where);
      p.heading_rad = t.size() > 2 ? t[2] * kDeg : 0.0;
      r.poses.push_back(p);
    }
  } else {
    u.fail("initial", "must be \"random\" or a list of [x, y] or [x, y, heading_deg]");
  }
  r.speed = u.positive("speed_km_s") * frame.unit_per_km();
  r.max_turn_rad = u.number_in("max_turn_deg", 0.0, false, 180.0, true) * kDeg;
  r.height_m = u.positive("height_m");
  u.finish();
  return r;
}

/// `sensor`: the field of view (eq. 1) and detection model (eq. 2).
struct SensorSection {
  double alpha_rad = 0.0, beta_rad = 0.0, gamma_rad = 0.0;
  double p0 = 0.0, false_alarm = 0.0, lambda = 0.0, p_max = 0.0;
  FovFrame fov = FovFrame::rotated;
  MapUpdate update = MapUpdate::cell;
};
SensorSection read_sensor(Node n) {
  SensorSection r;
  r.alpha_rad = n.number_in("alpha_deg", 0.0, true, 90.0, false) * kDeg;
  r.beta_rad = n.number_in("beta_deg", 0.0, false, 90.0, false) * kDeg;
  if (r.alpha_rad + r.beta_rad >= 90.0 * kDeg)
    n.fail("beta_deg", "alpha_deg + beta_deg must be below 90 (the far edge of the field of view "
                       "would lie at or beyond the horizon)");
  r.gamma_rad = n.number_in("gamma_deg", 0.0, false, 90.0, false) * kDeg;
  r.p0 = n.number_in("p0", 0.0, false, 1.0, true);
  r.false_alarm = n.number_in("false_alarm", 0.0, true, 1.0, false);
  if (r.false_alarm >= r.p0) n.fail("false_alarm", "must be < sensor.p0 (else detections carry no information)");
  r.lambda = n.non_negative("lambda");
  r.p_max = n.number_in("p_max", 0.0, false, 1.0, false);
  r.fov = n.choice("fov", {"rotated", "axis"}, "rotated") == "axis" ? FovFrame::axis : FovFrame::rotated;
  r.update = n.choice("update", {"cell", "fov"}, "cell") == "fov" ? MapUpdate::fov : MapUpdate::cell;
  n.finish();
  return r;
}

/// `targets.motion` (optional): a drift for all targets or one per target (unit/s), and D
/// (unit²/s). `targets` is the number of targets it must list a drift for.
TargetMotion read_motion(Node m, std::size_t targets) {
  TargetMotion r;
  const json& d = m.get("drift");
  const bool one = d.is_array() && d.size() == 2 && d[0].is_number();
  if (one) {
    const auto v = read_tuple(d, m.file(), m.at("drift"), false);
    r.drift.emplace_back(v[0], v[1]);
  } else if (d.is_array() && !d.empty()) {
    if (d.size() != targets)
      m.fail("drift", "lists " + std::to_string(d.size()) + " drifts for " + std::to_string(targets) +
                          " targets (give one [vx, vy] for all, or one per target)");
    for (size_t k = 0; k < d.size(); ++k) {
      const auto v = read_tuple(d[k], m.file(), m.at("drift") + "[" + std::to_string(k) + "]", false);
      r.drift.emplace_back(v[0], v[1]);
    }
  } else {
    m.fail("drift", "must be [vx, vy] (unit/s) or a list of them, one per target");
  }
  r.diffusion = m.has("diffusion") ? m.non_negative("diffusion") : 0.0;
  m.finish();
  return r;
}

/// `targets`: truth, prior, σ and the means (a list, or "random" with a count).
struct TargetSection {
  TargetTruth truth = TargetTruth::mean;
  TargetPrior prior = TargetPrior::paper;
  double sigma = 0.0;
  std::vector<Point2> means;
  int random_means = 0;
  std::optional<TargetMotion> motion;
};
TargetSection read_targets(Node t, const Frame& frame) {
  TargetSection r;
  r.truth = t.choice("truth", {"mean", "sampled"}) == "sampled" ? TargetTruth::sampled : TargetTruth::mean;
  r.prior = t.choice("prior", {"paper", "mass"}) == "mass" ? TargetPrior::mass : TargetPrior::paper;
  r.sigma = t.positive("sigma_km") * frame.unit_per_km();
  const json& m = t.get("means");
  if (m.is_string()) {
    if (m.get<std::string>() != "random") t.fail("means", "must be a list of [x, y] or \"random\"");
    r.random_means = t.integer_in("count", 1, 10000);
  } else if (m.is_array()) {
    if (m.empty()) t.fail("means", "must hold at least one target");
    if (m.size() > 10000) t.fail("means", "more than 10000 targets");
    for (size_t i = 0; i < m.size(); ++i) {
      const std::string where = t.at("means") + "[" + std::to_string(i) + "]";
      r.means.push_back(position_in(frame, read_tuple(m[i], t.file(), where, false), t.file(), where));
    }
    if (t.has("count")) t.fail("count", "only allowed with \"means\": \"random\"");
  } else {
    t.fail("means", "must be a list of [x, y] or \"random\"");
  }
  const std::size_t count = r.random_means > 0 ? static_cast<std::size_t>(r.random_means) : r.means.size();
  if (t.has("motion")) r.motion = read_motion(t.child("motion"), count);
  t.finish();
  return r;
}

/// `coverage` (optional): the knobs of the cooperative search; lengths in the environment unit.
CoverageOptions read_coverage(Node c, const Frame& frame) {
  const double unit_per_km = frame.unit_per_km();
  CoverageOptions o;
  const std::string preset = c.choice("preset", {"engineered", "paper", "paper-min"}, "engineered");
  o.preset = preset == "paper" ? CoveragePreset::paper
             : preset == "paper-min" ? CoveragePreset::paper_min
                                     : CoveragePreset::engineered;
  if (c.has("goal")) o.goal = c.choice("goal", {"airframe", "footprint"});
  if (c.has("stage_switch")) o.stage_switch = c.choice("stage_switch", {"position", "information"});
  if (c.has("fusion")) o.fusion = c.choice("fusion", {"consensus", "observations"});
  if (c.has("pick")) o.pick = c.choice("pick", {"centroid", "greedy"});
  if (c.has("confirm_looks")) o.confirm_looks = c.integer_in("confirm_looks", 0, 100);
  if (c.has("found_clear_radius_km")) o.found_clear_radius = c.non_negative("found_clear_radius_km") * unit_per_km;
  if (c.has("gain")) o.gain = c.positive("gain");
  if (c.has("density_side")) o.density_side = c.integer_in("density_side", 0, 4096);
  if (c.has("stop_tolerance_km")) o.stop_tolerance = c.positive("stop_tolerance_km") * unit_per_km;
  if (c.has("stop_steps")) o.stop_steps = c.integer_in("stop_steps", 1, 1000000);
  if (c.has("stagnation_change")) o.stagnation_change = c.non_negative("stagnation_change");
  if (c.has("stagnation_steps")) o.stagnation_steps = c.integer_in("stagnation_steps", 1, 1000000);
  if (c.has("clearance_km")) o.clearance = c.positive("clearance_km") * unit_per_km;
  if (c.has("quadrature")) o.quadrature = c.choice("quadrature", {"pushforward", "pullback"});
  if (c.has("route")) o.route = c.choice("route", {"direct", "roadmap"});
  if (c.has("look_speed")) o.look_speed = c.number_in("look_speed", 0.0, true, 1.0, true);
  if (c.has("commit_ratio")) o.commit_ratio = c.number_in("commit_ratio", 0.0, false, 1.0, true);
  if (c.has("candidate_tp")) o.candidate_tp = c.number_in("candidate_tp", 0.0, true, 1.0, true);
  if (c.has("plan")) o.plan = c.choice("plan", {"voronoi", "peaks"});
  if (c.has("peak_share")) o.peak_share = c.number_in("peak_share", 0.0, false, 1.0, true);
  if (c.has("peak_reference")) o.peak_reference = c.choice("peak_reference", {"prior", "exhausted"});
  if (c.has("replan_s")) o.replan_s = c.positive("replan_s");
  if (c.has("predict")) o.predict = c.boolean("predict");
  if (c.has("predict_every")) o.predict_every = c.integer_in("predict_every", 1, 1000000);
  if (c.has("plan_hysteresis")) o.plan_hysteresis = c.number_in("plan_hysteresis", 0.0, true, 1.0, false);
  if (c.has("pattern")) o.pattern = c.choice("pattern", {"none", "spiral"});
  if (c.has("pattern_radius")) o.pattern_radius = c.positive("pattern_radius");
  if (c.has("pattern_chunk")) o.pattern_chunk = c.positive("pattern_chunk");
  c.finish();
  return o;
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& path) {
  const std::string file = std::filesystem::path(path).filename().string();
  const json doc = parse_json(text, file);
  if (!doc.is_object()) throw Error(file + ": (top level): must be a JSON object");

  Scenario s;
  s.path = path;
  Node top(doc, file, "");
  s.name = top.has("name") ? top.string("name") : std::filesystem::path(path).stem().string();
  s.environment_path = environment_path(top, path);
  const Frame frame = read_frame(top, s.environment_path);
  s.geo = frame.geo;
  s.units = frame.units;

  const TimeSection time = read_time(top.child("time"));
  s.dt_s = time.dt_s;
  s.horizon_s = time.horizon_s;
  s.cell = read_length_section(top.child("grid"), "cell_km", false, frame);
  UavSection uavs = read_uavs(top.child("uavs"), frame);
  s.uav_count = uavs.count;
  s.initial_poses = std::move(uavs.poses);
  s.speed = uavs.speed;
  s.max_turn_rad = uavs.max_turn_rad;
  s.height_m = uavs.height_m;
  if (frame.environment) {
    if (auto w = height_warning(*frame.environment, s.height_m, file)) s.warnings.push_back(*w);
  }
  const SensorSection sensor = read_sensor(top.child("sensor"));
  s.alpha_rad = sensor.alpha_rad;
  s.beta_rad = sensor.beta_rad;
  s.gamma_rad = sensor.gamma_rad;
  s.p0 = sensor.p0;
  s.false_alarm = sensor.false_alarm;
  s.lambda = sensor.lambda;
  s.p_max = sensor.p_max;
  s.fov = sensor.fov;
  s.update = sensor.update;
  s.comms_range = read_length_section(top.child("comms"), "range_km", true, frame);
  TargetSection targets = read_targets(top.child("targets"), frame);
  s.truth = targets.truth;
  s.prior = targets.prior;
  s.sigma = targets.sigma;
  s.means = std::move(targets.means);
  s.random_means = targets.random_means;
  s.motion = std::move(targets.motion);
  if (top.has("coverage")) s.coverage = read_coverage(top.child("coverage"), frame);
  if (s.geo && !s.coverage.clearance) s.coverage.clearance = kGeoClearanceM;  // metres: the geographic default
  top.finish();
  return s;
}

Scenario read_scenario(const std::string& path) {
  const std::string file = std::filesystem::path(path).filename().string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error(file + ": is a directory, not a file (" + path + ")");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(file + ": cannot open (" + path + ")");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_scenario(os.str(), path);
}

}  // namespace diffeomap::formats
