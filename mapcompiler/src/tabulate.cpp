// Tabulation of φ, φ⁻¹ and the resampling table; the table evaluator.
#include "diffeomap/mapcompiler/tabulate.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/box_grid.hpp"
#include "det_integral.hpp"
#include "map_domain.hpp"
#include "parallel.hpp"
#include "singular_values.hpp"

namespace diffeomap::mapcompiler {

namespace {

using formats::GridSpec;
namespace nf = formats::node_flags;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

GridSpec node_grid(const Box2& b, int n) {
  GridSpec g;
  const Vector2 e = b.extent();
  const double L = std::max(e.x(), e.y());
  const double h = L / (n - 1);
  const int nx = std::max(2, static_cast<int>(std::lround(e.x() / h)) + 1);
  const int ny = std::max(2, static_cast<int>(std::lround(e.y() / h)) + 1);
  g.origin = b.min;
  g.spacing = Vector2(e.x() / (nx - 1), e.y() / (ny - 1));
  g.size = Size2(nx, ny);
  return g;
}

GridSpec centre_grid(const Box2& b, int m) {
  GridSpec g;
  const Vector2 e = b.extent();
  const double L = std::max(e.x(), e.y());
  const double h = L / m;
  const int mx = std::max(1, static_cast<int>(std::lround(e.x() / h)));
  const int my = std::max(1, static_cast<int>(std::lround(e.y() / h)));
  g.spacing = Vector2(e.x() / mx, e.y() / my);
  g.origin = b.min + 0.5 * g.spacing;
  g.size = Size2(mx, my);
  return g;
}

/// Runs fn(row) for rows [0, n) on `threads` threads; the calling thread reports progress.
template <class Fn>
void parallel_rows(int n, int threads, const Progress& progress, const std::string& stage, Fn fn) {
  parallel_for(n, threads, fn, [&](int done) {
    if (progress && done % std::max(1, n / 20) == 0) progress(stage, static_cast<double>(done) / n);
  });
  if (progress) progress(stage, 1.0);
}

/// The point (a, b) interpolated in grid cell (i, j) at fractions (fx, fy), with geometry.hpp's
/// bilinear: the rounding of the runtime's table lookup.
Point2 table_point(const std::vector<double>& a, const std::vector<double>& b, const GridSpec& g, int i,
                   int j, double fx, double fy) {
  const std::size_t i00 = g.index(i, j), i10 = g.index(i + 1, j), i01 = g.index(i, j + 1),
                    i11 = g.index(i + 1, j + 1);
  return Point2(diffeomap::bilinear(a[i00], a[i10], a[i01], a[i11], fx, fy),
                diffeomap::bilinear(b[i00], b[i10], b[i01], b[i11], fx, fy));
}

/// Locates p in the grid: cell (i, j) and fractions; false when outside the grid box.
bool locate(const GridSpec& g, const Point2& p, int& i, int& j, double& fx, double& fy) {
  const double gx = (p.x() - g.origin.x()) / g.spacing.x();
  const double gy = (p.y() - g.origin.y()) / g.spacing.y();
  const double ex = 1e-9;
  if (!(gx >= -ex && gy >= -ex && gx <= g.size.x() - 1 + ex && gy <= g.size.y() - 1 + ex)) return false;
  i = std::clamp(static_cast<int>(std::floor(gx)), 0, g.size.x() - 2);
  j = std::clamp(static_cast<int>(std::floor(gy)), 0, g.size.y() - 2);
  fx = std::clamp(gx - i, 0.0, 1.0);
  fy = std::clamp(gy - j, 0.0, 1.0);
  return true;
}

/// Grid cells whose box meets the cell box of some elementary map (elsewhere φ = φ⁻¹ = identity).
std::vector<std::uint8_t> touched_cells(const GridSpec& g, const std::vector<formats::MapStep>& steps) {
  std::vector<std::uint8_t> t(g.nodes(), 0);
  for (const auto& s : steps) {
    const Box2 b = bounding_box(s.cell);
    const int i0 = std::max(0, static_cast<int>(std::floor((b.min.x() - g.origin.x()) / g.spacing.x())) - 1);
    const int j0 = std::max(0, static_cast<int>(std::floor((b.min.y() - g.origin.y()) / g.spacing.y())) - 1);
    const int i1 = std::min(g.size.x() - 1, static_cast<int>(std::ceil((b.max.x() - g.origin.x()) / g.spacing.x())) + 1);
    const int j1 = std::min(g.size.y() - 1, static_cast<int>(std::ceil((b.max.y() - g.origin.y()) / g.spacing.y())) + 1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) t[g.index(i, j)] = 1;
  }
  return t;
}

/// Marks straddling cells of a node table from exact evaluations at edge midpoints and centres.
/// value(p) → exact value; dom(p) → domain membership; (a, b) the node values.
template <class Value, class Dom>
void mark_straddle(const GridSpec& g, const std::vector<double>& a, const std::vector<double>& b,
                   std::vector<std::uint8_t>& flags, Value value, Dom dom, double tol, int threads,
                   const Progress& progress, const std::string& stage,
                   const std::vector<std::uint8_t>& touched) {
  const int nx = g.size.x(), ny = g.size.y();
  const Vector2 h = g.spacing;
  // An edge midpoint is probed once for the two cells that share the edge: the bilinear value
  // there is the linear interpolation along the edge either way. bad = domain mismatch with the
  // edge's first node, or interpolation error above tol.
  std::vector<std::uint8_t> bad_h(g.nodes(), 0), bad_v(g.nodes(), 0);
  auto probe_bad = [&](const Point2& p, bool f_ref, bool is_touched, const Point2& interp) {
    const bool fp = dom(p);
    if (fp != f_ref) return true;
    if (!fp || !is_touched) return false;  // identity there: bilinear is exact
    return !((value(p) - interp).norm() <= tol);
  };
  parallel_rows(ny, threads, progress, stage + "-edges", [&](int j) {
    for (int i = 0; i < nx; ++i) {
      const std::size_t k = g.index(i, j);
      const bool f = flags[k] & nf::kFree;
      const Point2 o = g.node(i, j);
      if (i + 1 < nx) {
        const std::size_t k1 = g.index(i + 1, j);
        const Point2 mid(0.5 * (a[k] + a[k1]), 0.5 * (b[k] + b[k1]));
        bad_h[k] = probe_bad(o + Vector2(0.5 * h.x(), 0.0), f, touched[k], mid);
      }
      if (j + 1 < ny) {
        const std::size_t k1 = g.index(i, j + 1);
        const Point2 mid(0.5 * (a[k] + a[k1]), 0.5 * (b[k] + b[k1]));
        bad_v[k] = probe_bad(o + Vector2(0.0, 0.5 * h.y()), f, touched[k], mid);
      }
    }
  });
  std::vector<std::uint8_t> straddle(g.nodes(), 0);
  parallel_rows(ny - 1, threads, progress, stage, [&](int j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const std::size_t k00 = g.index(i, j), k10 = g.index(i + 1, j), k01 = g.index(i, j + 1),
                        k11 = g.index(i + 1, j + 1);
      const bool f00 = flags[k00] & nf::kFree, f10 = flags[k10] & nf::kFree, f01 = flags[k01] & nf::kFree,
                 f11 = flags[k11] & nf::kFree;
      const bool edges_bad = bad_h[k00] || bad_h[k01] || bad_v[k00] || bad_v[k10];
      bool s = !(f00 == f10 && f00 == f01 && f00 == f11) || edges_bad;
      bool any_free = f00 || f10 || f01 || f11 || edges_bad;
      if (!s) {
        const Point2 p = g.node(i, j) + 0.5 * h;
        const bool fp = dom(p);
        any_free |= fp;
        s = probe_bad(p, f00, touched[k00], table_point(a, b, g, i, j, 0.5, 0.5));
      }
      if (s && any_free) straddle[k00] = 1;
    }
  });
  for (std::size_t k = 0; k < straddle.size(); ++k)
    if (straddle[k]) flags[k] |= nf::kStraddle;
}

/// Flags the cells that contain one of `points` (and their neighbours).
void mark_points(const GridSpec& g, const std::vector<Point2>& points, int radius,
                 std::vector<std::uint8_t>& flags) {
  for (const auto& p : points) {
    int i, j;
    double fx, fy;
    if (!locate(g, p, i, j, fx, fy)) continue;
    for (int dj = -radius; dj <= radius; ++dj)
      for (int di = -radius; di <= radius; ++di) {
        const int a = i + di, b = j + dj;
        if (a < 0 || b < 0 || a + 1 >= g.size.x() || b + 1 >= g.size.y()) continue;
        flags[g.index(a, b)] |= nf::kStraddle;
      }
  }
}

/// Flags every cell that an edge of one of `rings` crosses: an obstacle thinner than a cell (a
/// spike, a sliver) can leave all of a cell's corners and probes free while φ folds across it.
/// The edges are walked in steps of a quarter cell, so the cost is their length, not the grid.
void mark_edges(const GridSpec& g, const std::vector<const Ring*>& rings, std::vector<std::uint8_t>& flags) {
  const double step = 0.25 * std::min(g.spacing.x(), g.spacing.y());
  for (const Ring* r : rings) {
    for (std::size_t e = 0; e < r->size(); ++e) {
      const Point2& a = (*r)[e];
      const Point2& b = (*r)[(e + 1) % r->size()];
      const int samples = 1 + static_cast<int>(std::ceil((b - a).norm() / step));
      for (int k = 0; k <= samples; ++k) {
        int i, j;
        double fx, fy;
        if (locate(g, a + (static_cast<double>(k) / samples) * (b - a), i, j, fx, fy))
          flags[g.index(i, j)] |= nf::kStraddle;
      }
    }
  }
}

}  // namespace

namespace {

/// What every table is computed from: the exact chain, the domain tests and the options.
struct TableInputs {
  const formats::DmapFile& map;
  const runtime::MapChain& chain;
  const MapDomain& dom;
  const TabulateOptions& options;
  double tol;   ///< straddle tolerance, unit (straddle_tol · diam of the hull's box)
  int threads;  ///< ≥ 1
};

/// φ, Jφ and the node flags over bbox(F); cells that straddle ∂F, hold a vertex or are crossed
/// by an edge of ∂F are flagged for exact evaluation.
formats::PhiTable phi_table(const TableInputs& in) {
  formats::PhiTable P;
  P.grid = node_grid(bounding_box(in.map.region), in.options.grid_n);
  const std::size_t n = P.grid.nodes();
  P.u.assign(n, 0.0);
  P.v.assign(n, 0.0);
  P.jacobian.assign(4 * n, 0.0f);
  P.flags.assign(n, 0);
  parallel_rows(P.grid.size.y(), in.threads, in.options.progress, "phi", [&](int j) {
    for (int i = 0; i < P.grid.size.x(); ++i) {
      const Point2 x = P.grid.node(i, j);
      const std::size_t k = P.grid.index(i, j);
      Matrix2 J;
      const Point2 u = in.chain.phi(x, &J);
      P.u[k] = u.x();
      P.v[k] = u.y();
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 2; ++c) P.jacobian[4 * k + 2 * r + c] = static_cast<float>(J(r, c));
      std::uint8_t f = 0;
      if (!in.dom.in_region(x)) f |= nf::kOutside;
      else if (in.dom.in_obstacle(x)) f |= nf::kObstacle;
      else f |= nf::kFree;
      P.flags[k] = f;
    }
  });
  mark_straddle(
      P.grid, P.u, P.v, P.flags, [&](const Point2& p) { return in.chain.phi(p); },
      [&](const Point2& p) { return in.dom.free(p); }, in.tol, in.threads, in.options.progress, "phi-flags",
      touched_cells(P.grid, in.map.steps));
  std::vector<Point2> verts;
  for (const auto& ob : in.map.obstacles) verts.insert(verts.end(), ob.begin(), ob.end());
  verts.insert(verts.end(), in.map.region.begin(), in.map.region.end());
  mark_points(P.grid, verts, 1, P.flags);
  std::vector<const Ring*> boundary{&in.map.region};
  for (const auto& ob : in.map.obstacles) boundary.push_back(&ob);
  mark_edges(P.grid, boundary, P.flags);
  return P;
}

/// φ⁻¹, |det Jφ⁻¹| and the node flags over bbox(conv(Q)); cells that straddle ∂conv(Q) or lie
/// next to a collapse point or a hull vertex are flagged for exact evaluation.
formats::PhiInvTable phi_inv_table(const TableInputs& in) {
  formats::PhiInvTable I;
  I.grid = node_grid(bounding_box(in.map.hull), in.options.grid_n);
  const std::size_t m = I.grid.nodes();
  I.x.assign(m, 0.0);
  I.y.assign(m, 0.0);
  I.det.assign(m, 0.0f);
  I.flags.assign(m, 0);
  const double knear = 1.01 * I.grid.spacing.norm();
  parallel_rows(I.grid.size.y(), in.threads, in.options.progress, "phi-inv", [&](int j) {
    for (int i = 0; i < I.grid.size.x(); ++i) {
      const Point2 y = I.grid.node(i, j);
      const std::size_t k = I.grid.index(i, j);
      Matrix2 Ji;
      const Point2 x = in.chain.phi_inv(y, &Ji);
      I.x[k] = x.x();
      I.y[k] = x.y();
      const double d = std::abs(Ji.determinant());
      I.det[k] = std::isfinite(d) ? static_cast<float>(d) : 0.0f;
      std::uint8_t f = 0;
      if (!in.dom.in_hull(y)) {
        f |= nf::kOutside;
      } else {
        if (!in.dom.near_k(y, in.dom.tol)) f |= nf::kFree;
        if (in.dom.near_k(y, knear)) f |= nf::kCollapse;
      }
      I.flags[k] = f;
    }
  });
  mark_straddle(
      I.grid, I.x, I.y, I.flags, [&](const Point2& p) { return in.chain.phi_inv(p); },
      [&](const Point2& p) { return in.dom.in_hull(p); }, in.tol, in.threads, in.options.progress, "phi-inv-flags",
      touched_cells(I.grid, in.map.steps));
  mark_points(I.grid, in.map.collapse_points, 2, I.flags);
  mark_points(I.grid, in.map.hull, 1, I.flags);
  return I;
}

/// The resampling table over bbox(conv(Q)): per cell centre its preimage and the cell's area
/// weight ∫|det Jφ⁻¹| (refined next to K).
formats::ResampleTable resample_table(const TableInputs& in) {
  const TabulateOptions& o = in.options;
  formats::ResampleTable R;
  const int dn = o.density_n > 0 ? o.density_n : std::max(2, o.grid_n / 2);
  R.grid = centre_grid(bounding_box(in.map.hull), dn);
  const std::size_t r = R.grid.nodes();
  R.x.assign(r, 0.0);
  R.y.assign(r, 0.0);
  R.weight.assign(r, 0.0);
  const double dA = R.grid.spacing.x() * R.grid.spacing.y();
  parallel_rows(R.grid.size.y(), in.threads, o.progress, "resample", [&](int j) {
    for (int i = 0; i < R.grid.size.x(); ++i) {
      const Point2 w = R.grid.node(i, j);
      const std::size_t k = R.grid.index(i, j);
      if (!in.dom.in_hull(w) || in.dom.near_k(w, in.dom.tol)) {
        R.x[k] = w.x();
        R.y[k] = w.y();
        continue;
      }
      Matrix2 Ji;
      const Point2 x = in.chain.phi_inv(w, &Ji);
      R.x[k] = x.x();
      R.y[k] = x.y();
      const double dc = std::abs(Ji.determinant());
      const bool singular = !std::isfinite(dc) || dc > kDetSingular;
      const int sub = det_subdivision(singular, R.grid.spacing.norm(), [&](double r) { return in.dom.near_k(w, r); });
      if (sub > 1) {
        R.weight[k] = det_integral(in.chain, w, R.grid.spacing.x(), R.grid.spacing.y(), sub,
                                   [&](const Point2& q) { return in.dom.in_hull(q) && !in.dom.near_k(q, in.dom.tol); });
      } else {
        R.weight[k] = std::isfinite(dc) ? dc * dA : 0.0;
      }
    }
  });
  return R;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
void tabulate(formats::DmapFile& map, const TabulateOptions& o) {
  DIFFEOMAP_ASSERT(o.grid_n >= 3, "grid needs at least 3 nodes per side");
  const runtime::MapChain chain(map.steps);
  const MapDomain dom(map);
  const double diam = bounding_box(map.hull).extent().norm();
  const TableInputs in{map, chain, dom, o, o.straddle_tol * diam, std::max(1, o.threads)};
  map.phi = phi_table(in);
  map.phi_inv = phi_inv_table(in);
  map.resample = resample_table(in);
}

namespace {
/// Probes per side of a cell's sub-grid in flag_missing_cells, at quarters of the cell (corners
/// excluded: the nodes are exact).
constexpr int kTrustProbesPerSide = 5;
/// The most cells flag_missing_cells probes per call: the spread stays local.
constexpr int kMaxTrustProbedCells = 4096;

/// True when bilinear interpolation in cell (i, j) misses value() by more than tol at a sub-grid
/// probe inside the domain.
template <class Value, class Dom>
bool cell_misses(const GridSpec& g, const std::vector<double>& a, const std::vector<double>& b, int i, int j,
                 Value value, Dom dom, double tol) {
  const int n = kTrustProbesPerSide - 1;
  for (int t = 0; t <= n; ++t)
    for (int s = 0; s <= n; ++s) {
      if ((s == 0 || s == n) && (t == 0 || t == n)) continue;
      const double fx = static_cast<double>(s) / n, fy = static_cast<double>(t) / n;
      const Point2 p = g.node(i, j) + Vector2(fx * g.spacing.x(), fy * g.spacing.y());
      if (!dom(p)) continue;
      if (!((value(p) - table_point(a, b, g, i, j, fx, fy)).norm() <= tol)) return true;
    }
  return false;
}

/// flag_missing_cells on one table: the seed cells pinned, then the spread to neighbours that
/// miss.
template <class Value, class Dom>
int flag_spreading(const GridSpec& g, const std::vector<double>& a, const std::vector<double>& b,
                   std::vector<std::uint8_t>& flags, const std::vector<Point2>& seeds, Value value, Dom dom,
                   double tol) {
  std::vector<std::uint8_t> seen(g.nodes(), 0);
  std::vector<std::pair<int, int>> todo;  // (cell, seed?)
  for (const Point2& p : seeds) {
    int i = 0, j = 0;
    double fx = 0.0, fy = 0.0;
    if (locate(g, p, i, j, fx, fy)) todo.emplace_back(static_cast<int>(g.index(i, j)), 1);
  }
  int flagged = 0, probed = 0;
  for (std::size_t next = 0; next < todo.size() && probed < kMaxTrustProbedCells; ++next) {
    const auto [k, seed] = todo[next];
    if (seen[static_cast<std::size_t>(k)]) continue;
    seen[static_cast<std::size_t>(k)] = 1;
    ++probed;
    const int i = k % g.size.x(), j = k / g.size.x();
    std::uint8_t& f = flags[static_cast<std::size_t>(k)];
    if (!(f & nf::kPinned)) {
      if (!seed && !cell_misses(g, a, b, i, j, value, dom, tol)) continue;
      f |= nf::kStraddle | nf::kPinned;
      ++flagged;
    }
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di)
        if (i + di >= 0 && j + dj >= 0 && i + di + 1 < g.size.x() && j + dj + 1 < g.size.y())
          todo.emplace_back(static_cast<int>(g.index(i + di, j + dj)), 0);
  }
  return flagged;
}
}  // namespace

int flag_missing_cells(formats::DmapFile& map, const std::vector<Point2>& points_of_F, bool inverse) {
  const runtime::MapChain chain(map.steps);
  const MapDomain dom(map);
  // The runtime's re-qualification tolerance: a cell that misses by less keeps the contract.
  const double tol = runtime::MapOptions{}.requalify_tol * bounding_box(map.hull).extent().norm();
  if (!inverse)
    return flag_spreading(
        map.phi.grid, map.phi.u, map.phi.v, map.phi.flags, points_of_F, [&](const Point2& p) { return chain.phi(p); },
        [&](const Point2& p) { return dom.free(p); }, tol);
  std::vector<Point2> images;
  for (const Point2& p : points_of_F) images.push_back(chain.phi(p));
  return flag_spreading(
      map.phi_inv.grid, map.phi_inv.x, map.phi_inv.y, map.phi_inv.flags, images,
      [&](const Point2& q) { return chain.phi_inv(q); }, [&](const Point2& q) { return dom.in_hull(q); }, tol);
}

// ---------------------------------------------------------------------------------------------
MapEvaluator::MapEvaluator(const formats::DmapFile& map)
    : map_(map), chain_(map.steps), domain_(std::make_shared<MapDomain>(map)) {
  diam_ = map.stats.diameter > 0 ? map.stats.diameter : bounding_box(map.hull).extent().norm();
  if (map.phi.grid.nodes() == 0 && map.phi_inv.grid.nodes() == 0) return;  // exact maps only
  try {
    lookup_ = std::make_shared<const runtime::Map>(map, "tables");
  } catch (const Error& e) {
    table_error_ = e.what();
  }
}

bool MapEvaluator::in_free_space(const Point2& x) const {
  if (!std::isfinite(x.x()) || !std::isfinite(x.y())) return false;
  return domain_->free(x);
}

bool MapEvaluator::in_target(const Point2& y) const {
  if (!std::isfinite(y.x()) || !std::isfinite(y.y())) return false;
  return domain_->in_hull(y) && !domain_->near_k(y, 1e-12 * diam_);
}

std::optional<Point2> MapEvaluator::phi(const Point2& x, bool exact) const {
  if (!exact && tabulated()) return lookup_ ? lookup_->phi(x) : std::nullopt;
  if (!in_free_space(x)) return std::nullopt;
  return chain_.phi(x);
}

std::optional<Matrix2> MapEvaluator::jacobian(const Point2& x, bool exact) const {
  if (!exact && tabulated()) return lookup_ ? lookup_->jacobian(x) : std::nullopt;
  if (!in_free_space(x)) return std::nullopt;
  Matrix2 J;
  chain_.phi(x, &J);
  return J;
}

std::optional<Point2> MapEvaluator::phi_inv(const Point2& y, bool exact) const {
  if (!exact && tabulated()) return lookup_ ? lookup_->phi_inv(y) : std::nullopt;
  if (!in_target(y)) return std::nullopt;
  return chain_.phi_inv(y);
}

std::optional<double> MapEvaluator::det_inv(const Point2& y, bool exact) const {
  if (!exact && tabulated()) return lookup_ ? lookup_->det_jacobian_inv(y) : std::nullopt;
  if (!in_target(y)) return std::nullopt;
  Matrix2 Ji;
  chain_.phi_inv(y, &Ji);
  return std::abs(Ji.determinant());
}

// ---------------------------------------------------------------------------------------------
WarpedGrid warped_grid(const MapEvaluator& ev, int lines, int samples) {
  DIFFEOMAP_ASSERT(lines >= 2 && samples >= 2, "warped_grid needs at least 2 lines and 2 samples");
  WarpedGrid out;
  const Box2 b = bounding_box(ev.map().region);
  for (int dir = 0; dir < 2; ++dir) {
    for (int l = 0; l < lines; ++l) {
      std::vector<Point2> cur, img;
      for (int k = 0; k < samples; ++k) {
        const double t = static_cast<double>(l) / (lines - 1), u = static_cast<double>(k) / (samples - 1);
        const Point2 p = dir == 0 ? Point2(b.min.x() + u * b.extent().x(), b.min.y() + t * b.extent().y())
                                  : Point2(b.min.x() + t * b.extent().x(), b.min.y() + u * b.extent().y());
        const auto q = ev.phi(p, true);
        if (q) {
          cur.push_back(p);
          img.push_back(*q);
        } else if (cur.size() >= 2) {
          out.original.push_back(std::move(cur));
          out.image.push_back(std::move(img));
          cur.clear();
          img.clear();
        } else {
          cur.clear();
          img.clear();
        }
      }
      if (cur.size() >= 2) {
        out.original.push_back(std::move(cur));
        out.image.push_back(std::move(img));
      }
    }
  }
  return out;
}

std::vector<double> cond_field(const MapEvaluator& ev, const formats::GridSpec& grid) {
  std::vector<double> out(grid.nodes(), std::numeric_limits<double>::quiet_NaN());
  for (int j = 0; j < grid.size.y(); ++j)
    for (int i = 0; i < grid.size.x(); ++i) {
      const auto J = ev.jacobian(grid.node(i, j), true);
      if (!J) continue;
      out[grid.index(i, j)] = condition_number(*J);
    }
  return out;
}

}  // namespace diffeomap::mapcompiler
