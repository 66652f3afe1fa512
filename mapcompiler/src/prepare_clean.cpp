// `prepare`'s cleaning with GEOS (C API, reentrant): the obstacles only ever grow, so every
// original obstacle stays covered (the invariant of prepare.hpp). Each step is one function.
#include <geos_c.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "prepare_internal.hpp"

namespace diffeomap::mapcompiler::detail {
namespace {

/// Segments per quarter circle of the round buffers. Finer arcs put vertices a few millimetres
/// off the line through their neighbours, and the convex decomposition then cuts pieces thinner
/// than compile's clearance.
constexpr int kQuadrantSegments = 2;
/// A fill that is no bridge and smaller than this fraction of (gap/2)² repairs nothing: it is the
/// chord error of an arc drawn by an earlier closing (so `prepare` of a prepared file changes
/// nothing).
constexpr double kNegligibleFillFraction = 5e-2;
/// A fill whose inscribed disc is narrower than this fraction of the gap, and whose outline lies
/// on the obstacle for at least kCrackContactFraction of its length, is a crack (or a sliver)
/// and is filled even when it touches one obstacle only. An inner corner's fill is as thin, but
/// a third of its outline is the free arc: it repairs nothing and is left alone.
constexpr double kThinFillFraction = 0.25;
constexpr double kCrackContactFraction = 0.9;
/// Two shapes closer than this fraction of the gap touch (rounding of GEOS's overlays).
constexpr double kTouchFraction = 1e-6;
/// The free space is snapped to a grid of this fraction of the gap (1 µm for the default gap):
/// GEOS's overlays leave vertices 1e-9 m apart and spikes as narrow, whose edges the lon/lat
/// round trip can make cross. Snapping moves the boundary by under a micrometre.
constexpr double kSnapFraction = 2e-6;
/// An obstacle is simplified when a vertex lies within this fraction of the tolerance.
constexpr double kHysteresis = 0.9;
/// How often point touches left after the closing are covered and the free space recomputed.
constexpr int kPinchRepairAttempts = 3;

/// One GEOS context; geometries are owned by Geom, which frees them with it.
class Geos {
 public:
  Geos() : h_(GEOS_init_r()) {
    GEOSContext_setErrorMessageHandler_r(h_, &Geos::on_error, &message_);
  }
  ~Geos() { GEOS_finish_r(h_); }
  Geos(const Geos&) = delete;
  Geos& operator=(const Geos&) = delete;
  GEOSContextHandle_t h() const { return h_; }
  const std::string& message() const { return message_; }

 private:
  static void on_error(const char* m, void* user) { *static_cast<std::string*>(user) = m; }
  GEOSContextHandle_t h_;
  std::string message_;
};

struct GeomDeleter {
  GEOSContextHandle_t h;
  void operator()(GEOSGeometry* g) const {
    if (g) GEOSGeom_destroy_r(h, g);
  }
};
using Geom = std::unique_ptr<GEOSGeometry, GeomDeleter>;

/// The one helper set the cleaning steps share: building, taking apart and measuring geometries.
class Kit {
 public:
  /// @param grid the snap-rounding grid an overlay falls back to when floating-point noding fails
  Kit(Geos& geos, std::string path, double grid) : g_(geos), path_(std::move(path)), grid_(grid) {}

  Geom own(GEOSGeometry* g, const char* what) const {
    if (!g) throw Error(path_ + ": GEOS failed to " + what + ": " + g_.message());
    return Geom(g, GeomDeleter{g_.h()});
  }
  GEOSContextHandle_t h() const { return g_.h(); }

  GEOSGeometry* ring(const Ring& r, bool linear_ring) const {
    GEOSCoordSequence* seq = GEOSCoordSeq_create_r(h(), static_cast<unsigned>(r.size() + 1), 2);
    for (size_t i = 0; i <= r.size(); ++i) {
      const Point2& p = r[i % r.size()];
      GEOSCoordSeq_setXY_r(h(), seq, static_cast<unsigned>(i), p.x(), p.y());
    }
    return linear_ring ? GEOSGeom_createLinearRing_r(h(), seq) : GEOSGeom_createLineString_r(h(), seq);
  }
  Geom polygon(const std::vector<Ring>& rings) const {
    std::vector<GEOSGeometry*> holes;
    for (size_t k = 1; k < rings.size(); ++k) holes.push_back(ring(rings[k], true));
    return own(GEOSGeom_createPolygon_r(h(), ring(rings[0], true), holes.data(), static_cast<unsigned>(holes.size())),
               "build a polygon");
  }
  static Ring to_ring(GEOSContextHandle_t h, const GEOSGeometry* line) {
    const GEOSCoordSequence* seq = GEOSGeom_getCoordSeq_r(h, line);
    unsigned n = 0;
    GEOSCoordSeq_getSize_r(h, seq, &n);
    Ring r;
    for (unsigned i = 0; i + 1 < n; ++i) {
      double x = 0, y = 0;
      GEOSCoordSeq_getXY_r(h, seq, i, &x, &y);
      r.emplace_back(x, y);
    }
    if (signed_area(r) < 0.0) std::reverse(r.begin(), r.end());
    return r;
  }
  Ring shell_ring(const GEOSGeometry* polygon) const { return to_ring(h(), GEOSGetExteriorRing_r(h(), polygon)); }
  std::vector<Ring> hole_rings(const GEOSGeometry* polygon) const {
    std::vector<Ring> out;
    for (int k = 0; k < GEOSGetNumInteriorRings_r(h(), polygon); ++k)
      out.push_back(to_ring(h(), GEOSGetInteriorRingN_r(h(), polygon, k)));
    return out;
  }
  /// The polygon parts of any geometry, cloned (lines and points that MakeValid leaves dropped).
  std::vector<Geom> polygons(const GEOSGeometry* g) const {
    std::vector<Geom> out;
    std::function<void(const GEOSGeometry*)> walk = [&](const GEOSGeometry* x) {
      const int type = GEOSGeomTypeId_r(h(), x);
      if (type == GEOS_POLYGON) {
        if (!GEOSisEmpty_r(h(), x)) out.push_back(own(GEOSGeom_clone_r(h(), x), "copy a polygon"));
      } else if (type == GEOS_MULTIPOLYGON || type == GEOS_GEOMETRYCOLLECTION) {
        for (int i = 0; i < GEOSGetNumGeometries_r(h(), x); ++i) walk(GEOSGetGeometryN_r(h(), x, i));
      }
    };
    walk(g);
    return out;
  }
  Geom collection(std::vector<Geom> parts) const {
    std::vector<GEOSGeometry*> raw;
    for (auto& p : parts) raw.push_back(p.release());
    return own(GEOSGeom_createCollection_r(h(), GEOS_GEOMETRYCOLLECTION, raw.data(), static_cast<unsigned>(raw.size())),
               "collect geometries");
  }
  Geom clone(const GEOSGeometry* g) const { return own(GEOSGeom_clone_r(h(), g), "copy a geometry"); }
  // Overlays: GEOS's floating-point noding first; when it fails (a TopologyException on nearly
  // parallel edges), snap rounding on the grid, which is robust.
  // Results keep their polygons only: an intersection can leave lines and points where shapes
  // touch, and the next overlay refuses mixed dimensions.
  Geom unite(std::vector<Geom> parts) const {
    Geom c = collection(std::move(parts));
    if (GEOSGeometry* u = GEOSUnaryUnion_r(h(), c.get())) return polygonal(own(u, "unite the obstacles"));
    return polygonal(own(GEOSUnaryUnionPrec_r(h(), c.get(), grid_), "unite the obstacles"));
  }
  Geom difference(const GEOSGeometry* a, const GEOSGeometry* b) const {
    if (GEOSGeometry* d = GEOSDifference_r(h(), a, b)) return polygonal(own(d, "subtract"));
    return polygonal(own(GEOSDifferencePrec_r(h(), a, b, grid_), "subtract"));
  }
  Geom intersection(const GEOSGeometry* a, const GEOSGeometry* b) const {
    if (GEOSGeometry* x = GEOSIntersection_r(h(), a, b)) return polygonal(own(x, "intersect"));
    return polygonal(own(GEOSIntersectionPrec_r(h(), a, b, grid_), "intersect"));
  }
  /// g itself when it is a (multi)polygon, else a multipolygon of its polygons.
  Geom polygonal(Geom g) const {
    const int type = GEOSGeomTypeId_r(h(), g.get());
    if (type == GEOS_POLYGON || type == GEOS_MULTIPOLYGON) return g;
    std::vector<GEOSGeometry*> raw;
    for (auto& p : polygons(g.get())) raw.push_back(p.release());
    return own(GEOSGeom_createCollection_r(h(), GEOS_MULTIPOLYGON, raw.data(), static_cast<unsigned>(raw.size())),
               "collect polygons");
  }
  Geom buffer(const GEOSGeometry* a, double d) const {
    return own(GEOSBufferWithStyle_r(h(), a, d, kQuadrantSegments, GEOSBUF_CAP_ROUND, GEOSBUF_JOIN_ROUND, 5.0),
               "buffer");
  }
  double area(const GEOSGeometry* a) const {
    double v = 0.0;
    GEOSArea_r(h(), a, &v);
    return v;
  }
  double distance(const GEOSGeometry* a, const GEOSGeometry* b) const {
    double v = 0.0;
    GEOSDistance_r(h(), a, b, &v);
    return v;
  }
  bool empty(const GEOSGeometry* a) const { return GEOSisEmpty_r(h(), a) == 1; }
  Point2 interior_point(const GEOSGeometry* a) const {
    Geom p = own(GEOSPointOnSurface_r(h(), a), "find a point inside");
    double x = 0, y = 0;
    GEOSGeomGetX_r(h(), p.get(), &x);
    GEOSGeomGetY_r(h(), p.get(), &y);
    return {x, y};
  }
  const std::string& path() const { return path_; }

 private:
  Geos& g_;
  std::string path_;
  double grid_;
};

/// Accumulates one PrepareChange.
struct ChangeLog {
  PrepareChange change;
  explicit ChangeLog(std::string kind) { change.kind = std::move(kind); }
  void add(double area, const Point2& at) {
    ++change.count;
    change.area_m2 += area;
    if (area >= change.largest_area_m2) {
      change.largest_area_m2 = area;
      change.largest_at = at;
    }
  }
};

/// An obstacle shell being cleaned and the source features it came from.
struct Part {
  Geom shape;
  std::vector<int> features;
};


/// The parts' envelopes in a GEOS STRtree: which parts may touch or meet a geometry.
class PartIndex {
 public:
  PartIndex(const Kit& k, const std::vector<Part>& parts) : k_(k), parts_(parts) {
    tree_ = GEOSSTRtree_create_r(k.h(), 10);
    ids_.resize(parts.size());
    std::iota(ids_.begin(), ids_.end(), size_t{0});
    for (size_t i = 0; i < parts.size(); ++i) GEOSSTRtree_insert_r(k.h(), tree_, parts[i].shape.get(), &ids_[i]);
  }
  ~PartIndex() { GEOSSTRtree_destroy_r(k_.h(), tree_); }
  PartIndex(const PartIndex&) = delete;
  PartIndex& operator=(const PartIndex&) = delete;
  /// Parts whose envelope comes within `margin` of g's envelope, in index order.
  std::vector<size_t> near(const GEOSGeometry* g, double margin) const {
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    GEOSGeom_getXMin_r(k_.h(), g, &x0);
    GEOSGeom_getYMin_r(k_.h(), g, &y0);
    GEOSGeom_getXMax_r(k_.h(), g, &x1);
    GEOSGeom_getYMax_r(k_.h(), g, &y1);
    Geom box = k_.own(GEOSGeom_createRectangle_r(k_.h(), x0 - margin, y0 - margin, x1 + margin, y1 + margin),
                      "build an envelope");
    std::vector<size_t> out;
    GEOSSTRtree_query_r(
        k_.h(), tree_, box.get(), [](void* item, void* user) {
          static_cast<std::vector<size_t>*>(user)->push_back(*static_cast<size_t*>(item));
        },
        &out);
    std::sort(out.begin(), out.end());
    return out;
  }
  /// The sorted, distinct source features of the parts that intersect g.
  std::vector<int> features_meeting(const GEOSGeometry* g) const {
    std::vector<int> f;
    for (size_t i : near(g, 0.0))
      if (GEOSIntersects_r(k_.h(), g, parts_[i].shape.get()) == 1)
        f.insert(f.end(), parts_[i].features.begin(), parts_[i].features.end());
    std::sort(f.begin(), f.end());
    f.erase(std::unique(f.begin(), f.end()), f.end());
    return f;
  }

 private:
  const Kit& k_;
  const std::vector<Part>& parts_;
  GEOSSTRtree* tree_;
  std::vector<size_t> ids_;
};

/// The union of the parts' shapes.
Geom union_of(const Kit& k, const std::vector<Part>& parts) {
  std::vector<Geom> shapes;
  for (const auto& p : parts) shapes.push_back(k.clone(p.shape.get()));
  return k.unite(std::move(shapes));
}

/// The polygons of `united` as parts, each with the source features of the `sources` it meets.
std::vector<Part> parts_of(const Kit& k, const GEOSGeometry* united, const std::vector<Part>& sources) {
  const PartIndex index(k, sources);
  std::vector<Part> out;
  for (auto& poly : k.polygons(united)) {
    Part o{std::move(poly), {}};
    o.features = index.features_meeting(o.shape.get());
    out.push_back(std::move(o));
  }
  return out;
}

/// Step 1: each source polygon made valid, parts wholly outside the region dropped. Holes stay:
/// whether one is a courtyard nothing can reach is decided once, at the end, for the free space
/// as a whole (a wall around the whole region has the region as its hole).
std::vector<Part> valid_parts(const Kit& k, const std::vector<LocalPolygon>& polys, const GEOSGeometry* region,
                              std::vector<PrepareChange>& changes) {
  ChangeLog repaired("invalid polygons repaired (self-intersections, pinches)");
  ChangeLog outside("polygons outside the region dropped");
  std::vector<Part> out;
  for (const auto& p : polys) {
    Geom g = k.polygon(p.rings);
    if (GEOSisValid_r(k.h(), g.get()) != 1) {
      g = k.own(GEOSMakeValid_r(k.h(), g.get()), "repair a polygon");
      repaired.add(0.0, p.rings[0][0]);
    }
    for (auto& part : k.polygons(g.get())) {
      if (GEOSIntersects_r(k.h(), part.get(), region) != 1 ||
          k.area(k.intersection(part.get(), region).get()) <= 0.0) {
        outside.add(k.area(part.get()), k.interior_point(part.get()));
        continue;
      }
      out.push_back(Part{std::move(part), {p.feature}});
    }
  }
  for (auto* log : {&repaired, &outside})
    if (log->change.count) changes.push_back(log->change);
  return out;
}

/// Step 2: overlapping and touching obstacles united.
/// @param merged_kind the report's name of the change
std::vector<Part> united(const Kit& k, std::vector<Part> parts, std::vector<PrepareChange>& changes,
                         const std::string& merged_kind) {
  const size_t before = parts.size();
  // Source features: every original part whose shape lies in (intersects) the united one.
  std::vector<Part> out = parts_of(k, union_of(k, parts).get(), parts);
  if (out.size() < before) {
    ChangeLog merged(merged_kind);
    for (const auto& o : out)
      if (o.features.size() > 1) merged.add(k.area(o.shape.get()), k.interior_point(o.shape.get()));
    if (merged.change.count) changes.push_back(merged.change);
  }
  return out;
}

/// Removes the vertices of a counter-clockwise ring that turn the way `sign` says (-1: reflex, so
/// removing them only adds area; +1: convex, so removing them only removes area) and lie closer
/// than `tolerance` to the line through their neighbours, when no other vertex of the ring lies
/// in the triangle they cut (so the ring stays simple). Passes repeat until nothing changes.
Ring simplify_one_way(Ring ring, double tolerance, int sign, int& removed) {
  bool changed = true;
  while (changed && ring.size() > 3) {
    changed = false;
    for (size_t i = 0; i < ring.size() && ring.size() > 3;) {
      const size_t n = ring.size();
      const Point2 &p = ring[(i + n - 1) % n], &v = ring[i], &q = ring[(i + 1) % n];
      const double turn = cross(v - p, q - v);
      const double base = (q - p).norm();
      // An exactly collinear vertex goes either way: it changes nothing, and left in place it
      // would block (or not) other removals depending on how the ring was written.
      const bool eligible = (sign * turn > 0.0 || turn == 0.0) && base > 0.0 && std::abs(turn) / base < tolerance;
      bool blocked = false;
      if (eligible) {
        for (size_t j = 0; j < n && !blocked; ++j) {
          if (j == i || j == (i + 1) % n || j == (i + n - 1) % n) continue;
          const Point2& w = ring[j];
          const double a = cross(v - p, w - p), b = cross(q - v, w - v), c = cross(p - q, w - q);
          blocked = (a >= 0 && b >= 0 && c >= 0) || (a <= 0 && b <= 0 && c <= 0);
        }
      }
      if (eligible && !blocked) {
        ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(i));
        ++removed;
        changed = true;
      } else {
        ++i;
      }
    }
  }
  return ring;
}

/// Index of the largest of some polygons.
size_t main_polygon(const Kit& k, const std::vector<Geom>& polys) {
  size_t best = 0;
  for (size_t i = 1; i < polys.size(); ++i)
    if (k.area(polys[i].get()) > k.area(polys[best].get())) best = i;
  return best;
}

/// Whether a ring has a vertex turning the way `sign` says (-1 reflex, +1 convex, as in
/// simplify_one_way) closer than `tolerance` to the line through its neighbours.
bool has_vertex_within(const Ring& ring, int sign, double tolerance) {
  const size_t n = ring.size();
  for (size_t i = 0; i < n; ++i) {
    const Point2 &p = ring[(i + n - 1) % n], &v = ring[i], &q = ring[(i + 1) % n];
    const double turn = cross(v - p, q - v), base = (q - p).norm();
    if (sign * turn >= 0.0 && base > 0.0 && std::abs(turn) / base < tolerance) return true;
  }
  return false;
}

/// Step 3: obstacles simplified outward, so they can only grow. Reflex vertices within the
/// tolerance are removed (that only adds area). An obstacle that still has a near-collinear
/// convex vertex is first grown by the tolerance (mitred, so its corners stay corners), then
/// its vertices within half the tolerance are removed both ways: every point of the original
/// lies at least the tolerance inside the grown outline, so the simplified one still covers it
/// (checked, and united with the original where rounding says otherwise). Obstacles without
/// such vertices are left as they are, so a prepared file prepares to itself. Those that now
/// overlap are united again.
std::vector<Part> simplified_outward(const Kit& k, std::vector<Part> parts, double tolerance,
                                     std::vector<PrepareChange>& changes) {
  if (tolerance <= 0.0) return parts;
  ChangeLog log("obstacles simplified outward");
  for (auto& p : parts) {
    const Ring before = k.shell_ring(p.shape.get());
    // Hysteresis: an obstacle is simplified only when a vertex lies clearly within the
    // tolerance, so a vertex that the lon/lat round trip moves across it does not make a
    // prepared file change when it is prepared again.
    if (!has_vertex_within(before, -1, kHysteresis * tolerance) &&
        !has_vertex_within(before, +1, kHysteresis * 0.5 * tolerance))
      continue;
    int removed = 0;
    std::vector<Ring> holes = k.hole_rings(p.shape.get());
    auto with_holes = [&holes](const Ring& shell) {
      std::vector<Ring> rings{shell};
      rings.insert(rings.end(), holes.begin(), holes.end());
      return rings;
    };
    Ring after = simplify_one_way(before, tolerance, -1, removed);
    Geom g = removed ? k.polygon(with_holes(after)) : k.clone(p.shape.get());
    if (removed && GEOSisValid_r(k.h(), g.get()) != 1) {  // rounding let a removal cross an edge
      after = before;
      removed = 0;
      g = k.clone(p.shape.get());
    }
    // A near-collinear vertex either way makes the convex decomposition cut a piece thinner than
    // compile's clearance.
    if (has_vertex_within(after, -1, 0.5 * tolerance) || has_vertex_within(after, +1, 0.5 * tolerance)) {
      Geom grown = k.own(GEOSBufferWithStyle_r(k.h(), g.get(), tolerance, kQuadrantSegments, GEOSBUF_CAP_FLAT,
                                               GEOSBUF_JOIN_MITRE, 2.0),
                         "grow an obstacle");
      after = k.shell_ring(grown.get());
      holes = k.hole_rings(grown.get());  // the holes shrank by the tolerance: obstacles only grow
      // Each removal changes its neighbours' turns: alternate until neither way removes more.
      for (int before_pass = -1; before_pass != removed;) {
        before_pass = removed;
        after = simplify_one_way(after, tolerance, -1, removed);
        after = simplify_one_way(after, 0.5 * tolerance, +1, removed);
      }
      g = k.polygon(with_holes(after));
      if (GEOSisValid_r(k.h(), g.get()) != 1 || GEOSCovers_r(k.h(), g.get(), p.shape.get()) != 1) {
        std::vector<Geom> both;
        both.push_back(k.own(GEOSMakeValid_r(k.h(), g.get()), "repair an obstacle"));
        both.push_back(k.clone(p.shape.get()));
        Geom u = k.unite(std::move(both));
        auto polys = k.polygons(u.get());
        g = k.clone(polys[main_polygon(k, polys)].get());
      }
      ++removed;
    }
    if (removed == 0) continue;
    log.add(k.area(g.get()) - k.area(p.shape.get()), after.front());
    p.shape = std::move(g);
  }
  if (log.change.count == 0) return parts;
  changes.push_back(log.change);
  return parts_of(k, union_of(k, parts).get(), parts);
}

/// The union of the parts near g (within margin).
Geom obstacles_near(const Kit& k, const PartIndex& index, const std::vector<Part>& parts, const GEOSGeometry* g,
                    double margin) {
  std::vector<Geom> near;
  for (size_t i : index.near(g, margin)) near.push_back(k.clone(parts[i].shape.get()));
  return k.unite(std::move(near));
}

/// The fraction of a fill's outline that lies on (within `touch` of) the obstacles.
double contact_fraction(const Kit& k, const GEOSGeometry* fill, const GEOSGeometry* obstacles, double touch) {
  Geom outline = k.own(GEOSBoundary_r(k.h(), fill), "take a fill's outline");
  double total = 0.0, on = 0.0;
  GEOSLength_r(k.h(), outline.get(), &total);
  Geom contact = k.intersection(outline.get(), k.buffer(obstacles, touch).get());
  GEOSLength_r(k.h(), contact.get(), &on);
  return total > 0.0 ? on / total : 0.0;
}

/// Step 4: the fills of a round closing by gap/2 that repair something: those that bridge two
/// obstacles (or an obstacle and the region's edge: a gap or a point touch) and the thin ones
/// (slivers and cracks). A fill that reaches the region's edge is carried across it, so the
/// obstacle becomes a clean bay. Corner roundings that touch one obstacle are left out: they
/// repair nothing and would change a clean file.
std::vector<Geom> closing_fills(const Kit& k, const std::vector<Part>& parts, const GEOSGeometry* region, double gap,
                                std::vector<PrepareChange>& changes) {
  const double r = 0.5 * gap;
  if (r <= 0.0) return {};
  Geom obstacles = union_of(k, parts);
  Geom outside = k.difference(k.buffer(region, 4.0 * r).get(), region);
  std::vector<Geom> with_outside;
  with_outside.push_back(k.clone(obstacles.get()));
  with_outside.push_back(k.clone(outside.get()));
  Geom closed = k.buffer(k.buffer(k.unite(std::move(with_outside)).get(), r).get(), -r);
  Geom raw = k.difference(k.intersection(closed.get(), region).get(), obstacles.get());
  Geom boundary = k.own(GEOSBoundary_r(k.h(), region), "take the region's boundary");
  const double touch = kTouchFraction * gap;
  ChangeLog log("gaps, slivers and point touches closed");
  const PartIndex index(k, parts);
  std::vector<Geom> fills;
  for (auto& fill : k.polygons(raw.get())) {
    const double area = k.area(fill.get());
    if (area <= 0.0) continue;
    int touching = 0;
    for (size_t i : index.near(fill.get(), touch))
      if (touching < 2 && k.distance(fill.get(), parts[i].shape.get()) <= touch) ++touching;
    const bool at_edge = k.distance(fill.get(), boundary.get()) <= touch;
    const int contacts = touching + (at_edge ? 1 : 0);
    if (contacts == 0) continue;
    if (contacts < 2) {  // not a bridge: filled only when it is a crack
      if (area < kNegligibleFillFraction * r * r) continue;  // a bridge is filled however small
      if (!k.empty(k.buffer(fill.get(), -kThinFillFraction * gap).get())) continue;
      Geom walls = obstacles_near(k, index, parts, fill.get(), touch);
      if (at_edge) {
        std::vector<Geom> both;
        both.push_back(std::move(walls));
        both.push_back(k.clone(outside.get()));
        walls = k.unite(std::move(both));
      }
      if (contact_fraction(k, fill.get(), walls.get(), touch) < kCrackContactFraction) continue;
    }
    log.add(area, k.interior_point(fill.get()));
    if (at_edge) {
      Geom across = k.difference(k.buffer(fill.get(), r).get(), region);
      fills.push_back(k.clone(across.get()));
    }
    fills.push_back(std::move(fill));
  }
  if (log.change.count) changes.push_back(log.change);
  return fills;
}

/// The points where two rings of a polygon touch (GEOS accepts them; compile does not: the free
/// space pinches there).
std::vector<Point2> pinch_points(const Kit& k, const GEOSGeometry* polygon) {
  std::vector<Geom> rings;
  rings.push_back(k.clone(GEOSGetExteriorRing_r(k.h(), polygon)));
  for (int i = 0; i < GEOSGetNumInteriorRings_r(k.h(), polygon); ++i)
    rings.push_back(k.clone(GEOSGetInteriorRingN_r(k.h(), polygon, i)));
  std::vector<Part> parts;
  for (auto& r : rings) parts.push_back(Part{std::move(r), {}});
  const PartIndex index(k, parts);
  std::vector<Point2> out;
  for (size_t i = 0; i < parts.size(); ++i)
    for (size_t j : index.near(parts[i].shape.get(), 0.0)) {
      if (j <= i || GEOSIntersects_r(k.h(), parts[i].shape.get(), parts[j].shape.get()) != 1) continue;
      Geom x = k.own(GEOSIntersection_r(k.h(), parts[i].shape.get(), parts[j].shape.get()), "locate a touch");
      if (k.empty(x.get())) continue;  // the rings only came within rounding of each other
      Geom c = k.own(GEOSGetCentroid_r(k.h(), x.get()), "locate a touch");
      double px = 0, py = 0;
      GEOSGeomGetX_r(k.h(), c.get(), &px);
      GEOSGeomGetY_r(k.h(), c.get(), &py);
      out.emplace_back(px, py);
    }
  return out;
}

/// The free space's components: the region minus the obstacles.
std::vector<Geom> free_components(const Kit& k, const GEOSGeometry* region, const GEOSGeometry* obstacles,
                                  const std::string& path) {
  Geom free = k.difference(region, obstacles);
  std::vector<Geom> comps = k.polygons(free.get());
  if (comps.empty()) throw Error(path + ": the obstacles cover the whole region; no free space is left");
  return comps;
}

/// The obstacles with a disc of radius r at each point, logged.
Geom with_discs(const Kit& k, Geom obstacles, const std::vector<Point2>& points, double r, ChangeLog& log) {
  std::vector<Geom> grown;
  grown.push_back(std::move(obstacles));
  for (const auto& t : points) {
    Geom pt = k.own(GEOSGeom_createPointFromXY_r(k.h(), t.x(), t.y()), "build a point");
    Geom disc = k.buffer(pt.get(), r);
    log.add(k.area(disc.get()), t);
    grown.push_back(std::move(disc));
  }
  return k.unite(std::move(grown));
}

/// Index of the free component to keep: the one holding `keep`, else the largest.
size_t main_component(const Kit& k, const std::vector<Geom>& comps, const std::optional<Point2>& keep) {
  if (keep) {
    Geom pt = k.own(GEOSGeom_createPointFromXY_r(k.h(), keep->x(), keep->y()), "build a point");
    for (size_t i = 0; i < comps.size(); ++i)
      if (GEOSCovers_r(k.h(), comps[i].get(), pt.get()) == 1) return i;
    throw Error(k.path() + ": --keep point (" + std::to_string(keep->x()) + ", " + std::to_string(keep->y()) +
                ") is not in the free space after cleaning");
  }
  return main_polygon(k, comps);
}

/// Step 4b: the free space made one piece before the simplification, so that it simplifies
/// what this adds too: the components other than the main one (courtyards, pockets, parts cut
/// off) become obstacle, and point touches that the closing left (a corner meeting a corner
/// exactly) get a disc of radius gap/2.
std::vector<Part> free_space_joined(const Kit& k, std::vector<Part> parts, const GEOSGeometry* region,
                                    const CleanParams& params, const std::string& path,
                                    std::vector<PrepareChange>& changes) {
  ChangeLog discs("point touches covered by a disc of radius gap/2");
  ChangeLog pockets("courtyards and pockets not connected to the main free space filled");
  pockets.change.unreachable = true;
  for (int attempt = 0; attempt < kPinchRepairAttempts; ++attempt) {
    Geom obstacles = union_of(k, parts);
    std::vector<Geom> comps = free_components(k, region, obstacles.get(), path);
    const size_t keep = main_component(k, comps, params.keep);
    const std::vector<Point2> touches = pinch_points(k, comps[keep].get());
    if (touches.empty() && comps.size() == 1) break;
    std::vector<Geom> grown;
    grown.push_back(with_discs(k, std::move(obstacles), touches, 0.5 * std::max(params.gap, params.clearance), discs));
    for (size_t i = 0; i < comps.size(); ++i) {
      if (i == keep) continue;
      pockets.add(k.area(comps[i].get()), k.interior_point(comps[i].get()));
      grown.push_back(std::move(comps[i]));
    }
    parts = parts_of(k, k.unite(std::move(grown)).get(), parts);
  }
  for (auto* log : {&discs, &pockets})
    if (log->change.count) changes.push_back(log->change);
  return parts;
}

/// One entry per kind, in first-seen order: the rounds above log a kind more than once.
std::vector<PrepareChange> merged_by_kind(const std::vector<PrepareChange>& changes) {
  std::vector<PrepareChange> out;
  for (const auto& c : changes) {
    auto it = std::find_if(out.begin(), out.end(), [&](const PrepareChange& o) { return o.kind == c.kind; });
    if (it == out.end()) {
      out.push_back(c);
      continue;
    }
    it->count += c.count;
    it->area_m2 += c.area_m2;
    if (c.largest_area_m2 > it->largest_area_m2) {
      it->largest_area_m2 = c.largest_area_m2;
      it->largest_at = c.largest_at;
    }
  }
  return out;
}

}  // namespace

std::vector<Ring> simpler_cover(const Ring& ring, double tolerance, const std::string& path) {
  Geos geos;
  Kit k(geos, path, kSnapFraction * std::max(tolerance, 1e-3));
  Geom g = k.polygon({ring});
  Geom cover;
  if (std::isinf(tolerance)) {
    cover = k.own(GEOSConvexHull_r(k.h(), g.get()), "take a convex hull");
  } else {
    Geom grown = k.own(GEOSBufferWithStyle_r(k.h(), g.get(), tolerance, kQuadrantSegments, GEOSBUF_CAP_FLAT,
                                             GEOSBUF_JOIN_MITRE, 2.0),
                       "grow an obstacle");
    Geom simple = k.own(GEOSTopologyPreserveSimplify_r(k.h(), grown.get(), 0.5 * tolerance), "simplify an obstacle");
    std::vector<Geom> both;
    both.push_back(std::move(simple));
    both.push_back(k.clone(g.get()));
    cover = k.unite(std::move(both));
  }
  std::vector<Ring> out;
  for (auto& p : k.polygons(cover.get())) out.push_back(k.shell_ring(p.get()));
  return out;
}

std::optional<Ring> bay_polygon(const Ring& region, const Point2& near, const std::string& path) {
  Geos geos;
  Kit k(geos, path, 1e-9);
  Geom q = k.polygon({region});
  Geom hull = k.own(GEOSConvexHull_r(k.h(), q.get()), "take a convex hull");
  Geom bays = k.difference(hull.get(), q.get());
  Geom pt = k.own(GEOSGeom_createPointFromXY_r(k.h(), near.x(), near.y()), "build a point");
  std::optional<Ring> best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (auto& b : k.polygons(bays.get())) {
    const double d = k.distance(b.get(), pt.get());
    if (d < best_distance) {
      best_distance = d;
      best = k.shell_ring(b.get());
    }
  }
  return best;
}

CleanResult clean(const Ring& region_ring, const std::vector<LocalPolygon>& polys, const CleanParams& params,
                  const std::string& path, const std::vector<LocalPolygon>& covers) {
  Geos geos;
  const double grid = kSnapFraction * std::max(params.gap, params.clearance);
  Kit k(geos, path, grid);
  CleanResult result;
  Geom region = k.polygon({region_ring});
  if (GEOSisValid_r(k.h(), region.get()) != 1) {
    auto parts = k.polygons(k.own(GEOSMakeValid_r(k.h(), region.get()), "repair the region").get());
    if (parts.empty()) throw Error(path + ": the region has no area");
    const size_t best = main_component(k, parts, std::nullopt);
    region = k.polygon({k.shell_ring(parts[best].get())});
    result.changes.push_back({"region repaired (self-intersections or pinches)", 1, 0.0, 0.0, region_ring.front()});
  }
  // The region's outline simplified inward (it only shrinks): a staircase of grid cells keeps
  // its inner corners, on the diagonal.
  if (params.simplify > 0.0) {
    int removed = 0;
    const Ring inward = simplify_one_way(k.shell_ring(region.get()), params.simplify, +1, removed);
    Geom simplified = k.polygon({inward});
    if (removed > 0 && GEOSisValid_r(k.h(), simplified.get()) == 1) {
      result.changes.push_back({"region simplified inward (vertices removed)", removed,
                                k.area(simplified.get()) - k.area(region.get()), 0.0, inward.front()});
      region = std::move(simplified);
    }
  }
  std::vector<LocalPolygon> all_polys = polys;
  all_polys.insert(all_polys.end(), covers.begin(), covers.end());
  std::vector<Part> parts = valid_parts(k, all_polys, region.get(), result.changes);
  // The union of the originals, for the coverage check at the end.
  std::vector<Geom> originals;
  for (const auto& p : polys) {
    Geom g = k.polygon(p.rings);
    if (GEOSisValid_r(k.h(), g.get()) != 1) g = k.own(GEOSMakeValid_r(k.h(), g.get()), "repair a polygon");
    for (auto& part : k.polygons(g.get())) originals.push_back(std::move(part));
  }
  Geom original = k.unite(std::move(originals));
  result.free_area_before = k.area(region.get()) - k.area(k.intersection(original.get(), region.get()).get());

  parts = united(k, std::move(parts), result.changes, "overlapping or touching obstacles united");
  std::vector<Geom> all;
  for (const auto& p : parts) all.push_back(k.clone(p.shape.get()));
  for (auto& f : closing_fills(k, parts, region.get(), params.gap, result.changes)) all.push_back(std::move(f));
  // The fills' merges are reported as fills. The second union is not a no-op: it normalises where
  // GEOS starts each ring, and the simplification's greedy order depends on that.
  const std::vector<Part> filled = parts_of(k, k.unite(std::move(all)).get(), parts);
  parts = parts_of(k, union_of(k, filled).get(), filled);
  // The simplification can cut off a pocket, whose filling then needs simplifying in turn.
  for (int round = 0; round < kPinchRepairAttempts; ++round) {
    const size_t logged = result.changes.size();
    parts = free_space_joined(k, std::move(parts), region.get(), params, path, result.changes);
    if (round > 0 && result.changes.size() == logged) break;
    parts = simplified_outward(k, std::move(parts), params.simplify, result.changes);
  }
  Geom obstacles = union_of(k, parts);

  // Step 5: one free component; the others (pockets, cut-off parts) become obstacle. Rings of it
  // that still touch at a point (rare: the simplification made the contact) get a disc there.
  ChangeLog pinches("remaining point touches covered by a disc of radius gap/2");
  std::vector<Geom> comps;
  size_t keep = 0;
  for (int attempt = 0;; ++attempt) {
    comps = free_components(k, region.get(), obstacles.get(), path);
    keep = main_component(k, comps, params.keep);
    const std::vector<Point2> touches = pinch_points(k, comps[keep].get());
    if (touches.empty() || attempt == kPinchRepairAttempts) break;
    obstacles = with_discs(k, std::move(obstacles), touches, 0.5 * std::max(params.gap, params.clearance), pinches);
  }
  if (pinches.change.count) result.changes.push_back(pinches.change);
  {
    Geom snapped = k.own(GEOSGeom_setPrecision_r(k.h(), comps[keep].get(), grid, 0), "snap the free space");
    std::vector<Geom> parts_of_main = k.polygons(snapped.get());
    if (parts_of_main.empty()) throw Error(path + ": the obstacles cover the whole region; no free space is left");
    const size_t best = main_component(k, parts_of_main, params.keep);
    comps[keep] = std::move(parts_of_main[best]);
  }
  ChangeLog pockets("pockets left by the simplification filled");
  pockets.change.unreachable = true;
  for (size_t i = 0; i < comps.size(); ++i)
    if (i != keep) pockets.add(k.area(comps[i].get()), k.interior_point(comps[i].get()));
  if (pockets.change.count) result.changes.push_back(pockets.change);
  const GEOSGeometry* main = comps[keep].get();

  // Step 6: the region with its bays, the holes as obstacles (small ones dropped on request).
  result.region = k.shell_ring(main);
  ChangeLog small("obstacles smaller than --min-area dropped");
  for (const auto& hole : k.hole_rings(main)) {
    const double a = std::abs(signed_area(hole));
    if (a < params.min_area) {
      small.add(-a, hole.front());
      continue;
    }
    result.obstacles.push_back(hole);
  }
  if (small.change.count) result.changes.push_back(small.change);
  const PartIndex index(k, parts);
  for (const auto& hole : result.obstacles) result.features.push_back(index.features_meeting(k.polygon({hole}).get()));
  Geom out_free = k.polygon([&] {
    std::vector<Ring> rings{result.region};
    rings.insert(rings.end(), result.obstacles.begin(), result.obstacles.end());
    return rings;
  }());
  result.free_area_after = k.area(out_free.get());
  result.changes = merged_by_kind(result.changes);
  double perimeter = 0.0;
  GEOSLength_r(k.h(), out_free.get(), &perimeter);
  result.coverage_tolerance = perimeter * grid;
  result.uncovered_area = params.min_area > 0.0 ? 0.0 : k.area(k.intersection(original.get(), out_free.get()).get());
  return result;
}

}  // namespace diffeomap::mapcompiler::detail
