// The compilation pipeline: environment → partition and pieces → φ → tables → DmapFile.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <functional>
#include <map>
#include <sstream>
#include <tuple>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "singular_values.hpp"

namespace diffeomap::mapcompiler {

// ---------------------------------------------------------------------------------------------
namespace {
/// "obstacle (feature 1, 3)": an obstacle named by the source features united into it.
std::string obstacle_label(const formats::Obstacle& o) {
  std::string s = "obstacle (feature ";
  for (std::size_t i = 0; i < o.features.size(); ++i) s += (i ? ", " : "") + std::to_string(o.features[i]);
  return s + ")";
}

std::string fmt_point(const Point2& p) {
  std::ostringstream s;
  s.precision(9);
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

/// Distance between segments ab and cd (which do not cross: the rings are disjoint and simple),
/// and the midpoint of the closest pair of points.
std::pair<double, Point2> segment_distance(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  auto closest = [](const Point2& p, const Point2& u, const Point2& v) {
    const Vector2 e = v - u;
    const double l2 = e.squaredNorm();
    const double t = l2 > 0.0 ? std::clamp((p - u).dot(e) / l2, 0.0, 1.0) : 0.0;
    return Point2(u + t * e);
  };
  std::pair<double, Point2> best{std::numeric_limits<double>::infinity(), a};
  auto consider = [&](const Point2& p, const Point2& q) {
    const double dist = (p - q).norm();
    if (dist < best.first) best = {dist, 0.5 * (p + q)};
  };
  consider(a, closest(a, c, d));
  consider(b, closest(b, c, d));
  consider(c, closest(c, a, b));
  consider(d, closest(d, a, b));
  return best;
}

}  // namespace

std::vector<CloseFeature> close_features(const formats::Environment& env, double limit, double fraction) {
  struct E {
    int ring, index;
    double xmin, xmax;
  };
  std::vector<const Ring*> rings{&env.region};
  std::vector<std::string> labels{"the region boundary"};
  for (const auto& o : env.obstacles) {
    rings.push_back(&o.ring);
    labels.push_back(obstacle_label(o));
  }
  std::vector<std::vector<double>> along(rings.size());  // arc length at each vertex
  std::vector<E> edges;
  for (std::size_t r = 0; r < rings.size(); ++r) {
    const Ring& p = *rings[r];
    along[r].push_back(0.0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Point2& a = p[i];
      const Point2& b = p[(i + 1) % p.size()];
      along[r].push_back(along[r].back() + (b - a).norm());
      edges.push_back({static_cast<int>(r), static_cast<int>(i), std::min(a.x(), b.x()) - limit,
                       std::max(a.x(), b.x()) + limit});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const E& a, const E& b) { return a.xmin < b.xmin; });
  std::map<std::pair<int, int>, CloseFeature> closest;  // per pair of rings (a ring with itself)
  std::vector<std::size_t> active;
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const E& e = edges[k];
    active.erase(std::remove_if(active.begin(), active.end(), [&](std::size_t a) { return edges[a].xmax < e.xmin; }),
                 active.end());
    const Ring& pe = *rings[static_cast<std::size_t>(e.ring)];
    const Point2& a = pe[static_cast<std::size_t>(e.index)];
    const Point2& b = pe[(static_cast<std::size_t>(e.index) + 1) % pe.size()];
    for (std::size_t ai : active) {
      const E& f = edges[ai];
      const Ring& pf = *rings[static_cast<std::size_t>(f.ring)];
      const Point2& c = pf[static_cast<std::size_t>(f.index)];
      const Point2& d = pf[(static_cast<std::size_t>(f.index) + 1) % pf.size()];
      if (std::max(std::min(a.y(), b.y()), std::min(c.y(), d.y())) >
          std::min(std::max(a.y(), b.y()), std::max(c.y(), d.y())) + limit)
        continue;
      const auto [dist, at] = segment_distance(a, b, c, d);
      const std::pair<int, int> key{std::min(e.ring, f.ring), std::max(e.ring, f.ring)};
      const auto known = closest.find(key);
      if (!(dist < limit) || (known != closest.end() && !(dist < known->second.distance))) continue;
      if (e.ring == f.ring) {
        // One ring: only parts that are far apart along the ring (a tiny edge between two
        // neighbours is not a sliver). Arc length between the edges, the shorter way round.
        const auto& s = along[static_cast<std::size_t>(e.ring)];
        const int i = std::min(e.index, f.index), j = std::max(e.index, f.index);
        const double inner = s[static_cast<std::size_t>(j)] - s[static_cast<std::size_t>(i) + 1];
        const double outer = s.back() - (s[static_cast<std::size_t>(j) + 1] - s[static_cast<std::size_t>(i)]);
        if (std::min(inner, outer) <= 10.0 * limit) continue;
      }
      std::ostringstream m;
      m.precision(3);
      const std::string& le = labels[static_cast<std::size_t>(std::min(e.ring, f.ring))];
      const std::string& lf = labels[static_cast<std::size_t>(std::max(e.ring, f.ring))];
      if (e.ring == f.ring) {
        m << le << (e.ring == 0 ? " comes within " : " is only ") << dist
          << (e.ring == 0 ? " of itself" : " wide") << " near " << fmt_point(at)
          << (e.ring == 0 ? " (a narrow bay or passage)" : " (a sliver or neck)") << ", less than the clearance "
          << limit << " (" << fraction << " of the diameter) the transformation needs; widen it or cut it off";
      } else {
        m << le << " and " << lf << " are only " << dist << " apart near " << fmt_point(at)
          << ", less than the clearance " << limit << " (" << fraction
          << " of the diameter) the transformation needs between features; move them apart or make them overlap";
      }
      closest[key] = CloseFeature{dist, at, m.str()};
    }
    active.push_back(k);
  }
  std::vector<CloseFeature> found;
  for (auto& [key, c] : closest) found.push_back(std::move(c));
  std::sort(found.begin(), found.end(),
            [](const CloseFeature& x, const CloseFeature& y) { return x.distance < y.distance; });
  return found;
}

double compile_clearance(const formats::Environment& env, const TransformOptions& transform) {
  return std::max(transform.min_clearance, 1e-9) * bounding_box(env.region).extent().norm();
}

namespace {
formats::DmapFile compile_unlabelled(const formats::Environment& env, const CompileOptions& o,
                                     std::vector<std::string>* notes);
/// Compiles after a failed verification, each time with the blamed polygon built another way.
constexpr int kMaxVerificationRetries = 4;

/// The cap on a composed candidate's own score (TransformOptions::composed_score_cap) of the last
/// composed stage: measured on the tuning sets (envgen seeds 1 and 3), 2 and 4 kept fewer of the
/// gains, 25 more of the failures (docs/transformation.md).
constexpr double kComposedFallbackCap = 10.0;
/// A build stage that considers every candidate.
constexpr double kNoCap = std::numeric_limits<double>::infinity();

/// The concentrations the composed stages after the first (up to 256) allow, in decreasing
/// order, before linear profiles: on samples/comb5.geojson the stacked layers of β = 64 and 16
/// cost φ⁻¹ its round trip (2.backward 1.2e-9 and 1.5e-10), β = 4 keeps it (ratio 1.58 against
/// the linear stages' 4.17).
constexpr double kFallbackConcentrations[] = {64.0, 16.0, 4.0};

/// One way of building the map: what TransformOptions says about the choice of edge collapses
/// and the point collapses' profile.
struct BuildStage {
  EdgeScore edge_score = EdgeScore::cell_box;
  double max_concentration = 0.0;
  double composed_score_cap = kNoCap;
  PointProfile point_profile = PointProfile::linear;
};

/// The ways a map is built, from the requested one on, in the order compile tries them when a
/// map cannot be built or verified: composed with the requested concentrations → with each of
/// kFallbackConcentrations below them → with linear profiles → the same capped → side band →
/// cell box, all with the requested point profile, and last the paper's construction (cell box,
/// eq. 23's linear point profile) when another profile was asked for. Each is more conservative
/// than the one before; the last one's refusals stand. A caller's own cap starts at the capped
/// stage, with that cap.
std::vector<BuildStage> build_stages(const TransformOptions& requested) {
  const PointProfile points = requested.point_profile;
  std::vector<BuildStage> out;
  if (requested.edge_score == EdgeScore::composed) {
    if (!std::isfinite(requested.composed_score_cap)) {
      double beta = requested.max_concentration;
      if (beta > 0.0) out.push_back({EdgeScore::composed, beta, kNoCap, points});
      for (double lower : kFallbackConcentrations)
        if (lower < beta) out.push_back({EdgeScore::composed, lower, kNoCap, points});
      out.push_back({EdgeScore::composed, 0.0, kNoCap, points});
    }
    const double cap = std::isfinite(requested.composed_score_cap) ? requested.composed_score_cap : kComposedFallbackCap;
    out.push_back({EdgeScore::composed, 0.0, cap, points});
  }
  if (requested.edge_score != EdgeScore::cell_box) out.push_back({EdgeScore::side_band, 0.0, kNoCap, points});
  out.push_back({EdgeScore::cell_box, 0.0, kNoCap, points});
  if (points != PointProfile::linear) out.push_back({EdgeScore::cell_box, 0.0, kNoCap, PointProfile::linear});
  return out;
}

/// A stage as the notes name it: "--edge-score composed with linear profiles", …; the point
/// profile only where it is not the `requested` one.
std::string describe(const BuildStage& s, PointProfile requested) {
  std::string out = std::string("--edge-score ") + to_string(s.edge_score);
  if (s.point_profile != requested) out += std::string(" --point-profile ") + to_string(s.point_profile);
  if (s.edge_score != EdgeScore::composed) return out;
  if (s.max_concentration > 0.0)
    out += " with concentrations at most " + std::to_string(static_cast<int>(s.max_concentration));
  else
    out += " with linear profiles";
  if (std::isfinite(s.composed_score_cap))
    out += " among the candidates at most " + std::to_string(static_cast<int>(s.composed_score_cap)) +
           " times the flattest's own score";
  return out;
}

/// `transform` set to build with `stage`.
void apply(const BuildStage& stage, TransformOptions& transform) {
  transform.edge_score = stage.edge_score;
  transform.max_concentration = stage.max_concentration;
  transform.composed_score_cap = stage.composed_score_cap;
  transform.point_profile = stage.point_profile;
}
/// The verification's midpoint rule for item 6.area (check's default is 500 per side). The area
/// integral is smooth: a coarser rule saves a third of the verification and moves the value
/// by less than 1e-4 of the 5e-3 limit on the samples. Only 6.area uses it.
constexpr int kVerifyQuadrature = 192;
}  // namespace

formats::DmapFile compile_environment(const formats::Environment& env, const CompileOptions& o,
                                      std::vector<std::string>* notes) {
  try {
    return compile_unlabelled(env, o, notes);
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.rfind(env.path + ": ", 0) == 0) throw;
    // The construction needs every piece to keep a clearance of min_clearance·diam(Q) from the
    // other material: features closer than that are the likely cause, and the clearer reason.
    // The clearance as build_transformation measures it: a fraction of the bounding box diagonal.
    const double fraction = std::max(o.transform.min_clearance, 1e-9);
    const std::vector<CloseFeature> close = close_features(env, compile_clearance(env, o.transform), fraction);
    if (!close.empty()) throw Error(env.path + ": " + close.front().description + " (" + what + ")");
    throw Error(env.path + ": " + what);
  }
}

namespace {

/// The polygon to collapse for one obstacle or bay, with the decompositions `method` allows:
/// one for a named method, kAutoOrder's for `automatic` (the later ones made only when tried).
/// The decomposition a polygon is tried with first.
DecompositionMethod first_method(DecompositionMethod method) {
  return method == DecompositionMethod::automatic ? kAutoOrder[0] : method;
}

/// @param first the polygon's decomposition by first_method(method)
CollapsePolygon collapse_polygon(const Ring& ring, DecompositionMethod method, const PolygonDecomposition& first) {
  const bool automatic = method == DecompositionMethod::automatic;
  CollapsePolygon cp;
  cp.ring = ring;
  cp.method = to_string(first_method(method));
  cp.pieces = first.pieces;
  cp.situations.assign(cp.pieces.size(), 0);
  if (!automatic || cp.pieces.size() == 1) return cp;  // a convex polygon is its own decomposition
  for (std::size_t k = 1; k < std::size(kAutoOrder); ++k) {
    const DecompositionMethod m = kAutoOrder[k];
    cp.fallbacks.push_back({to_string(m), [ring, m]() { return decompose_polygon(ring, m).pieces; }});
  }
  return cp;
}

/// Situation of every step's piece, from the partition cell that holds it.
void set_situations(const Partition& part, std::vector<formats::MapStep>& steps) {
  std::map<std::tuple<bool, int, int>, int> situation;
  for (const auto& c : part.cells)
    if (c.piece) situation[{c.piece->bay, c.piece->polygon, c.piece->piece}] = situation_number(c.situation);
  for (auto& s : steps) {
    const bool bay = s.bay >= 0;
    const auto it = situation.find({bay, bay ? s.bay : s.obstacle, s.piece_index});
    s.situation = it == situation.end() ? 0 : it->second;
  }
}

}  // namespace

CompilePlan compile_plan(const formats::Environment& env, DecompositionMethod method,
                         const TransformOptions& transform) {
  if (env.region.size() < 3) throw Error(env.path + ": region: fewer than three vertices");
  CompilePlan plan;
  plan.hull_bays = hull_and_bays(env.region);
  std::vector<PolygonDecomposition> first;  // per polygon; the partition reuses it where it was kept
  auto add_polygon = [&](const Ring& ring) {
    first.push_back(decompose_polygon(ring, first_method(method)));
    return collapse_polygon(ring, method, first.back());
  };
  for (std::size_t i = 0; i < env.obstacles.size(); ++i) {
    CollapsePolygon cp = add_polygon(env.obstacles[i].ring);
    cp.obstacle = static_cast<int>(i);
    cp.label = obstacle_label(env.obstacles[i]);
    plan.polygons.push_back(std::move(cp));
  }
  for (std::size_t b = 0; b < plan.hull_bays.bays.size(); ++b) {
    const Ring& bay = plan.hull_bays.bays[b];
    CollapsePolygon cp = add_polygon(bay);
    cp.bay = static_cast<int>(b);
    Point2 c(0.0, 0.0);
    for (const auto& q : bay) c += q;
    cp.label = "bay " + std::to_string(b) + " of the region (near " + fmt_point(c / static_cast<double>(bay.size())) + ")";
    plan.polygons.push_back(std::move(cp));
  }
  plan.transformation = build_transformation(plan.hull_bays.hull, plan.polygons, transform);
  plan.notes = plan.transformation.notes;
  // The partition is drawn around the pieces that were collapsed.
  std::vector<PolygonDecomposition> obstacles, bays;
  for (std::size_t p = 0; p < plan.polygons.size(); ++p) {
    const CollapsePolygon& cp = plan.polygons[p];
    const int k = plan.transformation.chosen[p].decomposition;
    const DecompositionMethod m = parse_method(k == 0 ? cp.method : cp.fallbacks[static_cast<std::size_t>(k - 1)].method);
    plan.methods.push_back(m);
    (cp.bay >= 0 ? bays : obstacles).push_back(k == 0 ? std::move(first[p]) : decompose_polygon(cp.ring, m));
  }
  try {
    plan.partition = decompose(env, plan.hull_bays, std::move(obstacles), std::move(bays));
    set_situations(*plan.partition, plan.transformation.steps);
  } catch (const Error& e) {
    plan.notes.push_back(std::string("partition into cells unavailable (") + e.what() +
                         "); Situations are not reported");
  }
  return plan;
}

Partition decompose_as_compiled(const formats::Environment& env, DecompositionMethod method) {
  if (method != DecompositionMethod::automatic) return decompose(env, method);
  CompilePlan plan = compile_plan(env, method);
  if (!plan.partition) throw Error(env.path + ": " + plan.notes.back());
  return std::move(*plan.partition);
}

namespace {
/// The map of a plan: geometry, steps, decompositions, cells, stats and tables.
formats::DmapFile assemble_map(const formats::Environment& env, const CompilePlan& plan, const CompileOptions& o) {
  const Transformation& T = plan.transformation;
  const Ring& hull = plan.hull_bays.hull;
  const std::vector<Ring>& bays = plan.hull_bays.bays;
  const std::optional<Partition>& part = plan.partition;
  formats::DmapFile m;
  m.units = env.units;
  m.geo = env.geo;
  m.source = env.path;
  m.generator = "diffeomap mapcompiler 0.1.0";
  m.region = env.region;
  m.hull = hull;
  for (const auto& ob : env.obstacles) m.obstacles.push_back(ob.ring);
  m.bays = bays;
  m.collapse_points = T.collapse_points;
  m.steps = T.steps;
  for (std::size_t k = 0; k < plan.polygons.size(); ++k) {
    const CollapsePolygon& cp = plan.polygons[k];
    m.decompositions.push_back({cp.bay >= 0, cp.bay >= 0 ? cp.bay : cp.obstacle, to_string(plan.methods[k])});
  }
  if (part) {
    for (const auto& c : part->cells) {
      formats::CellRecord r;
      r.ring = c.ring;
      r.situation = situation_number(c.situation);
      r.common_edges = c.common_edges;
      if (c.piece) {
        r.bay = c.piece->bay;
        r.polygon = c.piece->polygon;
        r.piece = c.piece->piece;
      }
      m.cells.push_back(r);
    }
  }
  double diam = 0.0;
  for (const auto& p : hull)
    for (const auto& q : hull) diam = std::max(diam, (p - q).norm());
  m.stats.diameter = diam;
  m.stats.area_region = signed_area(env.region);
  m.stats.area_hull = signed_area(hull);
  double obst = 0.0;
  for (const auto& ob : env.obstacles) obst += signed_area(ob.ring);
  m.stats.area_free = m.stats.area_region - obst;
  m.stats.grid_n = o.tabulate.grid_n;
  tabulate(m, o.tabulate);
  return m;
}

/// Compile's built-in verification: the first contract metric the map fails, if any. Below grid
/// 256 the table-resolution metrics are only noted.
std::optional<CheckMetric> verification_failure(const formats::DmapFile& m, const CompileOptions& o,
                                                const std::function<void(const std::string&)>& note) {
  CheckOptions co;
  co.samples_per_side = o.verify_samples;
  co.quadrature_n = kVerifyQuadrature;
  const CheckReport rep = check_map(m, co);
  const bool coarse = o.tabulate.grid_n < 256;
  for (const auto& x : rep.metrics) {
    if (x.pass || x.informational) continue;
    const bool table_metric = x.id.rfind("3.", 0) == 0 || x.id == "6.table";
    if (coarse && table_metric) {
      note("grid " + std::to_string(o.tabulate.grid_n) + " is too coarse for contract item " + x.id + " (" +
           std::to_string(x.value) + " > " + std::to_string(x.limit) + "); see `mapcompiler check`");
      continue;
    }
    return x;
  }
  return std::nullopt;
}

/// What a failed metric blames a polygon for, along the path of its worst point.
enum class Distortion {
  compression,  ///< Σ log(1/σmin(Jφ_i)): its inverse amplifies the rounding of everything after it
  stretch,      ///< Σ log σmax(Jφ_i): steep maps fail continuity and the Jacobian checks
};

/// The polygon (index into plan.polygons) whose maps distort most along the path of a point of
/// F through the chain, the one to build another way.
int most_distorting_polygon(const CompilePlan& plan, const Point2& p, Distortion kind) {
  std::map<std::pair<bool, int>, int> index;
  for (std::size_t k = 0; k < plan.polygons.size(); ++k) {
    const CollapsePolygon& cp = plan.polygons[k];
    index[{cp.bay >= 0, cp.bay >= 0 ? cp.bay : cp.obstacle}] = static_cast<int>(k);
  }
  std::vector<double> log_distortion(plan.polygons.size(), 0.0);
  Point2 y = p;
  for (const auto& step : plan.transformation.steps) {
    Matrix2 J;
    const Point2 next = runtime::ElementaryMap(step).forward(y, &J);
    y = next;
    const double d = std::abs(J.determinant()), smax = sigma_max(J);
    if (!(d > 0.0) || !(smax > 0.0)) continue;
    const auto it = index.find({step.bay >= 0, step.bay >= 0 ? step.bay : step.obstacle});
    if (it != index.end())
      log_distortion[static_cast<std::size_t>(it->second)] +=
          kind == Distortion::compression ? std::log(smax / d) : std::log(smax);
  }
  const auto worst = std::max_element(log_distortion.begin(), log_distortion.end());
  return worst == log_distortion.end() || !(*worst > 0.0) ? -1 : static_cast<int>(worst - log_distortion.begin());
}

formats::DmapFile compile_unlabelled(const formats::Environment& env, const CompileOptions& o,
                                     std::vector<std::string>* notes) {
  const auto t0 = std::chrono::steady_clock::now();
  auto note = [&](const std::string& s) {
    if (notes) notes->push_back(s);
  };
  TransformOptions transform = o.transform;
  std::optional<std::string> first_failure;
  // A map that cannot be built or verified is built again with the next, more conservative
  // stage (build_stages), its retries afresh.
  const std::vector<BuildStage> stages = build_stages(o.transform);
  std::size_t stage = 0;
  apply(stages[stage], transform);
  // Stages that could not be built for one same reason are noted only once another stage is
  // built or fails otherwise: when every stage fails alike (obstacles closer than the clearance),
  // the refusal's one line says it all.
  std::vector<std::string> unbuilt_notes;
  std::string unbuilt_reason;
  const auto flush_unbuilt = [&] {
    for (const auto& s : unbuilt_notes) note(s);
    unbuilt_notes.clear();
  };
  const auto next_stage = [&](const std::string& why) {
    const PointProfile asked = o.transform.point_profile;
    const std::string text = "the map built with " + describe(stages[stage], asked) + " " + why +
                             "; built again with " + describe(stages[stage + 1], asked);
    apply(stages[++stage], transform);
    transform.avoid.clear();
    first_failure.reset();  // a refusal then describes the last map tried; the notes say what came before
    return text;
  };
  const auto fall_back = [&](const std::string& why) {
    if (stage + 1 >= stages.size()) return false;
    flush_unbuilt();
    note(next_stage(why));
    return true;
  };
  const auto fall_back_unbuilt = [&](const std::string& reason) {
    if (stage + 1 >= stages.size()) return false;
    if (reason != unbuilt_reason) flush_unbuilt();
    unbuilt_reason = reason;
    unbuilt_notes.push_back(next_stage("could not be built (" + reason + ")"));
    return true;
  };
  for (int retry = 0;; ++retry) {
    if (o.tabulate.progress) o.tabulate.progress("transformation", 0.0);
    std::optional<CompilePlan> plan;
    try {
      plan = compile_plan(env, o.method, transform);
    } catch (const Error& e) {
      if (fall_back_unbuilt(e.what())) {
        retry = -1;
        continue;
      }
      if (e.what() != unbuilt_reason) flush_unbuilt();
      if (!first_failure) throw;
      throw Error(*first_failure);  // the retry ran out of ways: the verification's reason stands
    }
    flush_unbuilt();
    formats::DmapFile m = assemble_map(env, *plan, o);
    m.precision = o.precision;
    formats::round_tables_to_precision(m);
    std::optional<CheckMetric> failed;
    if (o.verify) {
      if (o.tabulate.progress) o.tabulate.progress("verify", 0.0);
      failed = verification_failure(m, o, note);
      if (o.tabulate.progress) o.tabulate.progress("verify", 1.0);
    }
    if (!failed) {
      for (const auto& s : plan->notes) note(s);
      m.stats.compile_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return m;
    }
    const bool table_metric = failed->id.rfind("3.", 0) == 0 || failed->id == "6.table";
    if (table_metric && o.precision == formats::TablePrecision::float32) {
      std::ostringstream why;
      why << env.path << ": --precision float: the float tables miss contract item " << failed->id << " ("
          << failed->name << " = " << failed->value << ", limit " << failed->limit
          << "); compile with --precision double, no map written";
      throw Error(why.str());
    }
    // The composed score's retries would keep its other choices, which is what fails: no blame.
    if (transform.edge_score == EdgeScore::composed && fall_back("fails contract item " + failed->id)) {
      retry = -1;
      continue;
    }
    std::ostringstream msg;
    msg << env.path << ": the compiled map fails contract item " << failed->id << " (" << failed->name << " = "
        << failed->value << ", limit " << failed->limit << "; " << failed->detail
        << "): this construction cannot handle the environment, no map written";
    if (!first_failure) first_failure = msg.str();
    // Blame the polygon next to the worst sample and build it another way, a few times at most.
    const Distortion kind = failed->id.rfind("2.", 0) == 0 ? Distortion::compression : Distortion::stretch;
    const int blamed = failed->where ? most_distorting_polygon(*plan, *failed->where, kind) : -1;
    if (blamed < 0 || retry + 1 >= kMaxVerificationRetries || o.method != DecompositionMethod::automatic) {
      if (fall_back("fails contract item " + failed->id + " after its retries")) {
        retry = -1;
        continue;
      }
      throw Error(*first_failure);
    }
    transform.avoid.resize(plan->polygons.size());
    transform.avoid[static_cast<std::size_t>(blamed)].push_back(
        plan->transformation.chosen[static_cast<std::size_t>(blamed)]);
    note(plan->polygons[static_cast<std::size_t>(blamed)].label + ": rebuilt another way after the map failed contract item " +
         failed->id + " next to it");
  }
}

}  // namespace

}  // namespace diffeomap::mapcompiler
