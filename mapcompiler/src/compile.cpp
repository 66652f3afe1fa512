// The compilation pipeline: environment → partition and pieces → φ → tables → DmapFile.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/io.hpp"
#include "diffeomap/version.hpp"
#include "diffeomap/formats/place.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"
#include "diffeomap/text.hpp"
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

/// A place in compile's messages (format_place, 9 digits).
std::string fmt_point(const Point2& p, const std::optional<formats::GeoFrame>& geo) {
  return formats::format_place(p, geo, 9);
}

/// The mean of a ring's vertices: where a message about the whole polygon points.
Point2 vertex_mean(const Ring& ring) {
  Point2 c(0.0, 0.0);
  for (const auto& q : ring) c += q;
  return ring.empty() ? c : Point2(c / static_cast<double>(ring.size()));
}

/// obstacle_label, located by lon/lat for a geographic environment: "obstacle (feature 3 near
/// lon/lat 14.2, 51.4)", so that a refusal of the construction names a place a user finds.
std::string located_label(const formats::Obstacle& o, const std::optional<formats::GeoFrame>& geo) {
  std::string s = obstacle_label(o);
  if (!geo) return s;
  s.pop_back();
  return s + " near lon/lat " + formats::format_lonlat(geo->to_lonlat(vertex_mean(o.ring))) + ")";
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
          << (e.ring == 0 ? " of itself" : " wide") << " near " << fmt_point(at, env.geo)
          << (e.ring == 0 ? " (a narrow bay or passage)" : " (a sliver or neck)") << ", less than the clearance "
          << limit << " (" << fraction << " of the diameter) the transformation needs; widen it or cut it off";
      } else {
        m << le << " and " << lf << " are only " << dist << " apart near " << fmt_point(at, env.geo)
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
/// Within one build stage, a failed verification has the polygons it blames built again alone
/// (another attempt, or a later stage for each) at most this often before the whole map is built
/// with the next stage. A local round (the blamed polygons built again, then recheck_map) costs
/// about a twentieth of a whole build of a town of a few hundred buildings
/// (docs/performance.md), so a stage gets many before the whole map is given up on.
constexpr int kMaxLocalRebuilds = 60;
/// … and one polygon at most this often another way (Attempt) within its stage.
constexpr int kMaxAttemptsAvoided = 2;
/// Rounds of cells flagged for exact evaluation where the tables miss (StagedCompile::verify_tables).
constexpr int kMaxTableFlagRounds = 3;

/// The cap on a composed candidate's own score (TransformOptions::composed_score_cap) of the last
/// composed stage: measured on the tuning sets (envgen seeds 1 and 3), 2 and 4 kept fewer of the
/// gains, 25 more of the failures (docs/transformation.md).
constexpr double kComposedFallbackCap = 10.0;
/// A build stage that considers every candidate.
constexpr double kNoCap = std::numeric_limits<double>::infinity();

/// The composed stages after the first allow the kConcentrations below its one, in decreasing
/// order, before linear profiles: on samples/comb5.geojson the stacked layers of β = 64 and 16
/// cost φ⁻¹ its round trip (2.backward 1.2e-9 and 1.5e-10), β = 4 keeps it (ratio 1.58 against
/// the linear stages' 4.17).

/// One way of building the map (or one polygon's maps): how the edge collapses are chosen and the
/// point collapses' profile.
using BuildStage = CollapseSettings;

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
      for (auto lower = std::rbegin(kConcentrations); lower != std::rend(kConcentrations); ++lower)
        if (*lower < beta) out.push_back({EdgeScore::composed, *lower, kNoCap, points});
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
    out += printf_string(" with concentrations at most %g", s.max_concentration);
  else
    out += " with linear profiles";
  if (std::isfinite(s.composed_score_cap))
    out += printf_string(" among the candidates at most %g times the flattest's own score", s.composed_score_cap);
  return out;
}

/// The verification's midpoint rule for item 6.area (check's default is 500 per side). The area
/// integral is smooth: a coarser rule saves a third of the verification and moves the value
/// by less than 1e-4 of the 5e-3 limit on the samples. Only 6.area uses it.
constexpr int kVerifyQuadrature = 192;
}  // namespace

namespace {
/// A construction's refusal as compile reports it: prefixed by the environment's path, and led by
/// the closest pair of features when some are closer than the clearance.
Error refusal(const formats::Environment& env, const TransformOptions& transform, const Error& e) {
  const std::string what = e.what();
  if (what.rfind(env.path + ": ", 0) == 0) return e;
  // The construction needs every piece to keep a clearance of min_clearance·diam(Q) from the
  // other material: features closer than that are the likely cause, and the clearer reason.
  // The clearance as build_transformation measures it: a fraction of the bounding box diagonal.
  const double fraction = std::max(transform.min_clearance, 1e-9);
  const std::vector<CloseFeature> close = close_features(env, compile_clearance(env, transform), fraction);
  if (!close.empty()) return Error(env.path + ": " + close.front().description + " (" + what + ")");
  return Error(env.path + ": " + what);
}
}  // namespace

formats::DmapFile compile_environment(const formats::Environment& env, const CompileOptions& o,
                                      std::vector<std::string>* notes) {
  try {
    return compile_unlabelled(env, o, notes);
  } catch (const Error& e) {
    throw refusal(env, o.transform, e);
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


/// compile_plan's first phase: conv(Q), its bays and every polygon (obstacles, then bays) with
/// the decompositions `method` allows; `first` holds each polygon's first decomposition.
void plan_polygons(const formats::Environment& env, DecompositionMethod method, CompilePlan& plan,
                   std::vector<PolygonDecomposition>& first) {
  if (env.region.size() < 3) throw Error(env.path + ": region: fewer than three vertices");
  plan.hull_bays = hull_and_bays(env.region);
  auto add_polygon = [&](const Ring& ring) {
    first.push_back(decompose_polygon(ring, first_method(method)));
    return collapse_polygon(ring, method, first.back());
  };
  for (std::size_t i = 0; i < env.obstacles.size(); ++i) {
    CollapsePolygon cp = add_polygon(env.obstacles[i].ring);
    cp.obstacle = static_cast<int>(i);
    cp.label = located_label(env.obstacles[i], env.geo);
    plan.polygons.push_back(std::move(cp));
  }
  for (std::size_t b = 0; b < plan.hull_bays.bays.size(); ++b) {
    const Ring& bay = plan.hull_bays.bays[b];
    CollapsePolygon cp = add_polygon(bay);
    cp.bay = static_cast<int>(b);
    cp.label = "bay " + std::to_string(b) + " of the region (near " + fmt_point(vertex_mean(bay), env.geo) + ")";
    plan.polygons.push_back(std::move(cp));
  }
}

/// The decomposition method polygon p's chosen attempt collapsed.
DecompositionMethod chosen_method(const CompilePlan& plan, std::size_t p) {
  const CollapsePolygon& cp = plan.polygons[p];
  const int k = plan.transformation.chosen[p].decomposition;
  return parse_method(k == 0 ? cp.method : cp.fallbacks[static_cast<std::size_t>(k - 1)].method);
}

/// compile_plan's last phase: the partition into cells around plan.decompositions, with the
/// steps' Situations; a note instead when it cannot be drawn.
void attach_partition(const formats::Environment& env, CompilePlan& plan) {
  std::vector<PolygonDecomposition> obstacles, bays;
  for (std::size_t p = 0; p < plan.polygons.size(); ++p)
    (plan.polygons[p].bay >= 0 ? bays : obstacles).push_back(plan.decompositions[p]);
  plan.partition.reset();
  try {
    plan.partition = decompose(env, plan.hull_bays, std::move(obstacles), std::move(bays));
    set_situations(*plan.partition, plan.transformation.steps);
  } catch (const Error& e) {
    plan.notes.push_back(std::string("partition into cells unavailable (") + e.what() +
                         "); Situations are not reported");
  }
}
}  // namespace

CompilePlan compile_plan(const formats::Environment& env, DecompositionMethod method,
                         const TransformOptions& transform) {
  CompilePlan plan;
  std::vector<PolygonDecomposition> first;  // per polygon; the partition reuses it where it was kept
  plan_polygons(env, method, plan, first);
  plan.transformation = build_transformation(plan.hull_bays.hull, plan.polygons, transform);
  plan.notes = plan.transformation.notes;
  for (std::size_t p = 0; p < plan.polygons.size(); ++p) {
    const DecompositionMethod m = chosen_method(plan, p);
    plan.methods.push_back(m);
    const bool kept = plan.transformation.chosen[p].decomposition == 0;
    plan.decompositions.push_back(kept ? std::move(first[p]) : decompose_polygon(plan.polygons[p].ring, m));
  }
  attach_partition(env, plan);
  return plan;
}

CompilePlan rebuild_plan(const formats::Environment& env, CompilePlan earlier, const TransformOptions& transform,
                         const std::vector<int>& polygons) {
  CompilePlan plan = std::move(earlier);
  plan.transformation =
      rebuild_transformation(plan.hull_bays.hull, plan.polygons, transform, plan.transformation, polygons);
  plan.notes = plan.transformation.notes;
  bool redraw = !plan.partition;
  for (const int polygon : polygons) {
    const auto p = static_cast<std::size_t>(polygon);
    const DecompositionMethod m = chosen_method(plan, p);
    if (m == plan.methods[p]) continue;
    plan.methods[p] = m;
    plan.decompositions[p] = decompose_polygon(plan.polygons[p].ring, m);
    redraw = true;
  }
  if (redraw)
    attach_partition(env, plan);
  else
    set_situations(*plan.partition, plan.transformation.steps);  // the same cells, the rebuilt steps
  return plan;
}

namespace {
/// compile's build stages in turn, each built in full: the first that builds is the one compile's
/// map starts from. The quick prediction's fallback.
CompilePlan first_stage_that_builds(const formats::Environment& env, DecompositionMethod method) {
  TransformOptions transform;
  transform.threads = default_threads();
  const std::vector<BuildStage> stages = build_stages(transform);
  for (std::size_t k = 0;; ++k) {
    transform.set(stages[k]);
    try {
      return compile_plan(env, method, transform);
    } catch (const Error& e) {
      if (k + 1 == stages.size()) throw refusal(env, transform, e);
    }
  }
}
}  // namespace

Partition decompose_as_compiled(const formats::Environment& env, DecompositionMethod method) {
  if (method != DecompositionMethod::automatic) return decompose(env, method);
  // Which decomposition collapses depends on the cells' geometry, not on their scores: one
  // choosing build decides as the first of compile's build stages that builds (see
  // BuildPurpose::decomposition_choice). Where it finds none, the stages themselves decide (a
  // concentrated profile's score can be finite where the linear one's is not).
  TransformOptions transform;
  transform.purpose = BuildPurpose::decomposition_choice;
  std::optional<CompilePlan> plan;
  try {
    plan = compile_plan(env, method, transform);
  } catch (const Error&) {
    plan = first_stage_that_builds(env, method);
  }
  if (!plan->partition) throw Error(env.path + ": " + plan->notes.back());
  return std::move(*plan->partition);
}

namespace {
/// The map of a plan without its tables: geometry, steps, decompositions, cells and stats.
formats::DmapFile untabulated_map(const formats::Environment& env, const CompilePlan& plan, const CompileOptions& o) {
  const Transformation& T = plan.transformation;
  const Ring& hull = plan.hull_bays.hull;
  const std::vector<Ring>& bays = plan.hull_bays.bays;
  const std::optional<Partition>& part = plan.partition;
  formats::DmapFile m;
  m.units = env.units;
  m.geo = env.geo;
  m.source = env.path;
  m.source_hash = env.source_hash;  // the bytes compiled, hashed when they were read
  m.generator = kCompilerGenerator;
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
  return m;
}

/// Adds the tables to an untabulated map, stored at the precision asked for.
void tabulate_map(formats::DmapFile& m, const CompileOptions& o) {
  tabulate(m, o.tabulate);
  m.precision = o.precision;
  formats::round_tables_to_precision(m);
}

/// The options of compile's built-in verification of `scope`.
CheckOptions verification_options(const CompileOptions& o, CheckScope scope) {
  CheckOptions co;
  co.samples_per_side = o.verify_samples;
  co.quadrature_n = kVerifyQuadrature;
  co.scope = scope;
  co.threads = o.tabulate.threads;
  // A failing try needs only one failure to respond to: items 4, 6.area and 8, three quarters of
  // the verification, are measured once items 1, 2 and 5 pass (so a map failing both 4 and 5 is
  // answered for 5 first).
  co.skip_costly_after_failure = true;
  return co;
}

/// The first contract metric of a verification report the map fails, if any (items 1, 2 and 5
/// before the others). Below grid 256 the table-resolution metrics are only noted.
std::optional<CheckMetric> verification_failure(const CheckReport& rep, const CompileOptions& o,
                                                const std::function<void(const std::string&)>& note) {
  const bool coarse = o.tabulate.grid_n < 256;
  for (const auto& x : rep.metrics) {
    if (x.pass || x.informational) continue;
    const bool table_metric = is_table_item(x.id);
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

/// The polygons of a plan whose maps distort most along the paths of points of F through the
/// chain: the ones to build another way.
class DistortionBlame {
 public:
  explicit DistortionBlame(const CompilePlan& plan) : maps_(plan.transformation.steps.begin(), plan.transformation.steps.end()) {
    std::map<std::pair<bool, int>, int> index;
    for (std::size_t k = 0; k < plan.polygons.size(); ++k) {
      const CollapsePolygon& cp = plan.polygons[k];
      index[{cp.bay >= 0, cp.bay >= 0 ? cp.bay : cp.obstacle}] = static_cast<int>(k);
    }
    for (const auto& step : plan.transformation.steps) {
      const auto it = index.find({step.bay >= 0, step.bay >= 0 ? step.bay : step.obstacle});
      polygon_of_step_.push_back(it == index.end() ? -1 : it->second);
    }
    log_distortion_.resize(plan.polygons.size());
  }

  /// The polygon (index into plan.polygons) whose maps distort point p most, -1 for none.
  int most_distorting(const Point2& p, Distortion kind) {
    std::fill(log_distortion_.begin(), log_distortion_.end(), 0.0);
    Point2 y = p;
    for (std::size_t i = 0; i < maps_.size(); ++i) {
      if (!maps_[i].cell_box().contains(y)) continue;  // the identity there
      Matrix2 J;
      y = maps_[i].forward(y, &J);
      const double d = std::abs(J.determinant()), smax = sigma_max(J);
      if (!(d > 0.0) || !(smax > 0.0) || polygon_of_step_[i] < 0) continue;
      log_distortion_[static_cast<std::size_t>(polygon_of_step_[i])] +=
          kind == Distortion::compression ? std::log(smax / d) : std::log(smax);
    }
    const auto worst = std::max_element(log_distortion_.begin(), log_distortion_.end());
    return worst == log_distortion_.end() || !(*worst > 0.0) ? -1 : static_cast<int>(worst - log_distortion_.begin());
  }

 private:
  std::vector<runtime::ElementaryMap> maps_;
  std::vector<int> polygon_of_step_;  // per step: the polygon it collapses
  std::vector<double> log_distortion_;
};

/// compile's search for a map that passes its own verification. The build stages
/// (build_stages) are tried in turn for the whole map; within a stage, the polygons a failed
/// verification blames are built again alone (rebuild_plan): another way (an Attempt each
/// avoids) under the score stages, with the next stage for each under the composed ones (whose
/// retries would keep the same choice), up to kMaxLocalRebuilds times.
class StagedCompile {
 public:
  StagedCompile(const formats::Environment& env, const CompileOptions& o, std::vector<std::string>* notes)
      : env_(env), o_(o), notes_(notes), stages_(build_stages(o.transform)), transform_(o.transform) {
    transform_.threads = std::max(transform_.threads, o.tabulate.threads);
    transform_.set(stages_[0]);
  }

  formats::DmapFile run() {
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      std::optional<CompilePlan> plan = build();
      if (!plan) continue;  // the stage could not be built; the next one is set
      // The exact maps are verified before the tables are made: a try that fails costs no tables.
      formats::DmapFile m = untabulated_map(env_, *plan, o_);
      std::optional<CheckMetric> failed = verify(m, CheckScope::exact);
      if (!failed) {
        tabulate_map(m, o_);
        failed = verify_tables(m);
      }
      if (!failed) {
        for (const auto& s : plan->notes) note(s);
        m.stats.compile_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return m;
      }
      refuse_float_tables(*failed);
      if (!first_failure_) first_failure_ = failure_message(*failed);
      if (!respond(std::move(*plan), *failed)) throw Error(*first_failure_);
    }
  }

 private:
  void note(const std::string& s) const {
    if (notes_) notes_->push_back(s);
  }

  void progress(const char* stage, double fraction) const {
    if (o_.tabulate.progress) o_.tabulate.progress(stage, fraction);
  }

  /// The plan of the next try: the earlier plan with its blamed polygon built again, or the whole
  /// map. nullopt when it could not be built and the next stage is set.
  /// @throws diffeomap::Error when the last stage cannot be built either
  std::optional<CompilePlan> build() {
    progress("transformation", 0.0);
    std::optional<CompilePlan> earlier = std::move(earlier_);
    earlier_.reset();
    try {
      CompilePlan plan = earlier ? rebuild_plan(env_, std::move(*earlier), transform_, rebuild_)
                                 : compile_plan(env_, o_.method, transform_);
      flush_unbuilt();
      return plan;
    } catch (const Error& e) {
      if (fall_back_unbuilt(e.what())) return std::nullopt;
      if (e.what() != unbuilt_reason_) flush_unbuilt();
      if (!first_failure_) throw;
      throw Error(*first_failure_);  // the retries ran out of ways: the verification's reason stands
    }
  }

  /// The first contract metric of `scope` the map fails, if any (verification_failure); none
  /// without CompileOptions::verify.
  ///
  /// The exact maps of a try that differs from the last in a few polygons are first measured
  /// again only next to them (recheck_map): most tries still fail, and that answers them in a
  /// fraction of a full check; its failure, measured on this try, may name another item or
  /// sample than a full check would, and so blame other polygons. A try that passes there is
  /// checked in full. Only check's default seed is verified: also verifying a second seed
  /// refused Krems (docs/performance.md).
  std::optional<CheckMetric> verify(const formats::DmapFile& m, CheckScope scope) {
    if (!o_.verify) return std::nullopt;
    progress("verify", 0.0);
    const auto noted = [this](const std::string& s) { note(s); };
    const CheckOptions co = verification_options(o_, scope);
    std::optional<CheckMetric> failed;
    if (scope == CheckScope::exact)
      if (const std::optional<CheckReport> quick = recheck_map(m, co, memory_)) failed = verification_failure(*quick, o_, noted);
    if (!failed) failed = verification_failure(check_map(m, co, memory_), o_, noted);
    progress("verify", 1.0);
    return failed;
  }

  /// The tables' verification. Where double tables miss the exact maps (item 3), the cells there
  /// are evaluated exactly (flag_missing_cells) and the tables verified again, up to
  /// kMaxTableFlagRounds times, before the polygons there are blamed: rebuilding a polygon more
  /// conservatively for its tables' sake can cost its round trip (a lake of a few hundred
  /// vertices in docs/performance.md's real places).
  std::optional<CheckMetric> verify_tables(formats::DmapFile& m) {
    std::optional<CheckMetric> failed = verify(m, CheckScope::tables);
    for (int round = 0; failed && round < kMaxTableFlagRounds; ++round) {
      const bool phi = failed->id.rfind("3.phi.", 0) == 0, inverse = failed->id.rfind("3.inv.", 0) == 0;
      if (!(phi || inverse) || failed->failing.empty() || o_.precision != formats::TablePrecision::float64) break;
      const int flagged = flag_missing_cells(m, failed->failing, inverse);
      if (flagged == 0) break;
      note(printf_string("%d table cells are pinned to exact evaluation where the tables missed contract item %s", flagged,
                         failed->id.c_str()));
      failed = verify(m, CheckScope::tables);
    }
    return failed;
  }

  /// Float tables that miss a table-accuracy item are refused: double tables would pass.
  void refuse_float_tables(const CheckMetric& failed) const {
    if (!is_table_item(failed.id) || o_.precision != formats::TablePrecision::float32) return;
    std::ostringstream why;
    why << env_.path << ": --precision float: the float tables miss contract item " << failed.id << " ("
        << failed.name << " = " << failed.value << ", limit " << failed.limit
        << "); compile with --precision double, no map written";
    throw Error(why.str());
  }

  /// The refusal after the last way failed: the item, the point of F it is blamed on
  /// (CheckMetric::where; lon/lat for a geographic environment), then check's detail.
  std::string failure_message(const CheckMetric& failed) const {
    std::ostringstream msg;
    msg << env_.path << ": the compiled map fails contract item " << failed.id;
    if (failed.where) msg << " at " << fmt_point(*failed.where, env_.geo);
    msg << " (" << failed.name << " = " << failed.value << ", limit " << failed.limit << "; " << failed.detail
        << "): this construction cannot handle the environment, no map written";
    return msg.str();
  }

  /// Sets up the try after a failed verification of `plan`: the polygons it blames alone, else
  /// the whole map with the next stage. False when no way is left.
  bool respond(CompilePlan plan, const CheckMetric& failed) {
    std::vector<int> rebuild;
    if (local_rebuilds_ < kMaxLocalRebuilds)
      for (const int blamed : blamed_polygons(plan, failed))
        if (set_local_rebuild(plan, blamed, failed.id)) rebuild.push_back(blamed);
    if (!rebuild.empty()) {
      ++local_rebuilds_;
      rebuild_ = std::move(rebuild);
      earlier_ = std::move(plan);
      return true;
    }
    return fall_back("fails contract item " + failed.id);
  }

  /// The polygons whose maps distort most along the paths of the failing samples (or the worst
  /// one), each once, in polygon order.
  static std::vector<int> blamed_polygons(const CompilePlan& plan, const CheckMetric& failed) {
    // A lost round trip (items 2 and 6.cover, whose samples must map back) is a compression's.
    const bool round_trip = failed.id.rfind("2.", 0) == 0 || failed.id == "6.cover";
    const Distortion kind = round_trip ? Distortion::compression : Distortion::stretch;
    std::vector<Point2> points = failed.failing;
    if (points.empty() && failed.where) points.push_back(*failed.where);
    DistortionBlame blame(plan);
    std::set<int> blamed;
    for (const Point2& p : points)
      if (const int k = blame.most_distorting(p, kind); k >= 0) blamed.insert(k);
    return {blamed.begin(), blamed.end()};
  }

  /// Sets a blamed polygon to be built again: another way within its stage (an Attempt to avoid,
  /// automatic decompositions under the score stages), else with the next stage for it. False
  /// when it has neither left.
  bool set_local_rebuild(const CompilePlan& plan, int blamed, const std::string& item) {
    const auto k = static_cast<std::size_t>(blamed);
    if (stage_of_.size() < plan.polygons.size()) stage_of_.resize(plan.polygons.size(), stage_);
    transform_.avoid.resize(plan.polygons.size());
    transform_.polygon_settings.resize(plan.polygons.size());
    const std::string& label = plan.polygons[k].label;
    const bool composed = stages_[stage_of_[k]].edge_score == EdgeScore::composed;
    if (!composed && o_.method == DecompositionMethod::automatic && transform_.avoid[k].size() < kMaxAttemptsAvoided) {
      transform_.avoid[k].push_back(plan.transformation.chosen[k]);
      note(label + ": rebuilt another way after the map failed contract item " + item + " next to it");
    } else if (stage_of_[k] + 1 < stages_.size()) {
      transform_.polygon_settings[k] = stages_[++stage_of_[k]];
      transform_.avoid[k].clear();
      note(label + ": rebuilt alone with " + describe(stages_[stage_of_[k]], o_.transform.point_profile) +
           " after the map failed contract item " + item + " next to it");
    } else {
      return false;
    }
    return true;
  }

  /// The whole map is built with the next stage, its polygons' retries reset.
  std::string next_stage(const std::string& why) {
    const PointProfile asked = o_.transform.point_profile;
    const std::string text = "the map built with " + describe(stages_[stage_], asked) + " " + why +
                             "; built again with " + describe(stages_[stage_ + 1], asked);
    transform_.set(stages_[++stage_]);
    transform_.avoid.clear();
    // A polygon already built with a later stage than the map's new one keeps it: what its own
    // verification found still holds.
    for (std::size_t k = 0; k < stage_of_.size(); ++k) {
      if (stage_of_[k] > stage_) continue;
      stage_of_[k] = stage_;
      transform_.polygon_settings[k].reset();
    }
    local_rebuilds_ = 0;
    earlier_.reset();
    first_failure_.reset();  // a refusal then describes the last map tried; the notes say what came before
    return text;
  }

  bool fall_back(const std::string& why) {
    if (stage_ + 1 >= stages_.size()) return false;
    flush_unbuilt();
    note(next_stage(why));
    return true;
  }

  // Stages that could not be built for one same reason are noted only once another stage is
  // built or fails otherwise: when every stage fails alike (obstacles closer than the clearance),
  // the refusal's one line says it all.
  bool fall_back_unbuilt(const std::string& reason) {
    if (stage_ + 1 >= stages_.size()) return false;
    if (reason != unbuilt_reason_) flush_unbuilt();
    unbuilt_reason_ = reason;
    unbuilt_notes_.push_back(next_stage("could not be built (" + reason + ")"));
    return true;
  }

  void flush_unbuilt() {
    for (const auto& s : unbuilt_notes_) note(s);
    unbuilt_notes_.clear();
  }

  const formats::Environment& env_;
  const CompileOptions& o_;
  std::vector<std::string>* notes_;
  const std::vector<BuildStage> stages_;
  TransformOptions transform_;
  std::size_t stage_ = 0;               // the whole map's stage
  std::vector<std::size_t> stage_of_;   // per polygon: its own stage (≥ stage_), once one was blamed
  int local_rebuilds_ = 0;              // within stage_
  std::optional<CompilePlan> earlier_;  // the plan whose rebuild_ polygons are built again next
  std::vector<int> rebuild_;
  std::optional<std::string> first_failure_;
  std::vector<std::string> unbuilt_notes_;
  std::string unbuilt_reason_;
  CheckMemory memory_;  // what the last exact verification measured, for the next try's recheck
};

formats::DmapFile compile_unlabelled(const formats::Environment& env, const CompileOptions& o,
                                     std::vector<std::string>* notes) {
  return StagedCompile(env, o, notes).run();
}

}  // namespace

}  // namespace diffeomap::mapcompiler
