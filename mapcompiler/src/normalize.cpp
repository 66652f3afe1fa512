// Geometric validation and normalisation of environments with CGAL's exact predicates
// (Epick: exact predicates on the file's doubles) and exact Boolean operations (Epeck).
// This is one of the few CGAL-heavy translation units (Boolean_set_operations_2).
#include "diffeomap/mapcompiler/normalize.hpp"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>
#include <algorithm>
#include <numeric>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/place.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/text.hpp"

namespace diffeomap::mapcompiler {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using KP = K::Point_2;
using KS = K::Segment_2;
using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using EPolygon = CGAL::Polygon_2<EK>;
using EPolygonWithHoles = CGAL::Polygon_with_holes_2<EK>;
using EPolygonSet = CGAL::Polygon_set_2<EK>;

KP kp(const Point2& p) { return KP(p.x(), p.y()); }

/// A place for messages: local coordinates, and lon/lat for a geographic environment.
std::string fmt(const Point2& p, const std::optional<formats::GeoFrame>& geo = std::nullopt) {
  return formats::format_place(p, geo);
}

/// One message for all problems of one kind: the first, the fix, and (when there are more) the
/// count and the first ten, one per line. @param problems complete messages
std::string combined(const std::vector<std::string>& problems, const std::string& kind, const std::string& fix) {
  return with_listing(problems.front() + (fix.empty() ? "" : "; " + fix), problems, kind);
}

/// The `prepare` options that repair what a check found.
const char* const kFixPinch = "mapcompiler prepare closes such contacts (--gap, default 0.5 m)";
const char* const kFixRing = "mapcompiler prepare repairs such rings (GEOS make-valid)";
const char* const kFixPocket = "mapcompiler prepare fills them and keeps the largest part (or --keep)";

/// A ring being cleaned, remembering each vertex's index in the source file.
struct Tracked {
  std::vector<Point2> pts;
  std::vector<int> src;
};

/// Removes repeated and collinear vertices with exact predicates; rejects spikes.
/// @param label "path: feature F ring R" for messages
/// @param dropped incremented by the number of vertices removed
Tracked clean(const std::vector<Point2>& in, const std::string& label, int& dropped) {
  const std::string zero_area = label + ": fewer than three distinct, non-collinear vertices (zero area)";
  // A ring whose vertices all lie on one line has zero area, whatever its order: say so before
  // the pass below, which would otherwise report a spike or zero area depending on the start
  // vertex and the winding.
  {
    size_t j = 1;
    while (j < in.size() && kp(in[j]) == kp(in[0])) ++j;
    bool all_collinear = true;
    for (size_t k = j + 1; k < in.size() && all_collinear; ++k) {
      all_collinear = CGAL::orientation(kp(in[0]), kp(in[j]), kp(in[k])) == CGAL::COLLINEAR;
    }
    if (all_collinear) throw Error(zero_area);
  }
  // One pass with a stack, then the wrap-around: linear in the ring size (restarting a scan after
  // every removal was quadratic, seconds for a 100k-vertex coastline). The vertices left are the
  // same whatever the removal order: exactly the corners of the ring.
  auto must_drop = [&](size_t a, size_t b, size_t c) {
    const KP prev = kp(in[a]);
    const KP cur = kp(in[b]);
    const KP next = kp(in[c]);
    if (cur == next) return true;  // repeated vertex
    if (CGAL::orientation(prev, cur, next) != CGAL::COLLINEAR) return false;
    if (prev == cur || CGAL::collinear_are_ordered_along_line(prev, cur, next)) {
      return true;  // collinear (or repeated) vertex on a straight edge
    }
    throw Error(label + " vertex " + std::to_string(b) + ": the ring doubles back on itself at " +
                fmt(in[b]) + " (zero-width spike)");
  };
  std::vector<size_t> st;
  st.reserve(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    st.push_back(i);
    while (st.size() >= 3 && must_drop(st[st.size() - 3], st[st.size() - 2], st.back())) {
      st.erase(st.end() - 2);
      ++dropped;
    }
  }
  bool changed = true;
  while (changed && st.size() >= 3) {
    changed = false;
    const size_t m = st.size();
    if (must_drop(st[m - 2], st[m - 1], st[0])) {
      st.pop_back();
      ++dropped;
      changed = true;
    } else if (must_drop(st[m - 1], st[0], st[1])) {
      st.erase(st.begin());
      ++dropped;
      changed = true;
    }
  }
  if (st.size() < 3) throw Error(zero_area);
  Tracked t;
  for (size_t i : st) {
    t.pts.push_back(in[i]);
    t.src.push_back(static_cast<int>(i));
  }
  return t;
}

/// One edge of a labelled ring, for the intersection sweep.
struct Edge {
  int ring;
  int index;  // edge from vertex index to index+1 (in the cleaned ring)
  double xmin, xmax;
};

/// Reports the first improper contact among a set of rings: two non-adjacent edges of one ring
/// that meet (self-intersection or pinch), or two edges of different rings that meet.
/// Exact predicates throughout; a bounding-box sweep keeps it near O(n log n) for sane input.
/// @param what_if_between problem text for a contact between two rings
/// @param what_if_same problem text for a contact within one ring ("" = self-intersection / pinch)
/// All contacts are collected and reported in one message (combined()).
/// @param geo the environment's frame, for lon/lat in messages
/// @param fix the prepare option that repairs such contacts
void check_rings(const std::vector<const Tracked*>& rings, const std::vector<std::string>& labels,
                 const std::string& what_if_between, const std::string& what_if_same,
                 const std::optional<formats::GeoFrame>& geo, const std::string& fix) {
  std::vector<std::string> problems;
  std::vector<std::string> places;  // one contact point is reported once, whichever edges meet there
  std::vector<Edge> edges;
  for (size_t r = 0; r < rings.size(); ++r) {
    const auto& p = rings[r]->pts;
    for (size_t i = 0; i < p.size(); ++i) {
      const Point2& a = p[i];
      const Point2& b = p[(i + 1) % p.size()];
      edges.push_back({static_cast<int>(r), static_cast<int>(i), std::min(a.x(), b.x()),
                       std::max(a.x(), b.x())});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) { return a.xmin < b.xmin; });
  auto seg = [&](const Edge& e) {
    const auto& p = rings[e.ring]->pts;
    return KS(kp(p[e.index]), kp(p[(e.index + 1) % p.size()]));
  };
  std::vector<size_t> active;
  for (size_t k = 0; k < edges.size(); ++k) {
    const Edge& e = edges[k];
    active.erase(std::remove_if(active.begin(), active.end(),
                                [&](size_t a) { return edges[a].xmax < e.xmin; }),
                 active.end());
    const KS s = seg(e);
    for (size_t a : active) {
      const Edge& f = edges[a];
      const KS t = seg(f);
      if (e.ring == f.ring) {
        const int n = static_cast<int>(rings[e.ring]->pts.size());
        const int d = (e.index - f.index + n) % n;
        if (d == 1 || d == n - 1) continue;  // adjacent edges share one vertex by construction
      }
      if (!CGAL::do_intersect(s, t)) continue;
      // Name the contact: a vertex touching an edge (pinch) or two edges crossing.
      std::ostringstream m;
      auto vertex_label = [&](const Edge& g, int end) {
        const auto& pts = rings[g.ring]->pts;
        const int v = (g.index + end) % static_cast<int>(pts.size());
        return std::make_pair(rings[g.ring]->src[v], pts[v]);
      };
      std::string detail;
      for (int end = 0; end < 2 && detail.empty(); ++end) {
        auto [src, p] = vertex_label(e, end);
        if (t.has_on(kp(p))) detail = "vertex " + std::to_string(src) + " at " + fmt(p, geo);
      }
      for (int end = 0; end < 2 && detail.empty(); ++end) {
        auto [src, p] = vertex_label(f, end);
        if (s.has_on(kp(p))) detail = "vertex " + std::to_string(src) + " at " + fmt(p, geo);
      }
      if (!detail.empty()) {
        const std::string place = detail.substr(detail.find("at "));  // the point, not the vertex's name
        if (std::find(places.begin(), places.end(), place) != places.end()) continue;
        places.push_back(place);
      }
      if (detail.empty() && geo && e.ring != f.ring) {  // a crossing: where it is
        const auto x = CGAL::intersection(s, t);
        if (const KP* q = x ? boost::get<KP>(&*x) : nullptr) detail = "at " + fmt(Point2(q->x(), q->y()), geo);
      }
      if (e.ring == f.ring) {
        const Edge& first = e.index < f.index ? e : f;
        const Edge& second = e.index < f.index ? f : e;
        m << labels[e.ring] << " edge " << rings[e.ring]->src[first.index] << " and edge "
          << rings[e.ring]->src[second.index] << ": ";
        if (!what_if_same.empty()) {
          m << what_if_same << (detail.empty() ? "" : " (" + detail + ")");
        } else {
          m << (detail.empty() ? "self-intersection (edges cross)"
                               : "self-intersection (pinch: " + detail + " touches another edge)");
        }
      } else {
        const Edge& a1 = e.ring < f.ring ? e : f;
        const Edge& b1 = e.ring < f.ring ? f : e;
        m << labels[a1.ring] << " edge " << rings[a1.ring]->src[a1.index] << " and "
          << labels[b1.ring].substr(labels[b1.ring].find(": ") + 2) << " edge "
          << rings[b1.ring]->src[b1.index] << ": " << what_if_between
          << (detail.empty() ? "" : " (" + detail + ")");
      }
      problems.push_back(m.str());
    }
    active.push_back(k);
  }
  if (!problems.empty()) throw Error(combined(problems, "contacts", fix));
}

/// True when ring `a` lies in the open interior of ring `b` (both simple): every vertex strictly
/// inside and no edge of `a` meeting an edge of `b`. Exact predicates; only used for messages.
bool strictly_inside(const Tracked& a, const Tracked& b) {
  std::vector<KP> poly;
  for (const auto& q : b.pts) poly.push_back(kp(q));
  for (const auto& q : a.pts) {
    if (CGAL::bounded_side_2(poly.begin(), poly.end(), kp(q), K()) != CGAL::ON_BOUNDED_SIDE) {
      return false;
    }
  }
  for (size_t i = 0; i < a.pts.size(); ++i) {
    const KS s(kp(a.pts[i]), kp(a.pts[(i + 1) % a.pts.size()]));
    for (size_t j = 0; j < b.pts.size(); ++j) {
      if (CGAL::do_intersect(s, KS(poly[j], poly[(j + 1) % poly.size()]))) return false;
    }
  }
  return true;
}

Tracked clean_and_check(const formats::SourceRing& r, const std::string& path, int& dropped,
                        const std::optional<formats::GeoFrame>& geo) {
  const std::string label = path + ": " + r.where();
  Tracked t = clean(r.points, label, dropped);
  check_rings({&t}, {label}, "", "", geo, "");
  // Counter-clockwise: the orientation of a simple polygon is that of its lowest-leftmost
  // vertex's corner, decided exactly.
  size_t lo = 0;
  for (size_t i = 1; i < t.pts.size(); ++i) {
    if (t.pts[i].x() < t.pts[lo].x() ||
        (t.pts[i].x() == t.pts[lo].x() && t.pts[i].y() < t.pts[lo].y())) {
      lo = i;
    }
  }
  const size_t n = t.pts.size();
  if (CGAL::orientation(kp(t.pts[(lo + n - 1) % n]), kp(t.pts[lo]), kp(t.pts[(lo + 1) % n])) ==
      CGAL::CLOCKWISE) {
    std::reverse(t.pts.begin(), t.pts.end());
    std::reverse(t.src.begin(), t.src.end());
  }
  return t;
}

EPolygon to_exact(const Tracked& t) {
  EPolygon p;
  for (const auto& q : t.pts) p.push_back(EK::Point_2(q.x(), q.y()));
  return p;
}

Tracked from_exact(const EPolygon& p, bool reverse) {
  Tracked t;
  for (auto v = p.vertices_begin(); v != p.vertices_end(); ++v) {
    t.pts.emplace_back(CGAL::to_double(v->x()), CGAL::to_double(v->y()));
  }
  if (reverse) std::reverse(t.pts.begin(), t.pts.end());
  t.src.resize(t.pts.size());
  std::iota(t.src.begin(), t.src.end(), 0);
  return t;
}

std::string join_features(const std::vector<int>& f) {
  std::string s;
  for (size_t i = 0; i < f.size(); ++i) s += (i ? ", " : "") + std::to_string(f[i]);
  return s;
}

/// The input rings, cleaned and checked one by one.
struct CleanInput {
  Tracked region;
  std::vector<Tracked> obstacles;  ///< one per raw obstacle
  int dropped = 0;                 ///< repeated or collinear vertices removed
};

/// Every ring's defects are collected and reported together (combined()).
CleanInput clean_input(const formats::RawEnvironment& raw) {
  CleanInput in;
  std::vector<std::string> problems;
  auto checked = [&](const formats::SourceRing& r) {
    try {
      return clean_and_check(r, raw.path, in.dropped, raw.geo);
    } catch (const Error& e) {
      problems.push_back(e.what());
      return Tracked{};
    }
  };
  in.region = checked(raw.region);
  in.obstacles.reserve(raw.obstacles.size());
  for (const auto& o : raw.obstacles) in.obstacles.push_back(checked(o));
  if (!problems.empty()) throw Error(combined(problems, "invalid rings", kFixRing));
  return in;
}

/// The obstacles responsible for a free space that is empty or falls apart (at most five named):
/// all of them, or only those reaching the region boundary (only they can split it).
std::string obstacle_list(const formats::RawEnvironment& raw, const CleanInput& in, bool only_reaching_boundary) {
  std::string list;
  int listed = 0, more = 0;
  for (size_t i = 0; i < in.obstacles.size(); ++i) {
    if (only_reaching_boundary && strictly_inside(in.obstacles[i], in.region)) continue;
    if (listed < 5) {
      list += (listed ? ", " : "") + raw.obstacles[i].where();
      ++listed;
    } else {
      ++more;
    }
  }
  if (more > 0) list += " and " + std::to_string(more) + " more";
  return list;
}

/// Exact Boolean operations: free space = region minus the union of the obstacles, which must be
/// one connected part. @throws Error naming the obstacles otherwise
EPolygonWithHoles free_space_of(const formats::RawEnvironment& raw, const CleanInput& in) {
  const std::string& path = raw.path;
  const EPolygon eregion = to_exact(in.region);
  std::vector<EPolygon> eobst;
  for (size_t i = 0; i < in.obstacles.size(); ++i) {
    eobst.push_back(to_exact(in.obstacles[i]));
    if (!CGAL::do_intersect(eregion, eobst.back())) {
      throw Error(path + ": " + raw.obstacles[i].where() +
                  ": obstacle lies wholly outside the region");
    }
  }
  EPolygonSet free_set(eregion);
  if (!eobst.empty()) {
    EPolygonSet united;
    united.join(eobst.begin(), eobst.end());
    free_set.difference(united);
  }
  std::vector<EPolygonWithHoles> parts;
  free_set.polygons_with_holes(std::back_inserter(parts));
  if (parts.empty()) {
    throw Error(path + ": " + raw.region.where() + ": the obstacles (" + obstacle_list(raw, in, false) +
                ") cover the whole region; no free space is left");
  }
  if (parts.size() > 1) {
    const std::string reaching = obstacle_list(raw, in, true);
    // The largest part is the search region; each other one is located by a point inside it.
    std::sort(parts.begin(), parts.end(), [](const EPolygonWithHoles& a, const EPolygonWithHoles& b) {
      return CGAL::to_double(a.outer_boundary().area()) > CGAL::to_double(b.outer_boundary().area());
    });
    std::vector<std::string> pockets;
    for (size_t i = 1; i < parts.size(); ++i) {
      const Tracked outer = from_exact(parts[i].outer_boundary(), false);
      std::ostringstream m;
      m.precision(4);
      m << "a part of " << std::abs(signed_area(outer.pts)) << " " << formats::to_string(raw.units)
        << "^2 at " << fmt(point_inside(outer.pts), raw.geo);
      pockets.push_back(m.str());
    }
    std::string m = path + ": the obstacles split the free space into " + std::to_string(parts.size()) +
                    " disconnected parts; a search region must be connected (" +
                    (reaching.empty() ? (in.obstacles.size() <= 5 ? "the obstacles " + obstacle_list(raw, in, false) +
                                                                        " enclose a pocket"
                                                                  : std::string("obstacles enclose pockets"))
                                      : "obstacles reaching the region boundary: " + reaching) +
                    "); " + kFixPocket;
    if (pockets.size() == 1) throw Error(m + " (cut off: " + pockets.front() + ")");
    throw Error(with_listing(m, pockets, "cut-off parts"));
  }
  return parts.front();
}

/// The free space's rings back in doubles, cleaned again (rounded intersection points may add
/// collinear vertices): the region boundary first, then one ring per hole.
struct FreeRings {
  std::vector<Tracked> rings;
  std::vector<std::string> labels;  ///< "PATH: region boundary", "PATH: obstacle H"
};

FreeRings free_rings(const std::string& path, const EPolygonWithHoles& pwh) {
  FreeRings out;
  int dropped_after = 0;
  auto add_ring = [&](const EPolygon& p, bool reverse, const std::string& label) {
    Tracked t = from_exact(p, reverse);
    Tracked c = clean(t.pts, path + ": " + label, dropped_after);
    out.rings.push_back(std::move(c));
    out.labels.push_back(path + ": " + label);
  };
  add_ring(pwh.outer_boundary(), pwh.outer_boundary().orientation() == CGAL::CLOCKWISE,
           "region boundary");
  int h = 0;
  for (auto it = pwh.holes_begin(); it != pwh.holes_end(); ++it, ++h) {
    add_ring(*it, it->orientation() == CGAL::CLOCKWISE, "obstacle " + std::to_string(h));
  }
  return out;
}

/// Which source features form each final ring (index 0, the region, holds none).
struct Provenance {
  std::vector<std::vector<int>> features;  ///< source feature indices per ring
  std::vector<std::vector<size_t>> sources;  ///< source obstacles united into each ring
  std::vector<bool> in_hole;               ///< per source obstacle: it is part of a final obstacle
};

/// A source obstacle lies in the closure of exactly one final obstacle (or is part of a bay). A
/// single vertex does not decide it: one vertex may lie on the boundary of a second obstacle that
/// merely touches it there. So the obstacle goes to the hole ring holding all its vertices in its
/// closure, or at least one strictly inside (robust to the rounding of intersection vertices).
Provenance provenance(const formats::RawEnvironment& raw, const std::vector<Tracked>& obstacles,
                      const std::vector<Tracked>& rings) {
  Provenance pv;
  pv.features.resize(rings.size());
  pv.in_hole.assign(obstacles.size(), false);
  pv.sources.resize(rings.size());
  std::vector<std::vector<KP>> hole_polys(rings.size());
  std::vector<CGAL::Bbox_2> hole_boxes(rings.size());
  for (size_t r = 1; r < rings.size(); ++r) {
    for (const auto& q : rings[r].pts) hole_polys[r].push_back(kp(q));
    hole_boxes[r] = CGAL::bbox_2(hole_polys[r].begin(), hole_polys[r].end());
  }
  for (size_t i = 0; i < obstacles.size(); ++i) {
    size_t best = 0;
    size_t best_closed = 0;
    bool best_inside = false;
    for (size_t r = 1; r < rings.size(); ++r) {
      size_t closed = 0;
      bool inside = false;
      for (const auto& q : obstacles[i].pts) {
        const CGAL::Bbox_2& box = hole_boxes[r];  // doubles of the input: exact comparisons
        if (q.x() < box.xmin() || q.x() > box.xmax() || q.y() < box.ymin() || q.y() > box.ymax()) {
          continue;
        }
        const auto side =
            CGAL::bounded_side_2(hole_polys[r].begin(), hole_polys[r].end(), kp(q), K());
        if (side != CGAL::ON_UNBOUNDED_SIDE) ++closed;
        if (side == CGAL::ON_BOUNDED_SIDE) inside = true;
      }
      if (closed > best_closed || (closed == best_closed && inside && !best_inside)) {
        best = r;
        best_closed = closed;
        best_inside = inside;
      }
    }
    if (best > 0 && (best_closed == obstacles[i].pts.size() || best_inside)) {
      pv.sources[best].push_back(i);
      auto& f = pv.features[best];
      if (std::find(f.begin(), f.end(), raw.obstacles[i].feature) == f.end()) {
        f.push_back(raw.obstacles[i].feature);
      }
      pv.in_hole[i] = true;
    }
  }
  return pv;
}

/// The final rings checked once more as a whole: simple, pairwise disjoint, no pinch. They are
/// labelled with their source features: these rings are results of the Boolean operations, so a
/// contact within one of them is a pinch of the free space made by the obstacles (e.g. a bay
/// whose tip touches the opposite boundary), never a self-intersection in the file.
void check_free_rings(const formats::RawEnvironment& raw, const FreeRings& final_rings, const Provenance& pv) {
  const std::string& path = raw.path;
  std::vector<std::string> labels = final_rings.labels;
  for (size_t r = 1; r < final_rings.rings.size(); ++r) {
    labels[r] = path + ": obstacle (feature " + join_features(pv.features[r]) + ")";
  }
  std::string bays;
  for (size_t i = 0; i < pv.in_hole.size(); ++i) {
    if (!pv.in_hole[i]) bays += (bays.empty() ? "" : ", ") + raw.obstacles[i].where();
  }
  if (!bays.empty()) labels[0] = path + ": region boundary with the bays of " + bays;
  std::vector<const Tracked*> ptrs;
  for (const auto& r : final_rings.rings) ptrs.push_back(&r);
  check_rings(ptrs, labels,
              "touch at a single point, so the free space pinches there; move them apart or "
              "make them overlap",
              "touches itself at a single point, so the free space pinches there; move the "
              "obstacles apart or make them overlap",
              raw.geo, kFixPinch);
}

/// The final obstacles, named after their first source feature, with a warning for every union
/// and every bay.
void add_obstacles(const formats::RawEnvironment& raw, const std::vector<Tracked>& rings, const Provenance& pv,
                   formats::Environment& env) {
  const std::string& path = raw.path;
  for (size_t r = 1; r < rings.size(); ++r) {
    formats::Obstacle o;
    o.ring = rings[r].pts;
    o.features = pv.features[r];
    for (size_t i = 0; i < raw.obstacles.size(); ++i) {
      if (!pv.features[r].empty() && raw.obstacles[i].feature == pv.features[r].front()) {
        o.name = raw.obstacles[i].name;
        break;
      }
    }
    // The tallest source's height; unknown when any source's height is.
    o.height_m = 0.0;
    for (size_t src : pv.sources[r]) {
      const auto& h = raw.obstacles[src].height_m;
      o.height_m = h && o.height_m ? std::optional<double>(std::max(*h, *o.height_m)) : std::nullopt;
    }
    if (pv.sources[r].empty()) o.height_m.reset();
    // Counted by source ring, not by feature: the holes of one Polygon feature and the rings
    // of a WKT file share a feature index.
    if (pv.sources[r].size() > 1) {
      std::string list;
      for (size_t k = 0; k < pv.sources[r].size(); ++k) {
        list += (k ? ", " : "") + raw.obstacles[pv.sources[r][k]].where();
      }
      env.warnings.push_back(path + ": obstacles (" + list +
                             ") overlap or touch and were united into one");
    }
    env.obstacles.push_back(std::move(o));
  }
  for (size_t i = 0; i < pv.in_hole.size(); ++i) {
    if (!pv.in_hole[i]) {
      env.warnings.push_back(path + ": " + raw.obstacles[i].where() +
                             ": obstacle touches or crosses the region boundary and was cut "
                             "out of the region as a bay");
    }
  }
}

}  // namespace

formats::Environment normalize_environment(const formats::RawEnvironment& raw) {
  const std::string& path = raw.path;
  formats::Environment env;
  env.path = path;
  env.source_hash = raw.source_hash;
  env.units = raw.units;
  env.geo = raw.geo;
  env.prepared_for_height_m = raw.prepared_for_height_m;
  env.prepared = raw.prepared;
  env.warnings = raw.warnings;

  const CleanInput in = clean_input(raw);
  if (in.dropped > 0) {
    env.warnings.push_back(path + ": removed " + std::to_string(in.dropped) +
                           " repeated or collinear vertices");
  }
  const FreeRings final_rings = free_rings(path, free_space_of(raw, in));
  const Provenance pv = provenance(raw, in.obstacles, final_rings.rings);
  check_free_rings(raw, final_rings, pv);
  env.region = final_rings.rings[0].pts;
  add_obstacles(raw, final_rings.rings, pv, env);
  return env;
}

formats::Environment load_environment(const std::string& path) {
  return normalize_environment(formats::read_environment(path));
}

}  // namespace diffeomap::mapcompiler
