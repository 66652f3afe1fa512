// Construction of φ as a composition of elementary maps along piece adjacency trees.
// See transformation.hpp and docs/transformation.md.
//
// Geometric decisions here are made in double precision with explicit clearances that are many
// orders of magnitude above rounding (≥ 1e-9·diam(Q)); the inputs (pieces from the exact
// decomposition) share vertices exactly. A choice that fails its clearance is never taken, and a
// piece without any valid choice rejects the environment.
#include "diffeomap/mapcompiler/transformation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <sstream>
#include <tuple>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/place.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/quantiles.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/runtime/elementary.hpp"
#include "check_condition.hpp"
#include "parallel.hpp"
#include "singular_values.hpp"

namespace diffeomap::mapcompiler {
namespace {

using formats::MapStep;
using formats::StepKind;

/// Roots of one piece tree whose collapse is tried before the next decomposition: the largest
/// pieces first (a big root keeps the point collapse's cell gentle).
constexpr std::size_t kMaxRootsTried = 4;
/// The same for a polygon that compile's verification blamed, whose every attempt is scored.
constexpr std::size_t kMaxRootsTriedBlamed = 8;
/// Offsets (fractions of diam(Q)) outside a polygon's edges at which its own maps are round-tripped
/// right after they are built: from the nearest that `check` samples to well inside the free space.
constexpr double kLocalOffsets[] = {1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2};
/// Points per polygon edge of that local round trip (as many as `check` takes).
constexpr int kLocalPointsPerEdge = 40;
/// The local round trip must keep this fraction of contract item 2b's bound: the maps of the
/// polygons collapsed later stretch the same points again.
constexpr double kLocalMargin = 0.02;
/// A cell stays clear of another polygon's collapsed footprint only when the gap between them is
/// at least this fraction of the piece's size (its bounding box's diagonal): far footprints keep
/// the cells local, near ones would squeeze the cell and make its map steep.
constexpr double kFootprintGapFraction = 0.5;
/// Where a separating half-plane sits in the gap between a piece and a neighbour, as a fraction
/// of the gap from the piece: most of the gap goes to the piece's cell (a wider cell is a
/// gentler map), the rest keeps the neighbour's side clear of rounding.
constexpr double kSeparatorGapFraction = 0.8;
/// Samples per side of a cell's bounding box at which a candidate map's cond(J) is scored
/// (score_step): 28² points resolve the cell's steepest corner at the cost of every candidate
/// being scored once.
constexpr int kScoreSamplesPerSide = 28;
/// EdgeScore::side_band: offsets outside each side of the piece but the shared edge, as fractions
/// of the piece's bounding-box diagonal, from next to the side (where check's nearest uniform
/// samples sit) to a tenth of the piece out (where a p99 band of a cell ends) …
constexpr double kSideBandOffsets[] = {0.003, 0.01, 0.03, 0.1};
/// … at this many points along each side.
constexpr int kSideBandPointsPerSide = 24;
/// Rounds of splitting a piece at a flat corner before a polygon is refused: each round splits
/// one piece, so this bounds the work on a polygon no root can collapse.
constexpr int kMaxSplitRounds = 64;
/// Back collapse (eq. 24 mirrored): depths of the centre behind the shared edge, in edge lengths,
/// from a shallow wedge (a short cell) to a nearly parallel one (a long cell), tried in turn …
constexpr double kBackDepths[] = {0.12, 0.2, 0.3, 0.45, 0.7, 1.0, 1.5, 2.5, 4.0, 8.0};
/// … each with the centre shifted along the edge by these fractions of its length (off-centre
/// wedges fit beside a neighbour).
constexpr double kBackShifts[] = {0.0, -0.3, 0.3};
/// … and, under EdgeScore::composed, each also with kConcentrations (transformation.hpp).
/// EdgeScore::composed: probes of the region's bounding box, the free ones kept (about 3 times
/// what issue 20's measurement takes); the probes' p99 of cond(Jφ) is what a candidate is chosen
/// by. They are a low-discrepancy sequence, not a grid: the steep band along an axis-aligned side
/// can lie between two columns of a grid, and the choice would then be blind to it …
constexpr int kProbeCount = 14400;
/// … the quantile of the probes' cond(Jφ) a candidate and an attempt are chosen by (check's p99) …
constexpr double kProbeQuantile = 0.99;
/// … and, on an equal p99, the mean of the probes' cond(Jφ) above this quantile (the tail the p99
/// cannot see move).
constexpr double kProbeTailQuantile = 0.98;
/// Front collapse (eq. 24): distances of p'' beyond the piece's farthest vertex, in units of
/// max(that vertex's distance from the shared edge, the edge's length) …
constexpr double kFrontDistances[] = {0.15, 0.3, 0.6, 1.0, 1.8, 3.0, 5.0};
/// … each with the direction from the edge's midpoint tilted along the edge by these amounts.
constexpr double kFrontTilts[] = {0.0, -0.25, 0.25};

/// How one piece of a collapse plan is collapsed.
enum class CollapseKind {
  point,        ///< the root of an obstacle's piece tree: collapsed to a point
  hull_edge,    ///< a bay's piece with an edge on conv(Q): collapsed onto that edge
  parent_edge,  ///< collapsed onto the edge it shares with its parent piece
};

/// One step of a collapse plan; a plan lists the steps in collapse order (leaves first).
struct PlanStep {
  int piece = -1;   ///< index into the builder's pieces
  CollapseKind kind = CollapseKind::point;
  int parent = -1;  ///< the parent piece (parent_edge only, else -1)
  int edge = -1;    ///< the piece's edge it collapses onto (hull_edge, parent_edge; else -1)
};
using CollapsePlan = std::vector<PlanStep>;

Vector2 perp(const Vector2& v) { return Vector2(-v.y(), v.x()); }

Point2 centroid(const Ring& r) {
  double a = 0.0;
  Point2 c(0.0, 0.0);
  const Point2 o = r[0];
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Vector2 p = r[i] - o, q = r[(i + 1) % r.size()] - o;
    const double w = cross(p, q);
    a += w;
    c += w * (p + q);
  }
  if (std::abs(a) < 1e-300) return o;
  return o + c / (3.0 * a);
}

/// Half-plane n·x ≤ h.
struct HalfPlane {
  Vector2 n;
  double h;
};

/// Clips a convex CCW polygon by a half-plane (Sutherland–Hodgman), dropping near-duplicates.
Ring clip(const Ring& poly, const HalfPlane& hp, double tol) {
  Ring out;
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& p = poly[i];
    const Point2& q = poly[(i + 1) % n];
    const double dp = hp.n.dot(p) - hp.h, dq = hp.n.dot(q) - hp.h;
    if (dp <= 0.0) out.push_back(p);
    if ((dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0)) {
      const double t = dp / (dp - dq);
      out.push_back(p + t * (q - p));
    }
  }
  Ring clean;
  for (const auto& p : out)
    if (clean.empty() || (p - clean.back()).norm() > tol) clean.push_back(p);
  while (clean.size() > 1 && (clean.front() - clean.back()).norm() <= tol) clean.pop_back();
  // drop collinear vertices
  bool changed = true;
  while (changed && clean.size() >= 3) {
    changed = false;
    for (std::size_t i = 0; i < clean.size(); ++i) {
      const Point2& a = clean[(i + clean.size() - 1) % clean.size()];
      const Point2& b = clean[i];
      const Point2& c = clean[(i + 1) % clean.size()];
      if (std::abs(cross(b - a, c - b)) <= tol * ((c - a).norm() + tol)) {
        clean.erase(clean.begin() + static_cast<std::ptrdiff_t>(i));
        changed = true;
        break;
      }
    }
  }
  return clean;
}

/// Largest signed violation of `p` against a convex CCW ring's edges (negative = inside).
double violation(const Ring& r, const Point2& p) {
  double m = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Point2& a = r[i];
    const Point2& b = r[(i + 1) % r.size()];
    const Vector2 d = (b - a).normalized();
    const Vector2 n(d.y(), -d.x());
    m = std::max(m, n.dot(p - a));
  }
  return m;
}

/// Projection interval of a ring on an axis.
std::pair<double, double> project(const Ring& r, const Vector2& n) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : r) {
    const double d = n.dot(p);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return {lo, hi};
}

std::vector<Vector2> edge_normals(const Ring& r) {
  std::vector<Vector2> out;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Vector2 d = r[(i + 1) % r.size()] - r[i];
    const double l = d.norm();
    if (l > 0.0) out.emplace_back(d.y() / l, -d.x() / l);
  }
  return out;
}

/// True when the interiors of two convex polygons are disjoint (up to `tol`).
bool interiors_disjoint(const Ring& a, const Ring& b, double tol) {
  for (const Ring* r : {&a, &b}) {
    for (const auto& n : edge_normals(*r)) {
      const auto [alo, ahi] = project(a, n);
      const auto [blo, bhi] = project(b, n);
      if (ahi <= blo + tol || bhi <= alo + tol) return true;
    }
  }
  return false;
}


/// Distance between two boxes along the axis that separates them most (0 when they overlap).
double box_gap(const Box2& a, const Box2& b) {
  return std::max({0.0, a.min.x() - b.max.x(), b.min.x() - a.max.x(), a.min.y() - b.max.y(), b.min.y() - a.max.y()});
}

/// A separating half-plane that keeps `keep` inside and `other` outside, maximising the clearance
/// of the vertices of `keep` other than those listed in `exempt` (which may touch it).
std::optional<HalfPlane> separator(const Ring& keep, const Ring& other,
                                   const std::vector<Point2>& exempt, double tol) {
  std::optional<HalfPlane> best;
  double best_clear = -std::numeric_limits<double>::infinity();
  std::vector<Vector2> axes = edge_normals(keep);
  for (const auto& n : edge_normals(other)) axes.push_back(-n);
  for (const auto& n : axes) {
    const double keep_hi = project(keep, n).second;
    const double other_lo = project(other, n).first;
    const double gap = other_lo - keep_hi;
    if (gap < -tol) continue;
    const double h = keep_hi + kSeparatorGapFraction * std::max(gap, 0.0);
    double clear = std::numeric_limits<double>::infinity();
    for (const auto& v : keep) {
      bool ex = false;
      for (const auto& e : exempt) ex |= (v - e).norm() <= tol;
      if (!ex) clear = std::min(clear, h - n.dot(v));
    }
    if (clear > best_clear) {
      best_clear = clear;
      best = HalfPlane{n, h};
    }
  }
  return best;
}

/// The step kind of a point collapse with this radial profile.
StepKind point_collapse_kind(PointProfile profile) {
  return profile == PointProfile::root ? StepKind::point_collapse_root : StepKind::point_collapse;
}

/// The n² centres of an n × n grid over a box.
std::vector<Point2> cell_box_samples_n(const Box2& b, int n) {
  std::vector<Point2> points;
  points.reserve(static_cast<std::size_t>(n * n));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      points.push_back(b.min +
                       Vector2((i + 0.5) / n * b.extent().x(), (j + 0.5) / n * b.extent().y()));
  return points;
}

/// The grid of kScoreSamplesPerSide² points over a cell's bounding box.
std::vector<Point2> cell_box_samples(const Box2& b) {
  return cell_box_samples_n(b, kScoreSamplesPerSide);
}

/// Points just outside every side of a CCW piece except its edge `skip_edge` (the one it collapses
/// onto), at kSideBandOffsets of its diagonal: the band where an edge collapse's cond(J) peaks.
std::vector<Point2> side_band_samples(const Ring& piece, std::size_t skip_edge) {
  const Box2 b = bounding_box(piece);
  const double diagonal = b.extent().norm();
  std::vector<Point2> points;
  for (std::size_t k = 0; k < piece.size(); ++k) {
    if (k == skip_edge) continue;
    const Point2 a = piece[k], e = piece[(k + 1) % piece.size()];
    const Vector2 side = e - a;
    const Vector2 outward = Vector2(side.y(), -side.x()).normalized();
    for (double offset : kSideBandOffsets)
      for (int i = 0; i < kSideBandPointsPerSide; ++i)
        points.push_back(a + (i + 0.5) / kSideBandPointsPerSide * side +
                         offset * diagonal * outward);
  }
  return points;
}

/// Score of a candidate elementary map at `points` (those in its free cell count): half its worst
/// cond(J) plus the mean; infinite when det J ≤ 0 anywhere or no point is in the free cell.
double score_step(const MapStep& step, const std::vector<Point2>& points) {
  const runtime::ElementaryMap m(step);
  const runtime::ConvexPolygon cell(step.cell), piece(step.piece);
  double worst = 1.0;
  double sum = 0.0;
  int count = 0;
  for (const Point2& p : points) {
    if (!cell.contains(p) || piece.contains(p)) continue;
    Matrix2 J;
    m.forward(p, &J);
    const double d = J.determinant();
    if (!(d > 0.0)) return std::numeric_limits<double>::infinity();
    const double c = condition_number(J);
    worst = std::max(worst, c);
    sum += c;
    ++count;
  }
  if (count == 0) return std::numeric_limits<double>::infinity();
  return 0.5 * worst + sum / count;
}

/// Score of a point collapse: its cell box's grid.
double score_step(const MapStep& step) {
  return score_step(step, cell_box_samples(bounding_box(step.cell)));
}

// ---------------------------------------------------------------------------------------------
/// A piece of material during the construction.
struct Piece {
  Ring ring;
  int polygon = 0;       // index into the input polygons
  int original = 0;      // index of the decomposition piece it came from
  int situation = 0;
  bool alive = true;
};

/// Inserts into every piece's edges the vertices of the other pieces of the same polygon that lie
/// inside them, so that shared boundaries are whole edges on both sides.
void conform(std::vector<Piece>& pieces, const std::vector<int>& members, double tol) {
  for (int i : members) {
    Ring& r = pieces[static_cast<std::size_t>(i)].ring;
    Ring out;
    for (std::size_t e = 0; e < r.size(); ++e) {
      const Point2 a = r[e], b = r[(e + 1) % r.size()];
      out.push_back(a);
      std::vector<std::pair<double, Point2>> ins;
      const Vector2 d = b - a;
      const double l2 = d.squaredNorm();
      for (int j : members) {
        if (j == i) continue;
        for (const auto& p : pieces[static_cast<std::size_t>(j)].ring) {
          const double t = (p - a).dot(d) / l2;
          if (t <= 0.0 || t >= 1.0) continue;
          const Point2 q = a + t * d;
          if ((q - p).norm() > tol) continue;
          if ((p - a).norm() <= tol || (p - b).norm() <= tol) continue;
          ins.emplace_back(t, p);
        }
      }
      std::sort(ins.begin(), ins.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
      for (const auto& [t, p] : ins)
        if ((p - out.back()).norm() > tol) out.push_back(p);
    }
    r = out;
  }
}

/// An edge shared by two pieces: edge `ei` of piece i runs a→b, edge `ej` of piece j runs b→a.
struct Adjacency {
  int i, ei, j, ej;
};

std::vector<Adjacency> adjacencies(const std::vector<Piece>& pieces, const std::vector<int>& members,
                                   double tol) {
  std::vector<Adjacency> out;
  for (std::size_t x = 0; x < members.size(); ++x) {
    for (std::size_t y = x + 1; y < members.size(); ++y) {
      const Ring& A = pieces[static_cast<std::size_t>(members[x])].ring;
      const Ring& B = pieces[static_cast<std::size_t>(members[y])].ring;
      for (std::size_t ea = 0; ea < A.size(); ++ea) {
        const Point2 a0 = A[ea], a1 = A[(ea + 1) % A.size()];
        for (std::size_t eb = 0; eb < B.size(); ++eb) {
          const Point2 b0 = B[eb], b1 = B[(eb + 1) % B.size()];
          if ((a0 - b1).norm() <= tol && (a1 - b0).norm() <= tol)
            out.push_back({members[x], static_cast<int>(ea), members[y], static_cast<int>(eb)});
        }
      }
    }
  }
  return out;
}

/// Interior angle (radians) of a CCW ring at vertex k.
double interior_angle(const Ring& r, std::size_t k) {
  const Point2& a = r[(k + r.size() - 1) % r.size()];
  const Point2& b = r[k];
  const Point2& c = r[(k + 1) % r.size()];
  const Vector2 u = a - b, v = c - b;
  double ang = std::atan2(cross(v, u), v.dot(u));
  if (ang < 0) ang += 2 * kPi;
  return ang;
}

/// Can piece `r` collapse onto its edge e (as a child)? Its corners at both ends of e must stay
/// below π − gap.
bool corner_ok(const Ring& r, int e, double gap) {
  const std::size_t n = r.size();
  return interior_angle(r, static_cast<std::size_t>(e)) < kPi - gap &&
         interior_angle(r, (static_cast<std::size_t>(e) + 1) % n) < kPi - gap;
}

/// Splits piece r at a flat vertex k by a cut to the opposite vertex that best bisects the angle.
std::optional<std::pair<Ring, Ring>> split_at(const Ring& r, std::size_t k) {
  const std::size_t n = r.size();
  if (n < 4) return std::nullopt;
  const Point2& v = r[k];
  const Vector2 d_prev = (r[(k + n - 1) % n] - v).normalized();
  const Vector2 d_next = (r[(k + 1) % n] - v).normalized();
  Vector2 bis = d_prev + d_next;
  if (bis.norm() < 1e-9) bis = perp(d_next);  // straight angle: the inward normal
  bis.normalize();
  std::size_t best = n;
  double best_cos = -2.0;
  for (std::size_t m = 0; m < n; ++m) {
    if (m == k || m == (k + 1) % n || m == (k + n - 1) % n) continue;
    const double c = (r[m] - v).normalized().dot(bis);
    if (c > best_cos) {
      best_cos = c;
      best = m;
    }
  }
  if (best == n) return std::nullopt;
  Ring a, b;
  for (std::size_t t = k;; t = (t + 1) % n) {
    a.push_back(r[t]);
    if (t == best) break;
  }
  for (std::size_t t = best;; t = (t + 1) % n) {
    b.push_back(r[t]);
    if (t == k) break;
  }
  if (a.size() < 3 || b.size() < 3) return std::nullopt;
  return std::make_pair(a, b);
}

// ---------------------------------------------------------------------------------------------
/// EdgeScore::composed's probes: free points of the input, each with what the maps built so far
/// do to it, and the sorted cond(Jφ) of them all. A candidate map moves only the probes inside its
/// cell's box, so its key is the sorted multiset with those few values replaced.
class ProbeSet {
 public:
  ProbeSet() = default;
  /// @param points free points of F (map unit), with the identity map built so far
  /// @param box a box that holds them and every image of them (the region's)
  ProbeSet(const std::vector<Point2>& points, const Box2& box) : box_(box) {
    for (const Point2& p : points) probes_.push_back(Probe{p});
    sort();
    index();
  }

  /// No probes: the composed score is not in use.
  bool empty() const { return probes_.empty(); }

  /// Moves every probe through map `m`, which has been appended to the chain.
  void advance(const runtime::ElementaryMap& m) { advance(std::vector<runtime::ElementaryMap>{m}); }

  /// Moves every probe through `maps` in order, which have been appended to the chain.
  void advance(const std::vector<runtime::ElementaryMap>& maps) {
    if (maps.empty()) return;
    std::vector<double> removed, added;  // the conds that change, before and after
    for (Probe& probe : probes_) {
      const double before = probe.cond;
      for (const auto& m : maps) advance(m, probe);
      if (probe.cond == before) continue;
      removed.push_back(before);
      added.push_back(probe.cond);
    }
    conds_.replace(std::move(removed), std::move(added));
    index();
  }

  /// The probes' key as they are: their kProbeQuantile of cond(Jφ), then their mean cond above
  /// kProbeTailQuantile; lower is better.
  std::pair<double, double> key() const { return key_with({}, {}); }

  /// The key the probes would have after map `m` (the identity outside its cell box).
  std::pair<double, double> key_after(const runtime::ElementaryMap& m) const {
    std::vector<double> removed, added;
    const Box2& cell = m.cell_box();
    const auto [x0, y0] = bucket_of(cell.min);
    const auto [x1, y1] = bucket_of(cell.max);
    for (int by = y0; by <= y1; ++by) {
      const auto first = static_cast<std::size_t>(start_[static_cast<std::size_t>(by * kSide + x0)]);
      const auto last = static_cast<std::size_t>(start_[static_cast<std::size_t>(by * kSide + x1 + 1)]);
      for (std::size_t k = first; k < last; ++k) {
        const Probe& probe = probes_[static_cast<std::size_t>(order_[k])];
        if (!cell.contains(probe.y)) continue;
        Probe moved = probe;
        advance(m, moved);
        if (moved.cond == probe.cond) continue;
        removed.push_back(probe.cond);
        added.push_back(moved.cond);
      }
    }
    return key_with(std::move(removed), std::move(added));
  }

 private:
  struct Probe {
    Point2 y;                         ///< its image under the maps built so far
    Matrix2 J = Matrix2::Identity();  ///< their Jacobian at the point
    double cond = 1.0;                ///< cond(J)
  };

  /// Moves a probe through map `m` (the identity outside its cell).
  static void advance(const runtime::ElementaryMap& m, Probe& probe) {
    if (!m.cell_box().contains(probe.y)) return;
    Matrix2 J;
    probe.y = m.forward(probe.y, &J);
    probe.J = J * probe.J;
    const double cond = condition_number(probe.J);
    probe.cond = std::isnan(cond) ? std::numeric_limits<double>::infinity() : cond;  // an overflowed J
  }

  void sort() {
    std::vector<double> conds;
    conds.reserve(probes_.size());
    for (const Probe& probe : probes_) conds.push_back(probe.cond);
    conds_ = SortedValues(std::move(conds));
  }

  /// Buckets per side of the index over box_: a candidate's cell box meets a few of them.
  static constexpr int kSide = 48;

  /// The bucket (column, row) of a point, clamped to the index.
  std::pair<int, int> bucket_of(const Point2& p) const {
    const auto along = [](double v, double lo, double extent) {
      const double t = extent > 0.0 ? (v - lo) / extent : 0.0;
      return std::clamp(static_cast<int>(t * kSide), 0, kSide - 1);  // NaN gives 0
    };
    const Vector2 e = box_.extent();
    return {along(p.x(), box_.min.x(), e.x()), along(p.y(), box_.min.y(), e.y())};
  }

  /// The probes ordered by bucket (row-major) and where each bucket starts: a counting sort.
  void index() {
    std::vector<int> bucket(probes_.size());
    start_.assign(kSide * kSide + 1, 0);
    for (std::size_t i = 0; i < probes_.size(); ++i) {
      const auto [bx, by] = bucket_of(probes_[i].y);
      bucket[i] = by * kSide + bx;
      ++start_[static_cast<std::size_t>(bucket[i]) + 1];
    }
    for (std::size_t b = 1; b < start_.size(); ++b) start_[b] += start_[b - 1];
    order_.resize(probes_.size());
    std::vector<int> next(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < probes_.size(); ++i)
      order_[static_cast<std::size_t>(next[static_cast<std::size_t>(bucket[i])]++)] = static_cast<int>(i);
  }

  std::pair<double, double> key_with(std::vector<double> removed, std::vector<double> added) const {
    const UpperQuantiles q = conds_.upper_quantiles(removed, added, kProbeTailQuantile, kProbeQuantile);
    return {q.at, q.tail_mean};
  }

  std::vector<Probe> probes_;
  SortedValues conds_;      ///< every probe's cond
  Box2 box_;                ///< what the index covers
  std::vector<int> order_;  ///< probe indices by bucket
  std::vector<int> start_;  ///< per bucket: its first entry in order_ (and the end)
};

class Builder {
 public:
  Builder(const Ring& region, const std::vector<CollapsePolygon>& polygons, const TransformOptions& o)
      : region_(region), polys_(polygons), opt_(o), policy_(o.edge_score) {
    diam_ = bounding_box(region).extent().norm();
    tol_ = 1e-10 * diam_;
    clear_ = std::max(opt_.min_clearance * diam_, 1e-9 * diam_);
    for (std::size_t p = 0; p < polygons.size(); ++p) {
      for (std::size_t k = 0; k < polygons[p].pieces.size(); ++k) {
        Piece pc;
        pc.ring = polygons[p].pieces[k];
        pc.polygon = static_cast<int>(p);
        pc.original = static_cast<int>(k);
        pc.situation = k < polygons[p].situations.size() ? polygons[p].situations[k] : 0;
        pieces_.push_back(pc);
      }
    }
    bool composed = opt_.edge_score == EdgeScore::composed;
    for (std::size_t p = 0; p < polygons.size(); ++p)
      composed = composed || opt_.settings_of(static_cast<int>(p)).edge_score == EdgeScore::composed;
    if (composed && !choosing()) init_probes();
  }

  /// Makes run() keep `earlier`'s maps for every polygon not in `rebuild`.
  void reuse(const Transformation& earlier, const std::vector<int>& rebuild) {
    DIFFEOMAP_ASSERT(!rebuild.empty(), "a rebuild needs a polygon to build anew");
    earlier_ = &earlier;
    rebuild_ = rebuild;
  }

  /// Builds φ: every polygon collapsed in order, or (after reuse) only the rebuilt ones.
  Transformation run() {
    out_.chosen.assign(polys_.size(), Attempt{});
    out_.polygon_worst_cond.assign(polys_.size(), 0.0);
    // Past the last rebuilt polygon no choice looks at the probes: the reused maps skip them.
    const int last_rebuilt = earlier_ ? *std::max_element(rebuild_.begin(), rebuild_.end()) : -1;
    for (std::size_t p = 0; p < polys_.size(); ++p) {
      const int polygon = static_cast<int>(p);
      if (earlier_ && std::find(rebuild_.begin(), rebuild_.end(), polygon) == rebuild_.end())
        replay(polygon, polygon < last_rebuilt);
      else
        collapse_polygon_counted(polygon);
    }
    // K: each point-collapse centre moved along by the maps that follow it (the identity
    // outside their cell's box, which is tested first).
    std::vector<runtime::ElementaryMap> maps(out_.steps.begin(), out_.steps.end());
    for (std::size_t i = 0; i < maps.size(); ++i) {
      if (!formats::is_point_collapse(out_.steps[i].kind)) continue;
      Point2 c = out_.steps[i].centre;
      for (std::size_t j = i + 1; j < maps.size(); ++j) {
        if (inflated(maps[j].cell_box(), tol_).contains(c)) c = maps[j].forward(c);
      }
      out_.collapse_points.push_back(c);
    }
    return out_;
  }

 private:
  /// BuildPurpose::decomposition_choice: only whether each collapse has a valid cell matters.
  bool choosing() const { return opt_.purpose == BuildPurpose::decomposition_choice; }

  std::string name(int polygon) const {
    const auto& P = polys_[static_cast<std::size_t>(polygon)];
    if (!P.label.empty()) return P.label;
    return P.bay >= 0 ? "bay " + std::to_string(P.bay) : "obstacle " + std::to_string(P.obstacle);
  }

  std::vector<int> members(int polygon) const {
    std::vector<int> m;
    for (std::size_t i = 0; i < pieces_.size(); ++i)
      if (pieces_[i].polygon == polygon) m.push_back(static_cast<int>(i));
    return m;
  }

  /// For a bay: the edges of its pieces that lie on the region (hull) boundary.
  std::vector<std::pair<int, int>> hull_edges(const std::vector<int>& mem) const {
    std::vector<std::pair<int, int>> out;
    for (int i : mem) {
      const Ring& r = pieces_[static_cast<std::size_t>(i)].ring;
      for (std::size_t e = 0; e < r.size(); ++e) {
        const Point2 a = r[e], b = r[(e + 1) % r.size()];
        const Point2 m = 0.5 * (a + b);
        // on the hull boundary: the outward side of the edge is outside the region
        const Vector2 d = (b - a).normalized();
        const Vector2 nout(d.y(), -d.x());
        if (violation(region_, m) >= -tol_ * 10 && violation(region_, m + 1e-6 * diam_ * nout) > 0.0)
          out.emplace_back(i, static_cast<int>(e));
      }
    }
    return out;
  }

  /// The probes: the first kProbeCount points of the R2 sequence (Roberts' generalised golden
  /// ratio) over the region's box that lie in the region and outside every piece (obstacle or bay)
  /// by the clearance.
  void init_probes() {
    std::vector<runtime::ConvexPolygon> material;
    for (const Piece& pc : pieces_) material.emplace_back(pc.ring);
    constexpr double kPlastic = 1.32471795724474602596;  // x³ = x + 1
    const Vector2 step(1.0 / kPlastic, 1.0 / (kPlastic * kPlastic));
    const Box2 box = bounding_box(region_);
    std::vector<Point2> free;
    for (int n = 0; n < kProbeCount; ++n) {
      const Vector2 unit(std::fmod(0.5 + n * step.x(), 1.0), std::fmod(0.5 + n * step.y(), 1.0));
      const Point2 p = box.min + unit.cwiseProduct(box.extent());
      if (violation(region_, p) > -clear_) continue;
      const bool inside = std::any_of(material.begin(), material.end(), [&](const runtime::ConvexPolygon& m) {
        return inflated(m.box(), clear_).contains(p) && m.contains(p, clear_);
      });
      if (!inside) free.push_back(p);
    }
    probes_ = ProbeSet(free, box);
  }

  /// collapse_polygon, with the notes and worst cond it adds recorded as the polygon's.
  void collapse_polygon_counted(int polygon) {
    settings_ = opt_.settings_of(polygon);
    // A choice needs no probes nor concentrated profiles: the cells' geometry decides.
    if (choosing()) settings_.edge_score = EdgeScore::cell_box;
    policy_ = settings_.edge_score;
    const double worst_before = out_.worst_cond;
    out_.worst_cond = 0.0;
    collapse_polygon(polygon);
    out_.polygon_worst_cond[static_cast<std::size_t>(polygon)] = out_.worst_cond;
    out_.worst_cond = std::max(worst_before, out_.worst_cond);
    out_.note_polygons.resize(out_.notes.size(), polygon);
  }

  /// Takes the polygon's maps, notes and choice from earlier_ as they are: its pieces become the
  /// collapsed footprint its maps were built for, and (advance_probes) the probes move through them.
  void replay(int polygon, bool advance_probes) {
    const auto index = static_cast<std::size_t>(polygon);
    const CollapsePolygon& P = polys_[index];
    retire_pieces(polygon);
    std::vector<runtime::ElementaryMap> maps;  // the probes move through them at once
    for (const MapStep& s : earlier_->steps) {
      if (s.obstacle != P.obstacle || s.bay != P.bay) continue;
      Piece pc;
      pc.ring = s.piece;
      pc.polygon = polygon;
      pc.original = s.piece_index;
      pc.situation = s.situation;
      pc.alive = false;
      pieces_.push_back(pc);
      out_.steps.push_back(s);
      if (advance_probes && !probes_.empty()) maps.emplace_back(s);
    }
    probes_.advance(maps);
    for (std::size_t k = 0; k < earlier_->notes.size(); ++k) {
      if (earlier_->note_polygons[k] != polygon) continue;
      out_.notes.push_back(earlier_->notes[k]);
      out_.note_polygons.push_back(polygon);
    }
    out_.chosen[index] = earlier_->chosen[index];
    out_.polygon_worst_cond[index] = earlier_->polygon_worst_cond[index];
    out_.worst_cond = std::max(out_.worst_cond, out_.polygon_worst_cond[index]);
  }

  /// What collapsing one polygon changes: its own pieces, pieces appended by splits, the steps
  /// and notes.
  struct Snapshot {
    std::size_t pieces = 0, steps = 0, notes = 0;
    double worst_cond = 0.0;
    std::vector<std::pair<int, Piece>> own;
    ProbeSet probes;  ///< EdgeScore::composed's probes, else empty
  };

  /// Collapses a polygon with the first of its decompositions that can be collapsed; each failed
  /// one is undone before the next is installed.
  void collapse_polygon(int polygon) {
    best_attempt_.reset();
    try {
      collapse_polygon_once(polygon);
      return;
    } catch (const Error&) {
      if (!best_attempt_) throw;
    }
    // Some attempts could be built but none kept its round trip within the margin: rebuild the
    // one that came closest, and let the contract check of the whole map decide.
    const CollapsePolygon& P = polys_[static_cast<std::size_t>(polygon)];
    forced_ = best_attempt_->attempt;
    decomposition_ = static_cast<std::size_t>(forced_->decomposition);
    if (forced_->decomposition > 0)
      install_pieces(polygon, P.fallbacks[static_cast<std::size_t>(forced_->decomposition) - 1].make());
    collapse_decomposition(polygon);
    out_.chosen[static_cast<std::size_t>(polygon)] = *forced_;
    std::ostringstream note;
    if (blamed(polygon)) {
      note << name(polygon) << ": the attempt with the best local round trip (" << best_attempt_->ratio
           << " times " << kLocalMargin << " of contract item 2b's bound) is used";
    } else {
      note << name(polygon) << ": no decomposition keeps the local round trip within " << kLocalMargin
           << " of contract item 2b; the closest (" << best_attempt_->ratio << " times) is used";
    }
    out_.notes.push_back(note.str());
    forced_.reset();
  }

  /// Tries the polygon's decompositions in order; each failed one is undone before the next is
  /// installed.
  void collapse_polygon_once(int polygon) {
    const CollapsePolygon& P = polys_[static_cast<std::size_t>(polygon)];
    const std::vector<int> initial = members(polygon);
    std::optional<Error> first;
    for (std::size_t k = 0; k <= P.fallbacks.size(); ++k) {
      if (k > 0) install_pieces(polygon, P.fallbacks[k - 1].make());
      const Snapshot before = snapshot(polygon);
      decomposition_ = k;
      try {
        collapse_decomposition(polygon);
        if (k > 0)
          out_.notes.push_back(name(polygon) + ": collapsed with the " + P.fallbacks[k - 1].method +
                               " decomposition (" + P.method + ": " + first->what() + ")");
        return;
      } catch (const Error& e) {
        if (!first) first = e;
        restore(before);
      }
    }
    if (P.fallbacks.size() > 0) reinstate(polygon, initial);  // a forced rebuild starts from the first again
    if (P.fallbacks.empty()) throw *first;
    std::string tried;
    for (const auto& f : P.fallbacks) tried += ", " + f.method;
    throw Error(std::string(first->what()) + " (also tried the " + tried.substr(2) + " decompositions)");
  }

  /// A polygon that compile's verification blamed (it has attempts to avoid): every attempt is
  /// scored and the best local round trip taken, not the first within the margin.
  bool blamed(int polygon) const {
    return static_cast<std::size_t>(polygon) < opt_.avoid.size() && !opt_.avoid[static_cast<std::size_t>(polygon)].empty();
  }

  bool avoided(int polygon, const Attempt& a) const {
    if (static_cast<std::size_t>(polygon) >= opt_.avoid.size()) return false;
    const auto& list = opt_.avoid[static_cast<std::size_t>(polygon)];
    return std::find(list.begin(), list.end(), a) != list.end();
  }

  /// Takes the polygon's current pieces out of the construction (no longer material, no members).
  void retire_pieces(int polygon) {
    for (int i : members(polygon)) {
      pieces_[static_cast<std::size_t>(i)].alive = false;
      pieces_[static_cast<std::size_t>(i)].polygon = -1;
    }
  }

  /// Makes `pieces` (indices) the polygon's pieces again, as they were first installed.
  void reinstate(int polygon, const std::vector<int>& pieces) {
    retire_pieces(polygon);
    for (int i : pieces) {
      pieces_[static_cast<std::size_t>(i)].alive = true;
      pieces_[static_cast<std::size_t>(i)].polygon = polygon;
    }
  }

  /// Round-trips the maps just built for a polygon (steps since `before`) at points just
  /// outside its edges (kLocalOffsets) and returns the worst error over kLocalMargin of contract
  /// item 2b's bound (≤ 1 passes): stacked compressions (spiral arms, comb teeth) can make the
  /// inverse lose far more than rounding, and another root or decomposition often does not.
  double local_round_trip(int polygon, const Snapshot& before) const {
    std::vector<runtime::ElementaryMap> maps;
    for (std::size_t i = before.steps; i < out_.steps.size(); ++i) maps.emplace_back(out_.steps[i]);
    std::vector<runtime::ConvexPolygon> own;
    for (const auto& [i, pc] : before.own) own.emplace_back(pc.ring);
    for (std::size_t i = before.pieces; i < pieces_.size(); ++i) own.emplace_back(pieces_[i].ring);
    const runtime::ConvexPolygon region(region_);
    std::vector<const Ring*> outlines;
    const Ring& ring = polys_[static_cast<std::size_t>(polygon)].ring;
    if (!ring.empty()) {
      outlines.push_back(&ring);
    } else {
      for (const auto& piece : own) outlines.push_back(&piece.ring());
    }
    double worst = 0.0;
    Point2 at(0, 0);
    for (const Ring* outline : outlines) {
      const Ring& r = *outline;
      for (std::size_t e = 0; e < r.size(); ++e) {
        const Point2 a = r[e], b = r[(e + 1) % r.size()];
        const Vector2 d = b - a;
        if (d.norm() <= tol_) continue;
        const Vector2 out = Vector2(d.y(), -d.x()).normalized();
        for (int k = 0; k < kLocalPointsPerEdge; ++k) {
          const Point2 on = a + ((k + 0.5) / kLocalPointsPerEdge) * d;
          for (double offset : kLocalOffsets) {
            const Point2 p = on + offset * diam_ * out;
            if (!region.contains(p, -clear_)) continue;
            bool inside = false;
            for (const auto& q : own) inside |= q.contains(p);
            if (inside) continue;
            Point2 y = p;
            for (const auto& m : maps) y = m.forward(y);
            for (auto it = maps.rbegin(); it != maps.rend(); ++it) y = it->inverse(y);
            const double ratio = (y - p).norm() / (kLocalMargin * contract::forward_bound(offset * diam_, diam_));
            if (!(ratio <= worst)) {
              worst = std::isfinite(ratio) ? ratio : std::numeric_limits<double>::infinity();
              at = p;
            }
          }
        }
      }
    }
    return worst;
  }

  Snapshot snapshot(int polygon) const {
    Snapshot s{pieces_.size(), out_.steps.size(), out_.notes.size(), out_.worst_cond, {}, probes_};
    for (int i : members(polygon)) s.own.emplace_back(i, pieces_[static_cast<std::size_t>(i)]);
    return s;
  }

  void restore(const Snapshot& s) {
    pieces_.resize(s.pieces);
    for (const auto& [i, pc] : s.own) pieces_[static_cast<std::size_t>(i)] = pc;
    out_.steps.resize(s.steps);
    out_.notes.resize(s.notes);
    out_.worst_cond = s.worst_cond;
    probes_ = s.probes;
  }

  /// Replaces a polygon's pieces by another decomposition of it.
  void install_pieces(int polygon, const std::vector<Ring>& rings) {
    retire_pieces(polygon);
    for (std::size_t k = 0; k < rings.size(); ++k) {
      Piece pc;
      pc.ring = rings[k];
      pc.polygon = polygon;
      pc.original = static_cast<int>(k);
      pieces_.push_back(pc);
    }
  }

  /// Per piece of one polygon: (neighbour, the piece's edge towards it).
  using PieceAdjacency = std::map<int, std::vector<std::pair<int, int>>>;

  /// A collapse plan from one root, or why there is none.
  struct PlanAttempt {
    std::optional<CollapsePlan> plan;
    std::optional<std::pair<int, int>> split;  ///< piece, vertex: a flat corner at a shared edge
  };

  /// The BFS tree of a polygon's `member_count` pieces from `root` (an obstacle's piece, or −1)
  /// and the bay pieces in `starts` (piece, edge on the hull), leaves first; none when the
  /// adjacency is not a tree or a piece has a corner flatter than π − gap at its edge (`split`
  /// then names where to split it).
  PlanAttempt plan_from(const PieceAdjacency& nb, std::size_t member_count, double gap,
                        const std::vector<std::pair<int, int>>& starts, int root) const {
    static const std::vector<std::pair<int, int>> kNone;
    auto neighbours_of = [&](int piece) -> const std::vector<std::pair<int, int>>& {
      const auto it = nb.find(piece);
      return it == nb.end() ? kNone : it->second;
    };
    PlanAttempt out;
    // BFS tree; edge direction child→parent feasible?
    std::map<int, PlanStep> parent;  // child -> how it collapses
    std::vector<int> bfs;
    if (root >= 0) {
      parent[root] = {root, CollapseKind::point, -1, -1};
      bfs.push_back(root);
    }
    for (const auto& [p, e] : starts) {
      if (parent.count(p)) return out;  // two hull edges on one piece
      parent[p] = {p, CollapseKind::hull_edge, -1, e};
      bfs.push_back(p);
    }
    for (std::size_t q = 0; q < bfs.size(); ++q) {
      const int u = bfs[q];
      for (const auto& neighbour : neighbours_of(u)) {
        const int v = neighbour.first;
        if (parent.count(v)) {
          // a non-tree adjacency (cycle): not supported
          if (parent[u].parent != v && parent[v].parent != u) return out;
          continue;
        }
        // v's edge towards u
        int edge = -1;
        for (const auto& [w, ew] : neighbours_of(v))
          if (w == u) edge = ew;
        parent[v] = {v, CollapseKind::parent_edge, u, edge};
        bfs.push_back(v);
      }
    }
    if (bfs.size() != member_count) return out;
    CollapsePlan seq;
    for (auto it = bfs.rbegin(); it != bfs.rend(); ++it) {
      const PlanStep step = parent[*it];
      if (step.kind != CollapseKind::point) {
        const Ring& r = pieces_[static_cast<std::size_t>(*it)].ring;
        if (!corner_ok(r, step.edge, gap)) {
          const std::size_t n = r.size();
          const std::size_t k0 = static_cast<std::size_t>(step.edge), k1 = (k0 + 1) % n;
          out.split = std::make_pair(*it, interior_angle(r, k0) >= kPi - gap ? static_cast<int>(k0) : static_cast<int>(k1));
          return out;
        }
      }
      seq.push_back(step);
    }
    out.plan = std::move(seq);
    return out;
  }

  /// Collapses the polygon's current pieces along their adjacency tree, trying up to
  /// kMaxRootsTried roots; splits pieces at flat corners where no root fits.
  void collapse_decomposition(int polygon) {
    const double gap = opt_.min_corner_gap_deg * kPi / 180.0;
    const bool is_bay = polys_[static_cast<std::size_t>(polygon)].bay >= 0;
    Point2 last_split(0.0, 0.0);
    for (int round = 0; round < kMaxSplitRounds; ++round) {
      std::vector<int> mem = members(polygon);
      conform(pieces_, mem, tol_ * 100);
      const std::vector<Adjacency> adj = adjacencies(pieces_, mem, tol_ * 100);
      // adjacency lists: neighbour, my edge
      PieceAdjacency nb;
      for (const auto& a : adj) {
        nb[a.i].emplace_back(a.j, a.ei);
        nb[a.j].emplace_back(a.i, a.ej);
      }
      std::vector<std::pair<int, int>> roots_edges;  // bay: (piece, edge on hull)
      if (is_bay) roots_edges = hull_edges(mem);
      // candidate roots: largest first (obstacles); bays have the outside as root
      std::vector<int> order = mem;
      std::sort(order.begin(), order.end(), [&](int a, int b) {
        return std::abs(signed_area(pieces_[static_cast<std::size_t>(a)].ring)) >
               std::abs(signed_area(pieces_[static_cast<std::size_t>(b)].ring));
      });
      std::pair<int, int> bad{-1, -1};  // piece, vertex to split at
      std::vector<CollapsePlan> plans;
      if (is_bay) {
        if (roots_edges.empty())
          throw Error(name(polygon) + ": no piece edge lies on the convex hull; cannot collapse it");
        PlanAttempt a = plan_from(nb, mem.size(), gap, roots_edges, -1);
        if (a.split) bad = *a.split;
        if (a.plan) plans.push_back(std::move(*a.plan));
      } else {
        for (int r : order) {
          PlanAttempt a = plan_from(nb, mem.size(), gap, {}, r);
          if (a.split) bad = *a.split;
          if (a.plan) plans.push_back(std::move(*a.plan));
          if (plans.size() >= (blamed(polygon) ? kMaxRootsTriedBlamed : kMaxRootsTried)) break;
        }
      }
      if (plans.empty()) {
        if (bad.first < 0) {
          throw Error(name(polygon) + ": the convex pieces do not form a tree of whole shared edges (cyclic or "
                      "T-junction adjacency, first piece at " +
                      formats::format_place(mem.empty() ? Point2(0.0, 0.0) : pieces_[static_cast<std::size_t>(mem.front())].ring.front()) +
                      "); this construction cannot collapse it");
        }
        Piece& pc = pieces_[static_cast<std::size_t>(bad.first)];
        auto sp = split_at(pc.ring, static_cast<std::size_t>(bad.second));
        if (!sp)
          throw Error(name(polygon) + ": piece " + std::to_string(pc.original) + " has a flat corner at " +
                      formats::format_place(pc.ring[static_cast<std::size_t>(bad.second)]) +
                      " at a shared edge and cannot be split");
        last_split = pc.ring[static_cast<std::size_t>(bad.second)];
        std::ostringstream note;
        note << name(polygon) << ": piece " << pc.original << " split at its flat corner ("
             << pc.ring[static_cast<std::size_t>(bad.second)].x() << ", "
             << pc.ring[static_cast<std::size_t>(bad.second)].y() << ")";
        out_.notes.push_back(note.str());
        Piece other = pc;
        pc.ring = sp->first;
        other.ring = sp->second;
        pieces_.push_back(other);
        continue;
      }
      collapse_by_plans(polygon, plans);
      return;
    }
    throw Error(name(polygon) + ": too many splits needed (" + std::to_string(kMaxSplitRounds) +
                " flat corners, the last at " + formats::format_place(last_split) + "); this construction cannot collapse it");
  }

  /// The edge scores a polygon's attempts are built with: EdgeScore::composed tries the side band
  /// too (a greedy probe p99 can take a steep cell that the polygon's next map stacks onto), every
  /// other score itself only.
  std::vector<EdgeScore> attempt_scores() const {
    if (settings_.edge_score == EdgeScore::composed) return {EdgeScore::composed, EdgeScore::side_band};
    return {settings_.edge_score};
  }

  static bool has_edge_collapse(const CollapsePlan& plan) {
    return std::any_of(plan.begin(), plan.end(), [](const PlanStep& s) { return s.kind != CollapseKind::point; });
  }

  /// Collapses the polygon by one of `plans` (the root plans of its current decomposition): the
  /// first whose local round trip passes; under EdgeScore::composed every attempt is built and the
  /// passing one with the lowest probe key after it is kept. Throws the first failure when none
  /// passes (collapse_polygon then takes the closest, see best_attempt_).
  void collapse_by_plans(int polygon, const std::vector<CollapsePlan>& plans) {
    if (choosing()) {
      first_plan_that_executes(polygon, plans);
      return;
    }
    const std::vector<EdgeScore> scores = attempt_scores();
    std::optional<Error> first;
    std::optional<std::pair<std::pair<double, double>, Attempt>> best;  // probe key, attempt
    for (const EdgeScore score : scores) {
      for (std::size_t j = 0; j < plans.size(); ++j) {
        const Attempt attempt{static_cast<int>(decomposition_), static_cast<int>(j), score};
        if (forced_ ? !(attempt == *forced_) : avoided(polygon, attempt)) continue;
        // A plan without edge collapses differs between the scores only in its point collapse's
        // centre: skipped, so that convex obstacles are built once.
        if (score != scores.front() && !has_edge_collapse(plans[j])) continue;
        const Snapshot before = snapshot(polygon);
        policy_ = score;
        try {
          execute(plans[j]);
          if (forced_) return;
          const double ratio = local_round_trip(polygon, before);
          if (ratio <= 1.0 && !blamed(polygon)) {
            if (settings_.edge_score != EdgeScore::composed) {
              out_.chosen[static_cast<std::size_t>(polygon)] = attempt;
              return;
            }
            const std::pair<double, double> key = probes_.key();
            if (!best || key < best->first) best = std::pair{key, attempt};
            restore(before);
            continue;
          }
          if (!best_attempt_ || ratio < best_attempt_->ratio) best_attempt_ = Scored{attempt, ratio};
          std::ostringstream msg;
          msg << name(polygon) << ": the round trip of its maps misses " << kLocalMargin
              << " of contract item 2b's bound " << ratio << " times";
          throw Error(msg.str());
        } catch (const Error& e) {
          if (!first) first = e;
          restore(before);
        }
      }
    }
    if (best) {  // rebuilt from the state every attempt started from
      policy_ = best->second.edge_score;
      execute(plans[static_cast<std::size_t>(best->second.plan)]);
      out_.chosen[static_cast<std::size_t>(polygon)] = best->second;
      return;
    }
    if (!first) throw Error(name(polygon) + ": every way of collapsing it was tried and given up");
    throw *first;
  }

  /// BuildPurpose::decomposition_choice's collapse_by_plans: the first plan every step of which
  /// finds a valid cell; throws the first failure when none does.
  void first_plan_that_executes(int polygon, const std::vector<CollapsePlan>& plans) {
    std::optional<Error> first;
    for (std::size_t j = 0; j < plans.size(); ++j) {
      const Attempt attempt{static_cast<int>(decomposition_), static_cast<int>(j), settings_.edge_score};
      if (avoided(polygon, attempt)) continue;
      const Snapshot before = snapshot(polygon);
      try {
        execute(plans[j]);
        out_.chosen[static_cast<std::size_t>(polygon)] = attempt;
        return;
      } catch (const Error& e) {
        if (!first) first = e;
        restore(before);
      }
    }
    if (!first) throw Error(name(polygon) + ": every way of collapsing it was tried and given up");
    throw *first;
  }

  /// Collapses pieces in plan order: the root to a point, every other piece onto its edge.
  void execute(const CollapsePlan& plan) {
    for (const PlanStep& step : plan) {
      if (step.kind == CollapseKind::point) {
        collapse_point(step.piece);
      } else {
        collapse_edge(step.piece, step.edge);
      }
      pieces_[static_cast<std::size_t>(step.piece)].alive = false;
    }
  }

  /// A piece a cell must stay clear of, with its bounding box.
  struct Neighbour {
    const Piece* piece;
    Box2 box;
    double gap;  ///< box_gap from the piece whose neighbour it is
  };

  /// How far a cell's box reaches beyond its piece's box along any axis: a neighbour whose gap
  /// (Neighbour::gap) is larger cannot meet the cell's box, nor can any after it (others() is
  /// nearest first), so the loops over neighbours stop there.
  static double reach(const Box2& piece, const Box2& cell) {
    return std::max({0.0, piece.min.x() - cell.min.x(), cell.max.x() - piece.max.x(), piece.min.y() - cell.min.y(),
                     cell.max.y() - piece.max.y()});
  }

  /// What a cell of `self` must stay clear of, nearest first: the alive material other than
  /// `self` (the parent is excluded by the caller's half-plane), and the footprint of every other
  /// polygon's pieces that were collapsed before, unless their bounding boxes are nearer than
  /// kFootprintGapFraction of the piece's. The footprints keep the cells local: a cell that may
  /// spread over every polygon collapsed before it grows with their number, and so does the count
  /// of elementary maps that act on a point (in a district of 1000 buildings, 53 on average
  /// instead of about 2). Nearest first, so that the cell shrinks early and far pieces are
  /// passed over by a box test.
  std::vector<Neighbour> others(int self) const {
    std::vector<Neighbour> near_first;
    const Piece& me = pieces_[static_cast<std::size_t>(self)];
    const Box2 box = bounding_box(me.ring);
    const double near = kFootprintGapFraction * box.extent().norm();
    for (std::size_t i = 0; i < pieces_.size(); ++i) {
      const Piece& X = pieces_[i];
      if (static_cast<int>(i) == self || !(X.alive || (X.polygon >= 0 && X.polygon != me.polygon))) continue;
      const Box2 xb = bounding_box(X.ring);
      const double gap = box_gap(box, xb);
      if (X.alive || gap >= near) near_first.push_back({&X, xb, gap});
    }
    std::stable_sort(near_first.begin(), near_first.end(), [](const Neighbour& x, const Neighbour& y) { return x.gap < y.gap; });
    return near_first;
  }

  /// Clips `cell` by separators from every neighbour that overlaps it; false on failure.
  bool separate(Ring& cell, int self, const std::vector<Point2>& exempt, const std::vector<Neighbour>& neighbours) const {
    const Ring& P = pieces_[static_cast<std::size_t>(self)].ring;
    const Box2 piece_box = bounding_box(P);
    Box2 box = bounding_box(cell);
    double far = reach(piece_box, box);
    for (const Neighbour& X : neighbours) {
      if (cell.size() < 3) return false;
      if (X.gap > far) break;
      if (box_gap(box, X.box) > 0.0 || interiors_disjoint(cell, X.piece->ring, tol_)) continue;
      const auto hp = separator(P, X.piece->ring, exempt, tol_ * 100);
      if (!hp) return false;
      cell = clip(cell, *hp, tol_);
      if (cell.size() >= 3) {
        box = bounding_box(cell);
        far = reach(piece_box, box);
      }
    }
    return cell.size() >= 3;
  }

  bool valid(const MapStep& s, const std::vector<Point2>& exempt, const std::vector<Neighbour>& neighbours) const {
    if (s.cell.size() < 3 || signed_area(s.cell) <= 0.0) return false;
    for (const auto& v : s.piece) {
      bool ex = false;
      for (const auto& e : exempt) ex |= (v - e).norm() <= tol_ * 100;
      const double viol = violation(s.cell, v);
      if (ex ? viol > tol_ * 100 : viol > -clear_) return false;
    }
    const Box2 box = bounding_box(s.cell);
    const double far = reach(bounding_box(s.piece), box);
    for (const Neighbour& X : neighbours) {
      if (X.gap > far) break;
      if (box_gap(box, X.box) <= 0.0 && !interiors_disjoint(s.cell, X.piece->ring, tol_ * 10)) return false;
    }
    return true;
  }

  void commit(MapStep s, int self, double score) {
    const Piece& pc = pieces_[static_cast<std::size_t>(self)];
    const auto& P = polys_[static_cast<std::size_t>(pc.polygon)];
    s.obstacle = P.obstacle;
    s.bay = P.bay;
    s.piece_index = pc.original;
    s.situation = pc.situation;
    out_.worst_cond = std::max(out_.worst_cond, score);
    out_.steps.push_back(s);
    if (!probes_.empty()) probes_.advance(runtime::ElementaryMap(s));
  }

  void collapse_point(int self) {
    const Ring& P = pieces_[static_cast<std::size_t>(self)].ring;
    std::vector<Point2> centres = {centroid(P)};
    Point2 avg(0, 0);
    for (const auto& v : P) avg += v;
    centres.push_back(avg / static_cast<double>(P.size()));
    std::vector<Candidate> candidates;
    const std::vector<Neighbour> neighbours = others(self);
    Ring cell = region_;
    if (!separate(cell, self, {}, neighbours)) cell.clear();
    for (const auto& c : centres) {
      if (cell.size() < 3) break;
      MapStep s;
      s.kind = point_collapse_kind(settings_.point_profile);
      s.centre = c;
      s.cell = cell;
      s.piece = P;
      if (violation(P, c) > -clear_ || !valid(s, {}, neighbours)) continue;
      const double sc = score_step(s);
      if (std::isfinite(sc)) candidates.push_back(Candidate{s, sc});
    }
    const std::optional<Candidate> best = choose(candidates);
    if (!best) {
      // Say which clearance failed: the centre's inside the piece, or the cell's around it.
      bool centre_inside = false;
      for (const auto& c : centres) centre_inside |= violation(P, c) <= -clear_;
      std::ostringstream msg;
      msg << name(pieces_[static_cast<std::size_t>(self)].polygon) << ": piece "
          << pieces_[static_cast<std::size_t>(self)].original;
      if (!centre_inside) {
        msg << " is too thin: no centre lies " << clear_ << " (" << opt_.min_clearance
            << " of the diameter) inside it; cannot collapse it to a point";
      } else {
        msg << ": no convex cell around it keeps a clearance of " << clear_ << " (" << opt_.min_clearance
            << " of the diameter) from the other obstacles and the boundary; cannot collapse it to a point";
      }
      throw Error(msg.str());
    }
    commit(best->step, self, best->score);
  }

  /// The shared edge a→b of a piece that collapses onto it, in the piece's frame.
  struct SharedEdge {
    Point2 a, b;
    double len;   ///< |b − a|
    Vector2 t;    ///< unit direction a→b
    Vector2 nin;  ///< unit normal into the piece
    Point2 m;     ///< midpoint
  };

  /// A candidate elementary map and its score (score_edge_step; lower is better).
  struct Candidate {
    MapStep step;
    double score;
  };
  /// A candidate's score before score_candidates.
  static constexpr double kUnscored = std::numeric_limits<double>::quiet_NaN();

  /// The points an edge collapse's candidates are scored at besides their cell box's grid: the
  /// piece's side band under EdgeScore::side_band and composed (its tie-break), else none.
  std::vector<Point2> edge_score_band(const Ring& piece, std::size_t edge) const {
    return policy_ != EdgeScore::cell_box ? side_band_samples(piece, edge) : std::vector<Point2>{};
  }

  /// Score of an edge collapse's candidate (score_step; lower is better): its cell box's grid
  /// plus `band`.
  static double score_edge_step(const MapStep& s, const std::vector<Point2>& band) {
    std::vector<Point2> points = cell_box_samples(bounding_box(s.cell));
    points.insert(points.end(), band.begin(), band.end());
    return score_step(s, points);
  }

  /// The candidate to take: the first of the lowest score (EdgeScore::composed: of the lowest
  /// probe key, then score); nullopt when there is none.
  std::optional<Candidate> choose(const std::vector<Candidate>& candidates) const {
    const bool composed = policy_ == EdgeScore::composed;
    double cap = std::numeric_limits<double>::infinity();
    if (composed && std::isfinite(settings_.composed_score_cap)) {
      double lowest = std::numeric_limits<double>::infinity();
      for (const Candidate& c : candidates) lowest = std::min(lowest, c.score);
      cap = settings_.composed_score_cap * lowest;
    }
    // Each candidate's probe key on its own thread; the first of the lowest key wins, as in order.
    std::vector<std::pair<double, double>> keys(candidates.size());
    if (composed) {
      parallel_for(static_cast<int>(candidates.size()), opt_.threads, [&](int i) {
        const Candidate& c = candidates[static_cast<std::size_t>(i)];
        if (c.score <= cap) keys[static_cast<std::size_t>(i)] = probes_.key_after(runtime::ElementaryMap(c.step));
      });
    }
    std::optional<Candidate> best;
    std::tuple<double, double, double> best_key;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const Candidate& c = candidates[i];
      if (c.score > cap) continue;
      const std::tuple<double, double, double> key{keys[i].first, keys[i].second, c.score};
      if (!best || key < best_key) {
        best = c;
        best_key = key;
      }
    }
    return best;
  }

  /// EdgeScore::composed without a cap: the candidate choose() would take after score_candidates,
  /// found by scoring (score_edge_step) only the candidates of the lowest probe keys until one has
  /// a finite score. There the score only breaks ties of the key, so most candidates of an edge
  /// are never scored.
  std::optional<Candidate> choose_by_probes(std::vector<Candidate>& candidates, const std::vector<Point2>& band) const {
    const std::size_t n = candidates.size();
    std::vector<std::pair<double, double>> keys(n);
    parallel_for(static_cast<int>(n), opt_.threads, [&](int i) {
      keys[static_cast<std::size_t>(i)] = probes_.key_after(runtime::ElementaryMap(candidates[static_cast<std::size_t>(i)].step));
    });
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
    for (std::size_t first = 0; first < n;) {
      std::size_t end = first;
      while (end < n && keys[order[end]] == keys[order[first]]) ++end;
      parallel_for(static_cast<int>(end - first), opt_.threads, [&](int k) {
        Candidate& c = candidates[order[first + static_cast<std::size_t>(k)]];
        c.score = score_edge_step(c.step, band);
      });
      // Within a group of equal keys (in candidate order): the first of the lowest finite score.
      const Candidate* pick = nullptr;
      for (std::size_t k = first; k < end; ++k) {
        const Candidate& c = candidates[order[k]];
        if (std::isfinite(c.score) && (!pick || c.score < pick->score)) pick = &c;
      }
      if (pick) return *pick;
      first = end;
    }
    return std::nullopt;
  }

  /// BuildPurpose::decomposition_choice's choice: the first candidate, in table order, whose
  /// score (score_edge_step) is finite; a map that the scores would drop is not taken either.
  static std::optional<Candidate> first_finite(std::vector<Candidate>& candidates, const std::vector<Point2>& band) {
    for (Candidate& c : candidates) {
      c.score = score_edge_step(c.step, band);
      if (std::isfinite(c.score)) return c;
    }
    return std::nullopt;
  }

  /// Mirror of eq. 24: the valid back collapses (centre behind the shared edge, a truncated wedge
  /// through it), unscored, over the kBackDepths × kBackShifts table in table order,
  /// each with the linear profile and (EdgeScore::composed) with every kConcentrations up to
  /// TransformOptions::max_concentration.
  std::vector<Candidate> back_collapses(int self, const SharedEdge& se,
                                        const std::vector<Point2>& exempt,
                                        const std::vector<Neighbour>& neighbours) const {
    const Ring& P = pieces_[static_cast<std::size_t>(self)].ring;
    const Point2 &a = se.a, &b = se.b;
    std::vector<Candidate> out;
    for (double depth : kBackDepths) {
      for (double shift : kBackShifts) {
        const Point2 c = se.m + shift * se.len * se.t - depth * se.len * se.nin;
        Ring cell = region_;
        // beyond the shared edge: nin·x ≥ nin·a
        cell = clip(cell, {-se.nin, -se.nin.dot(a)}, tol_);
        if (cell.size() < 3) continue;
        // wedge sides: right of c→a and left of c→b
        {
          const Vector2 da = a - c;
          const Vector2 na(-da.y(), da.x());
          cell = clip(cell, {na.normalized(), na.normalized().dot(c)}, tol_);
          if (cell.size() < 3) continue;
          const Vector2 db = b - c;
          const Vector2 nb(db.y(), -db.x());
          cell = clip(cell, {nb.normalized(), nb.normalized().dot(c)}, tol_);
          if (cell.size() < 3) continue;
        }
        if (!separate(cell, self, exempt, neighbours)) continue;
        MapStep s;
        s.kind = StepKind::edge_back;
        s.centre = c;
        s.cell = cell;
        s.piece = P;
        if (!valid(s, exempt, neighbours)) continue;
        // the whole shared edge must be an edge of the cell
        if (violation(cell, a) > tol_ * 100 || violation(cell, b) > tol_ * 100) continue;
        out.push_back(Candidate{s, kUnscored});
        if (policy_ != EdgeScore::composed) continue;
        for (double beta : kConcentrations) {
          if (beta > settings_.max_concentration) break;
          s.concentration = beta;
          out.push_back(Candidate{s, kUnscored});
        }
      }
    }
    return out;
  }

  /// Scores every candidate (score_edge_step, on opt_.threads threads) and drops those whose score
  /// is not finite, keeping the order.
  void score_candidates(std::vector<Candidate>& candidates, const std::vector<Point2>& band) const {
    parallel_for(static_cast<int>(candidates.size()), opt_.threads, [&](int i) {
      Candidate& c = candidates[static_cast<std::size_t>(i)];
      c.score = score_edge_step(c.step, band);
    });
    candidates.erase(std::remove_if(candidates.begin(), candidates.end(),
                                    [](const Candidate& c) { return !std::isfinite(c.score); }),
                     candidates.end());
  }

  /// The piece's vertex farthest from the shared edge (into the piece) and that distance.
  static std::pair<std::size_t, double> farthest_from(const Ring& P, const SharedEdge& se) {
    std::size_t far = 0;
    double fard = -1.0;
    for (std::size_t k = 0; k < P.size(); ++k) {
      const double d = se.nin.dot(P[k] - se.a);
      if (d > fard) {
        fard = d;
        far = k;
      }
    }
    return {far, fard};
  }

  /// Eq. 24 from the front: the valid front collapses (p'' sees every edge of the piece except
  /// the shared one), unscored, over the kFrontDistances × kFrontTilts table in order.
  std::vector<Candidate> front_collapses(int self, int edge, const SharedEdge& se,
                                         const std::vector<Point2>& exempt,
                                         const std::vector<Neighbour>& neighbours) const {
    const Ring& P = pieces_[static_cast<std::size_t>(self)].ring;
    const std::size_t n = P.size();
    const auto [far, fard] = farthest_from(P, se);
    std::vector<Candidate> out;
    for (double lambda : kFrontDistances) {
      for (double tilt : kFrontTilts) {
        Vector2 dir = (P[far] - se.m).normalized();
        dir = (dir + tilt * se.t).normalized();
        const Point2 c = P[far] + lambda * std::max(fard, se.len) * dir;
        bool faces = true;
        for (std::size_t k = 0; k < n && faces; ++k) {
          if (static_cast<int>(k) == edge) continue;
          const Vector2 d = (P[(k + 1) % n] - P[k]).normalized();
          const Vector2 nout(d.y(), -d.x());
          faces = nout.dot(c - P[k]) > clear_;
        }
        if (!faces) continue;
        if (violation(region_, c) > -clear_) continue;
        MapStep s;
        s.kind = StepKind::edge_front;
        s.centre = c;
        s.cell = {c, se.a, se.b};
        s.piece = P;
        if (signed_area(s.cell) <= 0.0) continue;
        if (!valid(s, exempt, neighbours)) continue;
        out.push_back(Candidate{s, kUnscored});
      }
    }
    return out;
  }

  /// Collapses piece `self` onto its edge `edge` (shared with its parent, or on the hull): the
  /// best back or front collapse, the back one on equal scores.
  void collapse_edge(int self, int edge) {
    const Ring& P = pieces_[static_cast<std::size_t>(self)].ring;
    const std::size_t n = P.size();
    const Point2 a = P[static_cast<std::size_t>(edge)], b = P[(static_cast<std::size_t>(edge) + 1) % n];
    const double len = (b - a).norm();
    const Vector2 t = (b - a) / len;
    const SharedEdge se{a, b, len, t, perp(t), 0.5 * (a + b)};
    const std::vector<Point2> exempt = {a, b};
    const std::vector<Neighbour> neighbours = others(self);
    const std::vector<Point2> band = edge_score_band(P, static_cast<std::size_t>(edge));
    std::vector<Candidate> candidates = back_collapses(self, se, exempt, neighbours);
    for (Candidate& c : front_collapses(self, edge, se, exempt, neighbours))
      candidates.push_back(std::move(c));
    std::optional<Candidate> best;
    if (choosing()) {
      best = first_finite(candidates, band);
    } else if (policy_ == EdgeScore::composed && !std::isfinite(settings_.composed_score_cap)) {
      best = choose_by_probes(candidates, band);
    } else {
      score_candidates(candidates, band);
      best = choose(candidates);
    }
    if (!best) {
      const double fard = farthest_from(P, se).second;
      std::ostringstream msg;
      msg << name(pieces_[static_cast<std::size_t>(self)].polygon) << ": piece "
          << pieces_[static_cast<std::size_t>(self)].original;
      if (fard < clear_) {
        // Every vertex must lie the clearance inside the cell, whose side is the shared edge.
        msg << " is too thin: it reaches only " << fard << " from its shared edge (" << a.x() << ", " << a.y()
            << ")-(" << b.x() << ", " << b.y() << "), less than the clearance " << clear_ << " ("
            << opt_.min_clearance << " of the diameter); cannot collapse it onto that edge";
      } else {
        msg << ": no cell collapses it onto its shared edge (" << a.x() << ", " << a.y() << ")-(" << b.x() << ", "
            << b.y() << ") without touching other obstacle material (too close to another obstacle or the boundary)";
      }
      throw Error(msg.str());
    }
    commit(best->step, self, best->score);
  }

  Ring region_;
  const std::vector<CollapsePolygon>& polys_;
  TransformOptions opt_;
  std::vector<Piece> pieces_;
  Transformation out_;
  double diam_ = 1.0, tol_ = 1e-10, clear_ = 1e-5;
  /// An attempt that was built, with its local round trip over the margin.
  struct Scored {
    Attempt attempt;
    double ratio = 0.0;
  };
  std::size_t decomposition_ = 0;      // decomposition being tried
  std::optional<Scored> best_attempt_;  // the built attempt with the best local round trip
  std::optional<Attempt> forced_;       // rebuild exactly this attempt, unchecked
  CollapseSettings settings_;               // the polygon being collapsed: how its maps are chosen
  EdgeScore policy_ = EdgeScore::cell_box;  // how the attempt being built chooses edge collapses
  ProbeSet probes_;  // EdgeScore::composed's probes, else empty
  const Transformation* earlier_ = nullptr;  // reuse(): the build whose maps are kept
  std::vector<int> rebuild_;                 // reuse(): the polygons built anew
};

}  // namespace

namespace {

/// One word of a construction option: the value and its name on the command line.
template <class Value>
struct OptionWord {
  Value value;
  const char* name;
};

constexpr OptionWord<PointProfile> kPointProfileWords[] = {{PointProfile::linear, "linear"},
                                                           {PointProfile::root, "root"}};
constexpr OptionWord<EdgeScore> kEdgeScoreWords[] = {
    {EdgeScore::cell_box, "box"}, {EdgeScore::side_band, "band"}, {EdgeScore::composed, "composed"}};

template <class Value, std::size_t N>
const char* name_of(const OptionWord<Value> (&words)[N], Value value) {
  for (const auto& w : words)
    if (w.value == value) return w.name;
  return "?";
}

/// The value named `name`; `what` names the option in the error ("point-collapse profile").
template <class Value, std::size_t N>
Value parse_word(const OptionWord<Value> (&words)[N], const std::string& name,
                 const std::string& what) {
  std::string expected;
  for (std::size_t k = 0; k < N; ++k) {
    if (words[k].name == name) return words[k].value;
    expected += (k == 0 ? "" : k + 1 == N ? " or " : ", ") + std::string(words[k].name);
  }
  throw Error("unknown " + what + " '" + name + "' (expected " + expected + ")");
}

}  // namespace

const char* to_string(PointProfile profile) { return name_of(kPointProfileWords, profile); }

PointProfile parse_point_profile(const std::string& name) {
  return parse_word(kPointProfileWords, name, "point-collapse profile");
}

const char* to_string(EdgeScore score) { return name_of(kEdgeScoreWords, score); }

EdgeScore parse_edge_score(const std::string& name) {
  return parse_word(kEdgeScoreWords, name, "edge-collapse score");
}

Transformation build_transformation(const Ring& region, const std::vector<CollapsePolygon>& polygons,
                                    const TransformOptions& options) {
  DIFFEOMAP_ASSERT(region.size() >= 3, "region needs at least three vertices");
  Builder b(region, polygons, options);
  return b.run();
}

Transformation rebuild_transformation(const Ring& region, const std::vector<CollapsePolygon>& polygons,
                                      const TransformOptions& options, const Transformation& earlier,
                                      const std::vector<int>& rebuild) {
  DIFFEOMAP_ASSERT(region.size() >= 3, "region needs at least three vertices");
  DIFFEOMAP_ASSERT(earlier.chosen.size() == polygons.size() && earlier.note_polygons.size() == earlier.notes.size(),
                   "a rebuild needs the transformation built from the same polygons");
  Builder b(region, polygons, options);
  b.reuse(earlier, rebuild);
  return b.run();
}

}  // namespace diffeomap::mapcompiler
