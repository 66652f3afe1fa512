// Exact elementary maps (paper eq. 23-25) and their composition. See elementary.hpp.
#include "diffeomap/runtime/elementary.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"

namespace diffeomap::runtime {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

Vector2 perp(const Vector2& v) { return Vector2(-v.y(), v.x()); }

bool near_kind(formats::StepKind k) { return k != formats::StepKind::edge_front; }
bool radial_kind(formats::StepKind k) { return k != formats::StepKind::edge_parallel; }

/// Interval of a ray (or line) with a convex polygon, with the derivatives of both ends with
/// respect to the transverse coordinate and the active edges.
struct Interval {
  double lo = -kInf, hi = kInf;
  double dlo = 0.0, dhi = 0.0;
  int elo = -1, ehi = -1;
  bool empty() const { return !(lo <= hi); }
};

/// Radial: ray c + r·u, transverse coordinate θ (w = dU/dθ). Parallel: line t·w + s·u with
/// transverse coordinate t. `base` is c (radial) or t·w (parallel); bounds are in the along
/// coordinate measured from `base` for radial and as s = u·x for parallel (base·u = 0).
/// `planes` are a convex polygon's edges in ring order (the interval's edges index into them).
Interval clip(const HalfPlane* planes, int count, const Point2& base, const Vector2& u,
              const Vector2& w, bool radial, double snap) {
  Interval iv;
  for (int i = 0; i < count; ++i) {
    const Vector2& n = planes[i].normal;
    const double nu = n.dot(u);
    double nc = planes[i].offset - n.dot(base);
    if (std::abs(nc) <= snap) nc = 0.0;
    if (std::abs(nu) < 1e-14) {
      if (nc < 0.0) {
        iv.lo = kInf;
        iv.hi = -kInf;
        return iv;
      }
      continue;
    }
    const double b = nc / nu;
    if (nu > 0.0) {
      if (b < iv.hi) { iv.hi = b; iv.ehi = i; }
    } else {
      if (b > iv.lo) { iv.lo = b; iv.elo = i; }
    }
  }
  // The derivatives only of the two active edges: a division per edge fewer on the hot path.
  const auto derivative = [&](int i, double b) {
    const Vector2& n = planes[i].normal;
    const double nu = n.dot(u);
    // radial: db/dθ = −b (n·w)/(n·u); parallel: db/dt = −(n·w)/(n·u)
    return radial ? -b * n.dot(w) / nu : -n.dot(w) / nu;
  };
  if (iv.ehi >= 0) iv.dhi = derivative(iv.ehi, iv.hi);
  if (iv.elo >= 0) iv.dlo = derivative(iv.elo, iv.lo);
  return iv;
}

/// A 1-D map on a ray with its derivatives: g(a), ∂g/∂a and ∂g/∂(transverse coordinate).
struct RayValue {
  double g, ga, gt;
};

/// The root profile of a point collapse (StepKind::point_collapse_root) from eq. 23's linear map
/// g_lin at the same point: g = k·(sqrt(a·g_lin + ε²) − ε), k = s1/(sqrt(s1² + ε²) − ε), ε the
/// core radius. Outside the core it is the geometric mean sqrt(a·g_lin) of the identity and
/// eq. 23, scaled to keep g(s1) = s1 (the identity on the cell boundary); g(h) = 0. Its
/// radial-to-tangential stretch ratio is about 1/2 + a/(2(a − h)) against eq. 23's a/(a − h):
/// next to the piece g grows like sqrt(d), so cond ≈ h/(2d) instead of h/d and det J stays
/// bounded, and the ratio never drops much below 1, so the far part of the cell gains no
/// tangential stretch.
/// @param a distance of the point from the centre along the ray (unit), a > h
/// @param linear eq. 23 at a (g_lin > 0 outside the piece)
/// @param s1, ds1 where the ray leaves the cell and its derivative in the transverse coordinate
/// @param core ε (unit)
RayValue root_profile(double a, const RayValue& linear, double s1, double ds1, double core) {
  const double S = std::sqrt(a * linear.g + core * core);
  const double outer = std::sqrt(s1 * s1 + core * core);
  const double N = outer - core, dN = s1 * ds1 / outer;
  const double k = s1 / N, dk = (ds1 * N - s1 * dN) / (N * N);
  const double g = k * (S - core);
  if (!(g > 0.0)) return {0.0, 0.0, 0.0};
  return {g, k * (linear.g + a * linear.ga) / (2.0 * S), k * a * linear.gt / (2.0 * S) + dk * (S - core)};
}

/// The inverse of root_profile on a ray whose cell reaches s1 and piece h: with y = g/k,
/// a·g_lin(a) = y·(y + 2ε), i.e. a = h + x with x·(h + x) = c, c = y·(y + 2ε)·(s1 − h)/s1,
/// solved as 2c/(h + sqrt(h² + 4c)) so that it loses no digits next to the piece (x → 0).
double root_profile_inverse(double g, double h, double s1, double core) {
  const double k = s1 / (std::sqrt(s1 * s1 + core * core) - core);
  const double y = g / k;
  const double c = y * (y + 2.0 * core) * (s1 - h) / s1;
  const double denominator = h + std::sqrt(h * h + 4.0 * c);
  return denominator > 0.0 ? h + 2.0 * c / denominator : h;
}

/// The concentrated profile of a back collapse (MapStep::concentration β > 0) on a ray that
/// enters the cell at s0, leaves the piece at h and the cell at s1 (M = s1 − h, L = s1 − s0,
/// δ = h − s0): with t = (a − h)/M, g = a − δ·f(t), f(t) = (1 − t)/(1 + b·t), b = β·M/L. Like
/// eq. 24's linear profile (β = 0) it takes h to s0 and keeps s1, and ∂g/∂a = 1 − δ·f′(t)/M > 0
/// since f′ < 0. The displacement decays like 1/(1 + b·t) instead of 1 − t, within about L/β of
/// the piece on every ray, so the shear of the rays that graze a side of the piece stays next to
/// it instead of running to the cell boundary. Scaling b with M/L bounds what this adds to the
/// radial stretch next to the piece, 1 + δ(1 + b)/M = 1 + δ/M + β·δ/L, by β: with β alone it
/// would grow like β·δ/M on the rays whose cell ends just beyond the piece.
/// @param a distance along the ray, h < a ≤ s1 (unit); ds0, dh, ds1: derivatives of s0, h, s1
///        in the transverse coordinate
RayValue concentrated_profile(double a, double s0, double h, double s1, double ds0, double dh, double ds1,
                              double beta) {
  const double M = s1 - h, dM = ds1 - dh;
  const double delta = h - s0, ddelta = dh - ds0;
  const double L = M + delta;
  const double b = beta * M / L, db = beta * (delta * dM - M * ddelta) / (L * L);
  const double t = (a - h) / M, den = 1.0 + b * t;
  const double f = (1.0 - t) / den;
  const double f_t = -(1.0 + b) / (den * den), f_b = -t * (1.0 - t) / (den * den);
  // g = a − δ·f written as s0 + (a − h) + δ·(1 − f), 1 − f = t(1 + b)/(1 + b·t): never below s0,
  // where a − δ·f could round below it next to the piece (and read as outside the cell).
  const double g = s0 + (a - h) + delta * t * (1.0 + b) / den;
  // ∂t/∂(transverse) = −(dh + t·dM)/M
  return {g, 1.0 - delta * f_t / M, delta * f_t / M * (dh + t * dM) - f * ddelta - delta * f_b * db};
}

/// The inverse of concentrated_profile: g = h + t·M − δ(1 − t)/(1 + b·t) is, times (1 + b·t),
/// the quadratic b·M·t² + (M + δ − b·G)·t − (G + δ) = 0 in t (G = g − h), whose root in [0, 1]
/// is taken in the form that loses no digits next to the piece (G + δ = g − s0 → 0).
double concentrated_profile_inverse(double g, double s0, double h, double s1, double beta) {
  const double M = s1 - h, delta = h - s0;
  if (!(M > 0.0)) return h;
  const double b = beta * M / (M + delta);
  const double G = g - h, B = M + delta - b * G, C = g - s0;  // C = G + δ, exact next to s0
  const double root = std::sqrt(std::max(0.0, B * B + 4.0 * b * M * C));
  const double t = B >= 0.0 ? 2.0 * C / (B + root) : (root - B) / (2.0 * b * M);
  return h + std::clamp(t, 0.0, 1.0) * M;
}
}  // namespace

// ---------------------------------------------------------------------------------------------
ConvexPolygon::ConvexPolygon(const Ring& ring) : ring_(ring) {
  DIFFEOMAP_ASSERT(ring.size() >= 3, "a convex polygon needs at least three vertices");
  box_ = bounding_box(ring);
  const std::size_t n = ring.size();
  half_planes_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& a = ring[i];
    const Point2& b = ring[(i + 1) % n];
    Vector2 d = b - a;
    const double len = d.norm();
    DIFFEOMAP_ASSERT(len > 0.0, "convex polygon with a zero-length edge");
    const Vector2 nrm(d.y() / len, -d.x() / len);  // outward for CCW
    half_planes_.push_back({nrm, nrm.dot(a)});
  }
}

double ConvexPolygon::max_violation(const Point2& p) const {
  double m = -kInf;
  for (const HalfPlane& h : half_planes_) m = std::max(m, h.normal.dot(p) - h.offset);
  return m;
}

// ---------------------------------------------------------------------------------------------
struct ElementaryMap::Ray {
  Vector2 u{1.0, 0.0}, w{0.0, 1.0};  // along direction and transverse direction
  double a = 0.0;                    // along coordinate of the point
  double s0 = 0.0, s1 = 0.0, h = 0.0;
  double ds0 = 0.0, ds1 = 0.0, dh = 0.0;
  int e0 = -1, e1 = -1, eh = -1;
  Point2 base{0.0, 0.0};  // radial: c; parallel: t·w
};

ElementaryMap::ElementaryMap(const formats::MapStep& step)
    : kind_(step.kind), axis_(step.centre), cell_(step.cell), piece_(step.piece), step_(step) {
  scale_ = std::max(cell_.box().extent().norm(), 1e-300);
  if (!radial_kind(kind_)) {
    const double n = step.direction.norm();
    DIFFEOMAP_ASSERT(n > 0.0, "edge_parallel step without a direction");
    axis_ = step.direction / n;
    step_.direction = axis_;
  }
  std::vector<HalfPlane> planes = cell_.half_planes();
  planes.insert(planes.end(), piece_.half_planes().begin(), piece_.half_planes().end());
  cell_edges_ = cell_.edges();
  plane_count_ = static_cast<int>(planes.size());
  if (plane_count_ <= kInlinePlanes) {
    std::copy(planes.begin(), planes.end(), inline_planes_.begin());
  } else {
    more_planes_ = std::move(planes);
  }
}

bool ElementaryMap::in_cell(const Point2& x) const { return cell_.contains(x, 1e-12 * scale_); }

bool ElementaryMap::ray(const Point2& x, Ray& R) const {
  const double snap = 1e-13 * scale_;
  aim(x, R);
  if (!clip_cell(snap, R)) return false;
  // Outside the cell the map is the identity: the piece's interval is not needed.
  if (R.a < R.s0 || R.a > R.s1) return false;
  clip_piece(snap, R);
  return true;
}

void ElementaryMap::aim(const Point2& x, Ray& R) const {
  if (radial_kind(kind_)) {
    const Vector2 d = x - axis_;
    const double r = d.norm();
    if (r <= 1e-300) {
      R.u = Vector2(1.0, 0.0);
      R.a = 0.0;
    } else {
      R.u = d / r;
      R.a = r;
    }
    R.w = perp(R.u);
    R.base = axis_;
  } else {
    R.u = axis_;
    R.w = perp(R.u);
    R.a = R.u.dot(x);
    R.base = R.w * R.w.dot(x);
  }
}

bool ElementaryMap::clip_cell(double snap, Ray& R) const {
  const bool radial = radial_kind(kind_);
  const HalfPlane* planes = this->planes();
  const Interval c = clip(planes, cell_edges_, R.base, R.u, R.w, radial, snap);
  if (c.empty() || (radial && c.hi <= 0.0)) return false;
  R.s1 = c.hi;
  R.ds1 = c.dhi;
  R.e1 = c.ehi;
  switch (kind_) {
    case formats::StepKind::point_collapse:
    case formats::StepKind::point_collapse_root:
    case formats::StepKind::edge_front:
      R.s0 = 0.0;
      R.ds0 = 0.0;
      R.e0 = -1;
      break;
    case formats::StepKind::edge_back:
    case formats::StepKind::edge_parallel:
      R.s0 = c.lo;
      R.ds0 = c.dlo;
      R.e0 = c.elo;
      break;
  }
  return true;
}

void ElementaryMap::clip_piece(double snap, Ray& R) const {
  const bool radial = radial_kind(kind_);
  const HalfPlane* planes = this->planes();
  const Interval p = clip(planes + cell_edges_, plane_count_ - cell_edges_, R.base, R.u, R.w, radial, snap);
  if (near_kind(kind_)) {
    if (p.empty() || p.hi < R.s0) {  // the ray grazes or misses the piece: no stretch
      R.h = R.s0;
      R.dh = R.ds0;
      R.eh = -2;
    } else {
      R.h = std::min(p.hi, R.s1);
      R.dh = p.dhi;
      R.eh = p.ehi;
    }
  } else {
    if (p.empty() || p.lo > R.s1) {
      R.h = R.s1;
      R.dh = R.ds1;
      R.eh = -2;
    } else {
      R.h = std::max(p.lo, R.s0);
      R.dh = p.dlo;
      R.eh = p.elo;
    }
  }
}

namespace {
/// Assembles the global Jacobian from the local one in the basis (u, w).
Matrix2 to_global(const Vector2& u, const Vector2& w, const Matrix2& local) {
  Matrix2 Rm;
  Rm.col(0) = u;
  Rm.col(1) = w;
  return Rm * local * Rm.transpose();
}
}  // namespace

Point2 ElementaryMap::forward(const Point2& x, Matrix2* jacobian) const {
  if (jacobian) jacobian->setIdentity();
  Ray R;
  if (!ray(x, R)) return x;  // outside the cell
  const double a = R.a;
  const bool radial = radial_kind(kind_);
  const double L = R.s1 - R.s0, dL = R.ds1 - R.ds0;
  double g, ga, gt;
  if (near_kind(kind_)) {
    const double M = R.s1 - R.h, dM = R.ds1 - R.dh;
    if (a <= R.h || M <= 0.0) {  // inside the piece: collapse onto the near end
      g = R.s0;
      ga = 0.0;
      gt = R.ds0;
    } else if (concentrated()) {
      const RayValue c = concentrated_profile(a, R.s0, R.h, R.s1, R.ds0, R.dh, R.ds1, step_.concentration);
      g = c.g;
      ga = c.ga;
      gt = c.gt;
    } else {
      const double q = L / M;
      g = R.s0 + (a - R.h) * q;
      ga = q;
      gt = R.ds0 - R.dh * q + (a - R.h) * (dL * M - L * dM) / (M * M);
      if (kind_ == formats::StepKind::point_collapse_root) {
        const RayValue root = root_profile(a, {g, ga, gt}, R.s1, R.ds1, step_.root_core_fraction * scale_);
        g = root.g;
        ga = root.ga;
        gt = root.gt;
      }
    }
  } else {
    const double N = R.h - R.s0, dN = R.dh - R.ds0;
    if (a >= R.h || N <= 0.0) {  // inside the piece: collapse onto the far end
      g = R.s1;
      ga = 0.0;
      gt = R.ds1;
    } else {
      const double q = L / N;
      g = R.s0 + (a - R.s0) * q;
      ga = q;
      gt = R.ds0 - R.ds0 * q + (a - R.s0) * (dL * N - L * dN) / (N * N);
    }
  }
  if (jacobian) {
    Matrix2 local;
    if (radial) {
      if (a <= 1e-300) {
        local.setZero();
        if (g == 0.0 && ga == 0.0) local.setZero();
      } else {
        local << ga, gt / a, 0.0, g / a;
      }
    } else {
      local << ga, gt, 0.0, 1.0;
    }
    *jacobian = to_global(R.u, R.w, local);
  }
  return R.base + g * R.u;
}

Point2 ElementaryMap::inverse(const Point2& y) const {
  Ray R;
  if (!ray(y, R)) return y;
  const double g = R.a;
  const double L = R.s1 - R.s0;
  if (L <= 0.0) return y;
  double a;
  if (kind_ == formats::StepKind::point_collapse_root) {
    a = root_profile_inverse(g, R.h, R.s1, step_.root_core_fraction * scale_);
  } else if (concentrated()) {
    a = concentrated_profile_inverse(g, R.s0, R.h, R.s1, step_.concentration);
  } else if (near_kind(kind_)) {
    const double M = R.s1 - R.h;
    a = R.h + (g - R.s0) * M / L;
  } else {
    const double N = R.h - R.s0;
    a = R.s0 + (g - R.s0) * N / L;
  }
  return R.base + a * R.u;
}

std::uint64_t ElementaryMap::signature(const Point2& x) const {
  Ray R;
  if (!ray(x, R)) return 0;
  const bool in_piece = near_kind(kind_) ? R.a <= R.h : R.a >= R.h;
  std::uint64_t s = 1;
  s = s * 131 + (in_piece ? 1 : 2);
  s = s * 131 + static_cast<std::uint64_t>(R.e0 + 3);
  s = s * 131 + static_cast<std::uint64_t>(R.e1 + 3);
  s = s * 131 + static_cast<std::uint64_t>(R.eh + 3);
  return s;
}

// ---------------------------------------------------------------------------------------------
namespace {
constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;
constexpr std::uint64_t kFnvPrime = 1099511628211ull;

double box_tolerance(const Box2& b) { return 1e-12 * (b.extent().norm() + 1.0); }

bool in_box(const Box2& b, const Point2& p) {
  const double tol = box_tolerance(b);
  return p.x() >= b.min.x() - tol && p.x() <= b.max.x() + tol && p.y() >= b.min.y() - tol &&
         p.y() <= b.max.y() + tol;
}
}  // namespace

MapChain::MapChain(const std::vector<formats::MapStep>& steps) {
  maps_.reserve(steps.size());
  for (const auto& s : steps) maps_.emplace_back(s);
  std::vector<Box2> supports;
  supports.reserve(maps_.size());
  reach_.reserve(maps_.size());
  for (const auto& m : maps_) {
    supports.push_back(support(m));
    reach_.push_back(reach(m));
  }
  index_ = BoxGrid(supports);
  fnv_pow_.assign(maps_.size() + 1, 1);
  for (std::size_t k = 1; k < fnv_pow_.size(); ++k) fnv_pow_[k] = fnv_pow_[k - 1] * kFnvPrime;
}

Box2 MapChain::support(const ElementaryMap& m) {
  // Twice the box test's tolerance: the test can never pass outside the support.
  const double tol = 2.0 * box_tolerance(m.cell_box());
  return inflated(m.cell_box(), tol);
}

MapChain::Reach MapChain::reach(const ElementaryMap& m) {
  Reach r;
  r.box = m.cell_box();
  const Vector2 extent = r.box.extent();
  for (int axis = 0; axis < 2; ++axis)
    r.inverse_width[axis] = extent[axis] > 0.0 ? kOccupancySide / extent[axis] : 0.0;
  const double margin = 1e-9 * extent.norm() + 4.0 * box_tolerance(r.box);
  // The kinds whose rays start at the centre (s0 = 0) also move the points between the centre
  // and the cell. Those lie within the centre's distance from the cell, so the margin covers
  // them when the centre is on the cell (edge_front's apex) or nearer than half the margin;
  // otherwise no sub-rectangle is ruled out.
  const formats::StepKind kind = m.step().kind;
  const bool rays_from_centre = kind == formats::StepKind::point_collapse ||
                                kind == formats::StepKind::point_collapse_root ||
                                kind == formats::StepKind::edge_front;
  const Point2& centre = m.step().centre;
  if (rays_from_centre && m.cell().max_violation(centre) > 0.0 &&
      distance_to_ring(m.cell().ring(), centre) > 0.5 * margin)
    return r;
  r.occupied = 0;
  const Vector2 width = extent / kOccupancySide;
  for (int row = 0; row < kOccupancySide; ++row) {
    for (int column = 0; column < kOccupancySide; ++column) {
      const Point2 lo = r.box.min + Vector2(column * width.x(), row * width.y()) - Vector2::Constant(margin);
      const Point2 hi = lo + width + Vector2::Constant(2.0 * margin);
      const Point2 corners[4] = {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
      bool outside = false;
      for (const HalfPlane& h : m.cell().half_planes()) {
        bool all_out = true;
        for (const Point2& c : corners) all_out = all_out && h.normal.dot(c) - h.offset > 0.0;
        outside = outside || all_out;
      }
      if (!outside) r.occupied |= std::uint64_t{1} << (row * kOccupancySide + column);
    }
  }
  return r;
}

bool MapChain::may_move(std::size_t i, const Point2& p) const {
  const Reach& r = reach_[i];
  if (!in_box(r.box, p)) return false;
  const auto cell = [](double offset, double inverse_width) {
    return std::clamp(static_cast<int>(offset * inverse_width), 0, kOccupancySide - 1);
  };
  const int column = cell(p.x() - r.box.min.x(), r.inverse_width.x());
  const int row = cell(p.y() - r.box.min.y(), r.inverse_width.y());
  return (r.occupied >> (row * kOccupancySide + column)) & 1u;
}

const std::int32_t* MapChain::after(const BoxGrid::Items& items, std::size_t map) {
  return std::upper_bound(items.begin(), items.end(), static_cast<std::int32_t>(map));
}

const std::int32_t* MapChain::before(const BoxGrid::Items& items, std::size_t map) {
  return std::lower_bound(items.begin(), items.end(), static_cast<std::int32_t>(map));
}

// The maps whose box does not contain the current point are the identity there and are skipped;
// the index finds the others without looking at every box. The candidates are those of the
// point's bucket, found again only when a map moves the point.
Point2 MapChain::phi(const Point2& x, Matrix2* jacobian) const {
  Point2 p = x;
  if (jacobian) jacobian->setIdentity();
  Matrix2 J;
  BoxGrid::Items candidates = index_.at(p);
  for (const std::int32_t* next = candidates.begin(); next != candidates.end();) {
    const std::size_t i = static_cast<std::size_t>(*next++);
    if (!may_move(i, p)) continue;
    const ElementaryMap& m = maps_[i];
    const Point2 moved = jacobian ? m.forward(p, &J) : m.forward(p);
    if (jacobian) *jacobian = J * *jacobian;
    if (moved != p) {
      candidates = index_.at(moved);
      next = after(candidates, i);
    }
    p = moved;
  }
  return p;
}

Point2 MapChain::phi_inv(const Point2& y, Matrix2* jacobian) const {
  Point2 p = y;
  BoxGrid::Items candidates = index_.at(p);
  for (const std::int32_t* previous = candidates.end(); previous != candidates.begin();) {
    const std::size_t i = static_cast<std::size_t>(*--previous);
    if (!may_move(i, p)) continue;
    const Point2 moved = maps_[i].inverse(p);
    if (moved != p) {
      candidates = index_.at(moved);
      previous = before(candidates, i);
    }
    p = moved;
  }
  if (jacobian) {
    Matrix2 J;
    phi(p, &J);
    const double det = J.determinant();
    if (det != 0.0 && std::isfinite(det)) {
      *jacobian = J.inverse();
    } else {
      jacobian->setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  return p;
}

std::uint64_t MapChain::signature(const Point2& x) const {
  // Every map whose box does not contain the point contributes (s ^ 0)·prime = s·prime: a run of
  // skipped maps multiplies by the prime to the power of its length.
  Point2 p = x;
  std::uint64_t s = kFnvOffset;
  std::size_t done = 0;  // maps accounted for
  BoxGrid::Items candidates = index_.at(p);
  for (const std::int32_t* next = candidates.begin(); next != candidates.end();) {
    const std::size_t i = static_cast<std::size_t>(*next++);
    const ElementaryMap& m = maps_[i];
    s *= fnv_pow_[i - done];
    done = i + 1;
    if (!may_move(i, p)) {
      s *= kFnvPrime;
      continue;
    }
    s = (s ^ m.signature(p)) * kFnvPrime;
    const Point2 moved = m.forward(p);
    if (moved != p) {
      candidates = index_.at(moved);
      next = after(candidates, i);
    }
    p = moved;
  }
  return s * fnv_pow_[maps_.size() - done];
}

// ---------------------------------------------------------------------------------------------
double distance_to_ring(const Ring& ring, const Point2& p) {
  double best = kInf;
  const std::size_t n = ring.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& a = ring[i];
    const Point2& b = ring[(i + 1) % n];
    const Vector2 ab = b - a;
    const double l2 = ab.squaredNorm();
    double t = l2 > 0.0 ? (p - a).dot(ab) / l2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

}  // namespace diffeomap::runtime
