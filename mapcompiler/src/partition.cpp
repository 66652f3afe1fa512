// The global partition of conv(Q) into convex cells holding at most one convex piece each
// (paper Sec. 4.1.1, second half; Situations of Prop. 7).
//
// Construction, all in exact arithmetic (Epeck):
//  1. conv(Q); the bays conv(Q) \ Q are polygons that touch the hull along a lid;
//  2. every obstacle and bay is cut into convex pieces (decompose_polygon);
//  3. dividing lines: each decomposing line is extended beyond its ends, where the extension
//     leaves the polygon, until it meets the hull, an obstacle or an earlier line;
//  4. radial lines: at every obstacle vertex where the free space still has an angle > π, the
//     incident edge whose extension is shorter is extended the same way. Afterwards every face
//     of the segment arrangement is convex: a piece or a convex free face;
//  5. cells: each piece grows by adjacent free faces (round robin, largest first) while the union
//     stays convex; remaining free faces are merged among themselves the same way.
// Output vertices that are constructed intersection points are rounded to the nearest double.
#include <CGAL/Arr_extended_dcel.h>
#include <CGAL/Arr_segment_traits_2.h>
#include <CGAL/Arrangement_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/convex_hull_2.h>

#include <algorithm>
#include <limits>
#include <tuple>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/place.hpp"
#include "diffeomap/mapcompiler/partition.hpp"

namespace diffeomap::mapcompiler {
namespace {

using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using EP = EK::Point_2;
using ES = EK::Segment_2;
using ERay = EK::Ray_2;
using Traits = CGAL::Arr_segment_traits_2<EK>;
using Dcel = CGAL::Arr_face_extended_dcel<Traits, int>;
using Arr = CGAL::Arrangement_2<Traits, Dcel>;
using Halfedge = Arr::Halfedge_const_handle;
using Face = Arr::Face_const_handle;

EP ep(const Point2& p) { return EP(p.x(), p.y()); }

double nearest_double(const EK::FT& x) {
  const auto i = CGAL::to_interval(x);
  if (i.first == i.second) return i.first;  // exactly a double: no exact computation needed
  CGAL::exact(x);  // tighten the interval so that to_double gives the nearest double
  return CGAL::to_double(x);
}

Point2 to_point(const EP& p) { return Point2(nearest_double(p.x()), nearest_double(p.y())); }

struct LessXY {
  bool operator()(const EP& a, const EP& b) const { return CGAL::compare_xy(a, b) == CGAL::SMALLER; }
};

std::string fmt(const Point2& p) { return formats::format_place(p); }

/// True when direction apex→x lies strictly inside the counter-clockwise wedge from apex→a to
/// apex→b (the wedge may exceed π).
bool in_wedge(const EP& apex, const EP& a, const EP& b, const EP& x) {
  const auto oa = CGAL::orientation(apex, a, x);
  const auto ob = CGAL::orientation(apex, b, x);
  switch (CGAL::orientation(apex, a, b)) {
    case CGAL::LEFT_TURN: return oa == CGAL::LEFT_TURN && ob == CGAL::RIGHT_TURN;
    case CGAL::RIGHT_TURN: return !(oa != CGAL::LEFT_TURN && ob != CGAL::RIGHT_TURN);
    default:
      // a and b collinear with apex: a straight wedge if they are on opposite sides
      return oa == CGAL::LEFT_TURN;
  }
}

/// Builds the segment set and shoots rays into it.
class Lines {
 public:
  /// Adds a segment. `dedupe`: skip it when the same segment (exact double end points, either
  /// direction) was added before (piece edges shared by two pieces, lids on the hull).
  void add(const EP& a, const EP& b, bool dedupe) {
    if (a == b) return;
    if (dedupe) {
      const Point2 pa = to_point(a), pb = to_point(b);
      auto key = std::make_tuple(pa.x(), pa.y(), pb.x(), pb.y());
      if (std::make_pair(pb.x(), pb.y()) < std::make_pair(pa.x(), pa.y())) key = std::make_tuple(pb.x(), pb.y(), pa.x(), pa.y());
      if (!seen_.insert(key).second) return;
    }
    segs_.emplace_back(a, b);
    approx_.push_back({to_point(a), to_point(b)});
    add_star(a, b);
    add_star(b, a);
  }

  /// The first point where the ray from `from` through `through` meets a segment (other than
  /// at `from` itself), or nothing. Candidates are found in floating point with a generous
  /// margin; the answer is decided exactly among them.
  std::optional<EP> shoot(const EP& from, const EP& through) const {
    const Point2 o = to_point(from);
    const Point2 d = to_point(through) - o;
    const double dn = d.norm();
    std::vector<std::pair<double, std::size_t>> cand;
    for (std::size_t k = 0; k < approx_.size(); ++k) {
      const Point2 a = approx_[k].a, e = approx_[k].b - approx_[k].a;
      const double den = d.x() * e.y() - d.y() * e.x();
      const double en = e.norm();
      const Point2 w = a - o;
      if (std::abs(den) <= 1e-9 * dn * en) {  // (nearly) parallel: decide exactly
        cand.emplace_back(-1.0, k);
        continue;
      }
      const double t = (w.x() * e.y() - w.y() * e.x()) / den;
      const double u = (w.x() * d.y() - w.y() * d.x()) / den;
      const double slack_u = 1e-7;
      if (u < -slack_u || u > 1 + slack_u) continue;
      if (t < -1e-7) continue;
      cand.emplace_back(t, k);
    }
    std::sort(cand.begin(), cand.end());
    const ERay ray(from, through);
    std::optional<EP> best;
    double limit = std::numeric_limits<double>::infinity();
    auto consider = [&](const EP& p) {
      if (p == from) return;
      if (!best || CGAL::has_smaller_distance_to_point(from, p, *best)) {
        best = p;
        const double th = (to_point(p) - o).dot(d) / (dn * dn);
        limit = th * (1 + 1e-6) + 1e-7;
      }
    };
    for (const auto& [t, k] : cand) {
      if (t > limit) break;
      const ES& s = segs_[k];
      // segments that end at `from` meet the ray only there (the ray direction lies strictly
      // inside a free angle); skipping them avoids exact evaluation of that degenerate hit
      if (s.source() == from || s.target() == from) continue;
      if (!CGAL::do_intersect(ray, s)) continue;
      const auto hit = CGAL::intersection(ray, s);
      if (!hit) continue;
      if (const EP* p = boost::get<EP>(&*hit)) {
        consider(*p);
      } else if (const ES* q = boost::get<ES>(&*hit)) {
        // collinear overlap: the near end (the far end is beyond it)
        const EP& n = CGAL::has_smaller_distance_to_point(from, q->source(), q->target()) ? q->source() : q->target();
        if (n == from) throw Error("partition: a dividing line runs along an existing segment at " + fmt(to_point(from)));
        consider(n);
      }
    }
    return best;
  }

  /// Other end points of the segments incident to p (p exactly a double point).
  std::vector<EP> star(const EP& p) const {
    const Point2 q = to_point(p);
    const auto it = star_.find({q.x(), q.y()});
    return it == star_.end() ? std::vector<EP>{} : it->second;
  }

  const std::vector<ES>& segments() const { return segs_; }

 private:
  void add_star(const EP& p, const EP& other) {
    const Point2 q = to_point(p);
    if (EP(q.x(), q.y()) != p) return;  // only exact double points have stars
    star_[{q.x(), q.y()}].push_back(other);
  }

  std::vector<ES> segs_;
  std::vector<Segment2> approx_;
  std::set<std::tuple<double, double, double, double>> seen_;
  std::map<std::pair<double, double>, std::vector<EP>> star_;
};

/// One polygon of obstacle material: an obstacle or a bay, with its decomposition.
struct Material {
  const Ring* ring;
  const PolygonDecomposition* dec;
  bool bay;
  int index;
};

/// Union of a set of faces: its boundary cycle, if it is one convex cycle.
class Faces {
 public:
  explicit Faces(const Arr& arr) {
    for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) {
      if (f->is_unbounded()) continue;
      if (f->number_of_holes() != 0)
        throw Error("partition: internal error: a face of the arrangement has a hole");
      faces_.push_back(f);
    }
    boundary_.resize(faces_.size());
    area_.resize(faces_.size());
    for (std::size_t i = 0; i < faces_.size(); ++i) {
      auto c = faces_[i]->outer_ccb();
      auto h = c;
      std::vector<EP> pts;
      do {
        boundary_[i].push_back(h);
        pts.push_back(h->source()->point());
      } while (++h != c);
      EK::FT a = 0;
      for (std::size_t k = 0; k < pts.size(); ++k) {
        const EP& p = pts[k];
        const EP& q = pts[(k + 1) % pts.size()];
        a += p.x() * q.y() - q.x() * p.y();
      }
      area_[i] = CGAL::to_double(a) / 2;
    }
  }

  std::size_t size() const { return faces_.size(); }
  Face face(std::size_t i) const { return faces_[i]; }
  double area(std::size_t i) const { return area_[i]; }
  const std::vector<Halfedge>& ccb(std::size_t i) const { return boundary_[i]; }

  /// Boundary cycle (CCW) of the union of faces with in[f] true, if it is a single convex cycle.
  std::optional<std::vector<Halfedge>> convex_union(const std::vector<char>& in,
                                                    const std::vector<int>& members) const {
    std::vector<Halfedge> bnd;
    for (int f : members)
      for (const Halfedge& h : boundary_[f]) {
        const int t = h->twin()->face()->data();
        if (t < 0 || !in[t]) bnd.push_back(h);
      }
    if (bnd.empty()) return std::nullopt;
    std::vector<Halfedge> cycle;
    Halfedge cur = bnd.front();
    do {
      cycle.push_back(cur);
      if (cycle.size() > bnd.size()) return std::nullopt;
      Halfedge g = cur->next();
      while (true) {
        const int t = g->twin()->face()->data();
        if (t < 0 || !in[t]) break;
        g = g->twin()->next();
      }
      cur = g;
    } while (cur != bnd.front());
    if (cycle.size() != bnd.size()) return std::nullopt;  // several cycles: not one convex region
    for (std::size_t k = 0; k < cycle.size(); ++k) {
      const Halfedge& h = cycle[k];
      const Halfedge& g = cycle[(k + 1) % cycle.size()];
      const auto o = CGAL::orientation(h->source()->point(), h->target()->point(), g->target()->point());
      if (o == CGAL::RIGHT_TURN) return std::nullopt;
      if (o == CGAL::COLLINEAR &&
          !CGAL::collinear_are_ordered_along_line(h->source()->point(), h->target()->point(), g->target()->point()))
        return std::nullopt;
    }
    return cycle;
  }

 private:
  std::vector<Face> faces_;
  std::vector<std::vector<Halfedge>> boundary_;
  std::vector<double> area_;
};

/// Cell ring from a boundary cycle: collinear vertices dropped (exactly).
std::vector<EP> cycle_points(const std::vector<Halfedge>& cycle) {
  std::vector<EP> pts;
  const std::size_t n = cycle.size();
  for (std::size_t k = 0; k < n; ++k) {
    const EP& a = cycle[(k + n - 1) % n]->source()->point();
    const EP& b = cycle[k]->source()->point();
    const EP& c = cycle[k]->target()->point();
    if (CGAL::orientation(a, b, c) != CGAL::COLLINEAR) pts.push_back(b);
  }
  return pts;
}

/// Maximal straight sides of a (weakly) convex ring, as pairs of end points.
std::vector<std::pair<EP, EP>> sides(const Ring& r) {
  std::vector<EP> v;
  const std::size_t n = r.size();
  for (std::size_t k = 0; k < n; ++k)
    if (CGAL::orientation(ep(r[(k + n - 1) % n]), ep(r[k]), ep(r[(k + 1) % n])) != CGAL::COLLINEAR)
      v.push_back(ep(r[k]));
  std::vector<std::pair<EP, EP>> out;
  for (std::size_t k = 0; k < v.size(); ++k) out.emplace_back(v[k], v[(k + 1) % v.size()]);
  return out;
}

}  // namespace

HullAndBays hull_and_bays(const Ring& q) {
  HullAndBays out;
  const std::size_t n = q.size();
  DIFFEOMAP_ASSERT(n >= 3, "hull_and_bays needs a region of at least three vertices");
  std::vector<EP> qp;
  for (const auto& p : q) qp.push_back(ep(p));
  std::vector<EP> extreme;
  CGAL::convex_hull_2(qp.begin(), qp.end(), std::back_inserter(extreme), EK());
  for (const EP& p : extreme) out.hull.push_back(to_point(p));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < extreme.size(); ++k) {
      const EP& a = extreme[k];
      const EP& b = extreme[(k + 1) % extreme.size()];
      if (CGAL::collinear(a, b, qp[i]) && CGAL::collinear_are_ordered_along_line(a, qp[i], b)) {
        out.on_hull.push_back(i);
        break;
      }
    }
  }
  for (std::size_t k = 0; k < out.on_hull.size(); ++k) {
    const std::size_t a = out.on_hull[k];
    const std::size_t b = out.on_hull[(k + 1) % out.on_hull.size()];
    if ((a + 1) % n == b) continue;
    Ring bay;  // Q's chain a..b reversed: counter-clockwise
    for (std::size_t i = b;; i = (i + n - 1) % n) {
      bay.push_back(q[i]);
      if (i == a) break;
    }
    out.bays.push_back(std::move(bay));
  }
  return out;
}

Partition decompose(const formats::Environment& env, DecompositionMethod method) {
  if (env.region.size() < 3) throw Error(env.path + ": region: fewer than three vertices");
  const HullAndBays hb = hull_and_bays(env.region);
  std::vector<PolygonDecomposition> obstacles, bays;
  for (const auto& ob : env.obstacles) obstacles.push_back(decompose_polygon(ob.ring, method));
  for (const auto& bay : hb.bays) bays.push_back(decompose_polygon(bay, method));
  return decompose(env, hb, std::move(obstacles), std::move(bays));
}

namespace {

/// Every obstacle, then every bay, with its pieces.
std::vector<Material> material_of(const formats::Environment& env, const Partition& out) {
  std::vector<Material> material;
  for (std::size_t i = 0; i < env.obstacles.size(); ++i)
    material.push_back({&env.obstacles[i].ring, &out.obstacles[i], false, static_cast<int>(i)});
  for (std::size_t i = 0; i < out.bays.size(); ++i)
    material.push_back({&out.bays[i], &out.bay_pieces[i], true, static_cast<int>(i)});
  return material;
}

/// The hull's lids between consecutive vertices of Q on ∂conv(Q), as exact segments' ends.
struct HullLids {
  std::vector<std::pair<EP, EP>> lids;  ///< consecutive on-hull vertices of Q
  std::set<EP, LessXY> points;          ///< Q's vertices on ∂conv(Q)
  /// True when `at` lies on a lid (exactly).
  bool on_lid(const EP& at) const {
    for (const auto& [a, b] : lids)
      if (CGAL::collinear(a, b, at) && CGAL::collinear_are_ordered_along_line(a, at, b)) return true;
    return false;
  }
};

HullLids hull_lids(const std::vector<EP>& qp, const std::vector<std::size_t>& on_hull) {
  HullLids h;
  for (std::size_t k = 0; k < on_hull.size(); ++k) h.lids.emplace_back(qp[on_hull[k]], qp[on_hull[(k + 1) % on_hull.size()]]);
  for (std::size_t i : on_hull) h.points.insert(qp[i]);
  return h;
}

/// Steps 1-2: the lids on the hull and every piece edge, each once.
Lines initial_lines(const HullLids& hull, const std::vector<Material>& material) {
  Lines lines;
  for (const auto& [a, b] : hull.lids) lines.add(a, b, true);
  for (const auto& m : material)
    for (const auto& piece : m.dec->pieces)
      for (std::size_t k = 0; k < piece.size(); ++k) lines.add(ep(piece[k]), ep(piece[(k + 1) % piece.size()]), true);
  return lines;
}

/// Step 3: each decomposing line is extended beyond its ends, where the extension leaves the
/// polygon, until it meets the hull, an obstacle or an earlier line (added to `lines`).
void add_dividing_lines(const formats::Environment& env, const HullLids& hull, const std::vector<Material>& material,
                        Lines& lines) {
  for (const auto& m : material) {
    const Ring& r = *m.ring;
    std::map<EP, std::size_t, LessXY> index;
    for (std::size_t k = 0; k < r.size(); ++k) index[ep(r[k])] = k;
    for (const auto& cut : m.dec->decomposing_lines) {
      for (int end = 0; end < 2; ++end) {
        const EP at = ep(end ? cut.b : cut.a);
        const EP from = ep(end ? cut.a : cut.b);
        if (hull.points.count(at)) continue;
        const EP beyond = at + (at - from);
        const auto it = index.find(at);
        if (it != index.end()) {
          const std::size_t k = it->second;
          const EP prev = ep(r[(k + r.size() - 1) % r.size()]);
          const EP next = ep(r[(k + 1) % r.size()]);
          // exterior wedge at a CCW vertex: from the direction to prev ccw to the one to next
          if (!in_wedge(at, prev, next, beyond)) continue;
        } else if (hull.on_lid(at)) {
          // a Steiner point on an edge: the continuation leaves the polygon, unless that edge
          // is a lid on the hull
          continue;
        }
        const auto hit = lines.shoot(at, beyond);
        if (!hit) throw Error(env.path + ": partition: a dividing line from " + fmt(to_point(at)) + " leaves conv(Q)");
        lines.add(at, *hit, false);
      }
    }
  }
}

/// Step 4: at every obstacle vertex where the free space still has an angle > π, the incident
/// edge whose extension is shorter is extended until it meets a line (added to `lines`).
void add_radial_lines(const formats::Environment& env, const HullLids& hull, const std::vector<Material>& material,
                      Lines& lines) {
  for (const auto& m : material) {
    std::vector<EP> verts;
    for (const auto& piece : m.dec->pieces)
      for (const auto& p : piece) verts.push_back(ep(p));
    std::sort(verts.begin(), verts.end(), LessXY());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    for (const EP& v : verts) {
      if (hull.points.count(v)) continue;
      const std::vector<EP> star = lines.star(v);
      // a gap > π exists iff all other directions lie strictly left of one direction d_i
      for (std::size_t i = 0; i < star.size(); ++i) {
        bool all_left = true;
        for (std::size_t j = 0; j < star.size() && all_left; ++j)
          if (j != i) all_left = CGAL::orientation(v, star[i], star[j]) == CGAL::LEFT_TURN;
        if (!all_left || star.size() < 2) continue;
        // the most counter-clockwise other direction
        std::size_t jmax = i;
        for (std::size_t j = 0; j < star.size(); ++j) {
          if (j == i) continue;
          if (jmax == i || CGAL::orientation(v, star[jmax], star[j]) == CGAL::LEFT_TURN) jmax = j;
        }
        const EP t1 = v + (v - star[i]);
        const EP t2 = v + (v - star[jmax]);
        const auto h1 = lines.shoot(v, t1);
        const auto h2 = lines.shoot(v, t2);
        if (!h1 || !h2) throw Error(env.path + ": partition: a radial line from " + fmt(to_point(v)) + " leaves conv(Q)");
        const bool first = CGAL::compare_distance_to_point(v, *h1, *h2) != CGAL::LARGER;
        lines.add(v, first ? *h1 : *h2, false);
        break;
      }
    }
  }
}

/// Which piece lies in a face of the arrangement.
struct PieceId {
  bool bay;
  int polygon, piece;
};

/// The piece in each face of the arrangement (by face index), if any: the face of a piece lies
/// left of the arrangement halfedge leaving its vertex a towards b.
std::vector<std::optional<PieceId>> pieces_of_faces(const formats::Environment& env, const Arr& arr,
                                                     std::size_t face_count, const std::vector<Material>& material) {
  std::vector<std::optional<PieceId>> face_piece(face_count);
  std::map<std::pair<double, double>, Arr::Vertex_const_handle> vertex_at;
  for (auto v = arr.vertices_begin(); v != arr.vertices_end(); ++v) {
    const Point2 p = to_point(v->point());
    if (EP(p.x(), p.y()) == v->point()) vertex_at[{p.x(), p.y()}] = v;
  }
  for (const auto& m : material)
    for (std::size_t k = 0; k < m.dec->pieces.size(); ++k) {
      const Ring& piece = m.dec->pieces[k];
      const EP a = ep(piece[0]), b = ep(piece[1]);
      const auto vit = vertex_at.find({piece[0].x(), piece[0].y()});
      std::optional<int> id;
      if (vit != vertex_at.end()) {
        auto h = vit->second->incident_halfedges();  // halfedges whose target is a
        const auto first = h;
        do {
          const EP& x = h->source()->point();
          if (CGAL::orientation(a, b, x) == CGAL::COLLINEAR && CGAL::collinear_are_ordered_along_line(a, x, b)) {
            id = h->twin()->face()->data();  // the twin leaves a towards b; its face is on the left
            break;
          }
        } while (++h != first);
      }
      if (!id || *id < 0)
        throw Error(env.path + ": partition: internal error: piece " + std::to_string(k) + " is not a face");
      if (face_piece[*id]) throw Error(env.path + ": partition: internal error: two pieces in one face");
      face_piece[*id] = PieceId{m.bay, m.index, static_cast<int>(k)};
    }
  return face_piece;
}

/// The bounding box of each face (outward-rounded intervals of its exact vertices).
std::vector<Box2> face_boxes(const Faces& faces) {
  std::vector<Box2> face_box(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    Box2 bx{Point2(1e300, 1e300), Point2(-1e300, -1e300)};
    for (const Halfedge& h : faces.ccb(f)) {
      const auto ix = CGAL::to_interval(h->source()->point().x());
      const auto iy = CGAL::to_interval(h->source()->point().y());
      bx.min = bx.min.cwiseMin(Point2(ix.first, iy.first));
      bx.max = bx.max.cwiseMax(Point2(ix.second, iy.second));
    }
    face_box[f] = bx;
  }
  return face_box;
}

/// The faces of each cell and the cell owning each face.
struct CellFaces {
  std::vector<std::vector<int>> cells;  ///< face indices per cell; piece cells first
  std::vector<int> owner;               ///< cell per face (every face is owned at the end)
};

/// Step 5: each piece grows by adjacent free faces (round robin, largest first) while the union
/// stays convex; remaining free faces are merged among themselves the same way.
class CellGrower {
 public:
  CellGrower(const Faces& faces, const std::vector<std::optional<PieceId>>& face_piece)
      : faces_(faces), face_piece_(face_piece), face_box_(face_boxes(faces)), in_(faces.size(), 0) {
    out_.owner.assign(faces.size(), -1);
  }

  CellFaces grow() && {
    for (std::size_t f = 0; f < faces_.size(); ++f)
      if (face_piece_[f]) {
        out_.owner[f] = static_cast<int>(out_.cells.size());
        out_.cells.push_back({static_cast<int>(f)});
      }
    grow_piece_cells(out_.cells.size());
    grow_free_cells();
    return std::move(out_);
  }

 private:
  /// True when the union of `members` is one convex cycle.
  bool convex(const std::vector<int>& members) {
    for (int g : members) in_[g] = 1;
    const bool ok = faces_.convex_union(in_, members).has_value();
    for (int g : members) in_[g] = 0;
    return ok;
  }

  /// Adds f to the cell if the union stays convex.
  bool try_add(std::vector<int>& cell, int f) {
    std::vector<int> members = cell;
    members.push_back(f);
    const bool ok = convex(members);
    if (ok) cell.push_back(f);
    return ok;
  }

  /// Unowned free faces adjacent to the cell, largest first.
  std::vector<int> candidates(const std::vector<int>& cell) const {
    std::vector<int> c;
    for (int g : cell)
      for (const Halfedge& h : faces_.ccb(g)) {
        const int t = h->twin()->face()->data();
        if (t >= 0 && out_.owner[t] < 0 && !face_piece_[t]) c.push_back(t);
      }
    std::sort(c.begin(), c.end());
    c.erase(std::unique(c.begin(), c.end()), c.end());
    std::stable_sort(c.begin(), c.end(), [&](int a, int b) { return faces_.area(a) > faces_.area(b); });
    return c;
  }

  /// When f does not fit alone: fill the convex hull of cell ∪ f with every face inside it, if
  /// all of them are free and unowned (e.g. a tooth of a comb with the slot beside it and the
  /// face below both).
  bool try_add_hull(std::vector<int>& cell, int c) {
    for (int f : candidates(cell)) {
      std::vector<EP> pts;
      for (int g : cell)
        for (const Halfedge& h : faces_.ccb(g)) pts.push_back(h->source()->point());
      for (const Halfedge& h : faces_.ccb(f)) pts.push_back(h->source()->point());
      std::vector<EP> hull;
      CGAL::convex_hull_2(pts.begin(), pts.end(), std::back_inserter(hull), EK());
      Box2 hb{Point2(1e300, 1e300), Point2(-1e300, -1e300)};
      for (int g : cell) {
        hb.min = hb.min.cwiseMin(face_box_[g].min);
        hb.max = hb.max.cwiseMax(face_box_[g].max);
      }
      hb.min = hb.min.cwiseMin(face_box_[f].min);
      hb.max = hb.max.cwiseMax(face_box_[f].max);
      std::vector<int> members = cell;
      bool ok = true;
      for (std::size_t g = 0; g < faces_.size() && ok; ++g) {
        if (std::find(cell.begin(), cell.end(), static_cast<int>(g)) != cell.end()) continue;
        const Box2& gb = face_box_[g];
        if (gb.min.x() > hb.max.x() || gb.max.x() < hb.min.x() || gb.min.y() > hb.max.y() || gb.max.y() < hb.min.y())
          continue;
        bool inside = true;
        for (const Halfedge& h : faces_.ccb(g)) {
          for (std::size_t k = 0; k < hull.size() && inside; ++k)
            inside = CGAL::orientation(hull[k], hull[(k + 1) % hull.size()], h->source()->point()) != CGAL::RIGHT_TURN;
          if (!inside) break;
        }
        if (!inside) continue;
        if (face_piece_[g] || out_.owner[g] >= 0) ok = false;
        members.push_back(static_cast<int>(g));
      }
      if (!ok) continue;
      if (!convex(members)) continue;
      for (int x : members) out_.owner[x] = c;
      cell = std::move(members);
      return true;
    }
    return false;
  }

  /// Piece cells take turns, each one face (or one hull fill) per round, until none grows.
  void grow_piece_cells(std::size_t piece_cells) {
    for (bool grew = true; grew;) {
      grew = false;
      for (std::size_t c = 0; c < piece_cells; ++c) {
        auto& cells = out_.cells;
        bool added = false;
        for (int f : candidates(cells[c]))
          if (try_add(cells[c], f)) {
            out_.owner[f] = static_cast<int>(c);
            added = true;
            break;
          }
        if (!added) added = try_add_hull(cells[c], static_cast<int>(c));
        grew |= added;
      }
    }
  }

  /// Free cells: the largest unowned face starts one, which grows as far as it stays convex.
  void grow_free_cells() {
    std::vector<int> order(faces_.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return faces_.area(a) > faces_.area(b); });
    for (int f : order) {
      if (out_.owner[f] >= 0) continue;
      const int c = static_cast<int>(out_.cells.size());
      out_.owner[f] = c;
      out_.cells.push_back({f});
      for (bool grew = true; grew;) {
        grew = false;
        for (int g : candidates(out_.cells[c]))
          if (try_add(out_.cells[c], g)) {
            out_.owner[g] = c;
            grew = true;
            break;
          }
      }
    }
  }

  const Faces& faces_;
  const std::vector<std::optional<PieceId>>& face_piece_;
  const std::vector<Box2> face_box_;
  std::vector<char> in_;  // scratch membership flags for convex_union, all 0 between calls
  CellFaces out_;
};

/// The Situation of Prop. 7 from the piece sides that lie on the cell's boundary.
Situation situation_of(const std::vector<std::pair<EP, EP>>& common) {
  switch (common.size()) {
    case 0: return Situation::no_common_edge;
    case 1: return Situation::one_common_edge;
    case 2:
      return CGAL::parallel(ES(common[0].first, common[0].second), ES(common[1].first, common[1].second))
                 ? Situation::two_parallel_edges
                 : Situation::two_adjacent_edges;
    case 3: return Situation::three_common_edges;
    default: return Situation::four_common_edges;
  }
}

/// The piece's maximal sides that lie on the cell boundary `pts` (exactly).
std::vector<std::pair<EP, EP>> common_sides(const Ring& piece, const std::vector<EP>& pts) {
  std::vector<std::pair<EP, EP>> common;
  for (const auto& [a, b] : sides(piece)) {
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const EP& c0 = pts[k];
      const EP& c1 = pts[(k + 1) % pts.size()];
      if (CGAL::collinear(c0, c1, a) && CGAL::collinear(c0, c1, b) &&
          CGAL::collinear_are_ordered_along_line(c0, a, c1) && CGAL::collinear_are_ordered_along_line(c0, b, c1)) {
        common.emplace_back(a, b);
        break;
      }
    }
  }
  return common;
}

/// The cell made of `members`: its rounded ring and, for a piece cell, the piece and Situation.
/// Nothing for a free sliver thinner than the rounding of its vertices.
std::optional<Cell> make_cell(const formats::Environment& env, const Faces& faces, const Partition& out,
                              const std::vector<std::optional<PieceId>>& face_piece, const std::vector<int>& members,
                              std::size_t index, double hull_area) {
  std::vector<char> in(faces.size(), 0);
  for (int g : members) in[g] = 1;
  const auto cycle = faces.convex_union(in, members);
  if (!cycle) throw Error(env.path + ": partition: internal error: cell " + std::to_string(index) + " is not convex");
  const std::vector<EP> pts = cycle_points(*cycle);
  Cell cell;
  for (const EP& p : pts) {
    const Point2 d = to_point(p);
    if (cell.ring.empty() || cell.ring.back() != d) cell.ring.push_back(d);  // rounding may merge two
  }
  while (cell.ring.size() > 1 && cell.ring.front() == cell.ring.back()) cell.ring.pop_back();
  std::optional<PieceId> pid;
  for (int g : members)
    if (face_piece[g]) pid = face_piece[g];
  if (pid) {
    cell.piece = PieceRef{pid->bay, pid->polygon, pid->piece};
    const Ring& piece = pid->bay ? out.bay_pieces[pid->polygon].pieces[pid->piece]
                                 : out.obstacles[pid->polygon].pieces[pid->piece];
    const auto common = common_sides(piece, pts);
    cell.common_edges = static_cast<int>(common.size());
    cell.situation = situation_of(common);
  }
  // a free sliver cell thinner than the rounding of its vertices (area below 1e-14 of conv(Q))
  // vanishes in double precision; it is left out rather than written as a degenerate ring
  if (!pid && (cell.ring.size() < 3 || signed_area(cell.ring) <= 1e-14 * hull_area)) return std::nullopt;
  return cell;
}

/// The dividing lines: arrangement edges between two different cells, neither side a piece.
std::vector<Segment2> dividing_edges(const Arr& arr, const std::vector<std::optional<PieceId>>& face_piece,
                                     const std::vector<int>& owner) {
  std::vector<Segment2> out;
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    const int f1 = e->face()->data();
    const int f2 = e->twin()->face()->data();
    if (f1 < 0 || f2 < 0) continue;
    if (face_piece[f1] || face_piece[f2]) continue;
    if (owner[f1] == owner[f2]) continue;
    out.push_back({to_point(e->source()->point()), to_point(e->target()->point())});
  }
  return out;
}

}  // namespace

Partition decompose(const formats::Environment& env, const HullAndBays& hb,
                    std::vector<PolygonDecomposition> obstacles, std::vector<PolygonDecomposition> bays) {
  DIFFEOMAP_ASSERT(obstacles.size() == env.obstacles.size() && bays.size() == hb.bays.size(),
                   "decompose needs one decomposition per obstacle and per bay");
  Partition out;
  const Ring& q = env.region;
  if (q.size() < 3) throw Error(env.path + ": region: fewer than three vertices");
  std::vector<EP> qp;
  for (const auto& p : q) qp.push_back(ep(p));
  out.hull = hb.hull;
  out.bays = hb.bays;
  out.obstacles = std::move(obstacles);
  out.bay_pieces = std::move(bays);
  const std::vector<Material> material = material_of(env, out);
  const HullLids hull = hull_lids(qp, hb.on_hull);

  Lines lines = initial_lines(hull, material);
  add_dividing_lines(env, hull, material, lines);
  add_radial_lines(env, hull, material, lines);

  Arr arr;
  CGAL::insert(arr, lines.segments().begin(), lines.segments().end());
  int next_id = 0;
  for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) f->set_data(f->is_unbounded() ? -1 : next_id++);
  const Faces faces(arr);
  const auto face_piece = pieces_of_faces(env, arr, faces.size(), material);
  const CellFaces grown = CellGrower(faces, face_piece).grow();

  const double hull_area = signed_area(out.hull);
  for (std::size_t c = 0; c < grown.cells.size(); ++c)
    if (auto cell = make_cell(env, faces, out, face_piece, grown.cells[c], c, hull_area)) out.cells.push_back(std::move(*cell));
  out.dividing_lines = dividing_edges(arr, face_piece, grown.owner);
  return out;
}

}  // namespace diffeomap::mapcompiler
