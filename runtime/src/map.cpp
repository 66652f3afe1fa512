#include "diffeomap/runtime/map.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/text.hpp"

namespace diffeomap::runtime {

namespace {
namespace nf = formats::node_flags;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Locates p in a node grid: cell (i, j) and the fractions (a, b) in [0, 1]. False when outside.
inline bool locate(const Point2& p, const Point2& origin, double inv_dx, double inv_dy, int nx,
                   int ny, int& i, int& j, double& a, double& b) {
  const double fx = (p.x() - origin.x()) * inv_dx;
  const double fy = (p.y() - origin.y()) * inv_dy;
  if (!(fx >= 0.0 && fy >= 0.0 && fx <= nx - 1 && fy <= ny - 1)) return false;
  i = std::min(static_cast<int>(fx), nx - 2);
  j = std::min(static_cast<int>(fy), ny - 2);
  a = fx - i;
  b = fy - j;
  return true;
}

// bilinear() over four nodes of one channel (float channels are read as double).
template <class T>
inline double bilerp(const std::vector<T>& v, std::size_t k00, std::size_t k10, std::size_t k01,
                     std::size_t k11, double a, double b) {
  return bilinear<double>(v[k00], v[k10], v[k01], v[k11], a, b);
}

void check_grid(const formats::GridSpec& g, std::size_t channels_ok, const std::string& name,
                const char* what) {
  if (g.size.x() < 2 || g.size.y() < 2 || !(g.spacing.x() > 0) || !(g.spacing.y() > 0) ||
      !g.origin.allFinite())
    throw Error(name + ": " + what + " table: grid must have ≥ 2×2 nodes and positive spacing");
  if (!channels_ok) throw Error(name + ": " + what + " table: channel sizes do not match the grid");
}

// `exact(x)` evaluates the map exactly; `u`, `v` are the tabulated channels; tol in length units.
inline bool test_bit(const std::vector<std::uint64_t>& bits, std::size_t k) {
  return (bits[k >> 6] >> (k & 63)) & 1u;
}

template <class Exact, class Clear>
std::vector<std::uint64_t> fast_cells(const formats::GridSpec& g, const std::vector<std::uint8_t>& flags,
                                     const std::vector<double>& u, const std::vector<double>& v,
                                     double tol, const Exact& exact, const Clear& clear) {
  const int nx = g.size.x(), ny = g.size.y();
  std::vector<std::uint64_t> fast((static_cast<std::size_t>(nx - 1) * (ny - 1) + 63) / 64, 0);
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const std::uint8_t f00 = flags[g.index(i, j)], f10 = flags[g.index(i + 1, j)];
      const std::uint8_t f01 = flags[g.index(i, j + 1)], f11 = flags[g.index(i + 1, j + 1)];
      const bool all_free = (f00 & f10 & f01 & f11 & nf::kFree) != 0;
      const bool bad = ((f00 | f10 | f01 | f11) & (nf::kObstacle | nf::kOutside | nf::kCollapse)) != 0;
      bool ok = all_free && !bad && !(f00 & nf::kPinned);
      if (ok && (f00 & nf::kStraddle)) {
        ok = tol > 0.0 && clear(i, j);
        const std::size_t k00 = g.index(i, j), k10 = k00 + 1, k01 = k00 + nx, k11 = k01 + 1;
        static constexpr double kSamples[9][2] = {{0.5, 0.5}, {0.5, 0.0}, {0.0, 0.5}, {0.5, 1.0}, {1.0, 0.5},
                                                  {0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}};
        for (int s = 0; ok && s < 9; ++s) {
          const double a = kSamples[s][0], b = kSamples[s][1];
          const Point2 x = g.node(i, j) + Vector2(a * g.spacing.x(), b * g.spacing.y());
          const Point2 t(bilerp(u, k00, k10, k01, k11, a, b), bilerp(v, k00, k10, k01, k11, a, b));
          const Point2 e = exact(x);
          ok = e.allFinite() && (t - e).norm() <= tol;
        }
      }
      const std::size_t c = static_cast<std::size_t>(j) * (nx - 1) + i;
      if (ok) fast[c >> 6] |= std::uint64_t{1} << (c & 63);
    }
  return fast;
}

// Throws diffeomap::Error "NAME: ..." when a ring has < 3 vertices or a table's grid or channel sizes are unusable.
void check_tables(const formats::DmapFile& file, const std::string& name) {
  const formats::PhiTable& f = file.phi;
  const formats::PhiInvTable& g = file.phi_inv;
  const std::size_t fn = f.grid.nodes(), gn = g.grid.nodes();
  if (file.region.size() < 3) throw Error(name + ": region has fewer than 3 vertices");
  if (file.hull.size() < 3) throw Error(name + ": hull has fewer than 3 vertices");
  for (const Ring& o : file.obstacles)
    if (o.size() < 3) throw Error(name + ": an obstacle has fewer than 3 vertices");
  check_grid(f.grid, f.u.size() == fn && f.v.size() == fn && f.jacobian.size() == 4 * fn && f.flags.size() == fn,
             name, "phi");
  check_grid(g.grid, g.x.size() == gn && g.y.size() == gn && g.det.size() == gn && g.flags.size() == gn,
             name, "phi_inv");
  const formats::ResampleTable& r = file.resample;
  if (r.x.size() != r.grid.nodes() || r.y.size() != r.grid.nodes() || r.weight.size() != r.grid.nodes())
    throw Error(name + ": resample table: channel sizes do not match the grid");
}

// The exact φ at the (R+1)² sub-nodes o + (a·h.x, b·h.y) of a refined patch, (u, v) interleaved (map's unit).
template <int R>
std::vector<double> exact_patch(const MapChain& chain, const Point2& o, const Vector2& h) {
  std::vector<double> patch(2 * (R + 1) * (R + 1));
  for (int b = 0; b <= R; ++b)
    for (int a = 0; a <= R; ++a) {
      const Point2 y = chain.phi(o + Vector2(a * h.x(), b * h.y()));
      patch[2 * (b * (R + 1) + a)] = y.x();
      patch[2 * (b * (R + 1) + a) + 1] = y.y();
    }
  return patch;
}

// True when bilinear reads of exact_patch() are within tol (map's unit) of φ at each sub-cell's centre and edges.
template <int R>
bool patch_fits(const MapChain& chain, const Point2& o, const Vector2& h, const std::vector<double>& patch,
                double tol) {
  bool ok = true;
  static constexpr double kSamples[5][2] = {{0.5, 0.5}, {0.5, 0.0}, {0.0, 0.5}, {0.5, 1.0}, {1.0, 0.5}};
  for (int sb = 0; ok && sb < R; ++sb)
    for (int sa = 0; ok && sa < R; ++sa)
      for (int s = 0; ok && s < 5; ++s) {
        const double fa = kSamples[s][0], fb = kSamples[s][1];
        const Point2 x = o + Vector2((sa + fa) * h.x(), (sb + fb) * h.y());
        const double* p00 = &patch[2 * (sb * (R + 1) + sa)];
        const double* p01 = p00 + 2 * (R + 1);
        const Point2 t(bilinear(p00[0], p00[2], p01[0], p01[2], fa, fb),
                       bilinear(p00[1], p00[3], p01[1], p01[3], fa, fb));
        const Point2 e = chain.phi(x);
        ok = e.allFinite() && (t - e).norm() <= tol;
      }
  return ok;
}

}  // namespace

std::shared_ptr<const Map> Map::load(const std::string& path, const MapOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open map file");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  formats::DmapFile file = formats::parse_dmap(bytes, path);
  return std::shared_ptr<const Map>(new Map(std::move(file), path, options,
                                             printf_string("dmap:crc32=%08x:size=%zu",
                                                           formats::crc32(bytes.data(), bytes.size()), bytes.size())));
}

Map::Map(formats::DmapFile file, const std::string& name, const MapOptions& options)
    : Map(std::move(file), name, options, std::string()) {
  fingerprint_ = printf_string("dmap:crc32=%08x:memory", [&] {
    const std::string bytes = formats::serialize_dmap(file_);
    return formats::crc32(bytes.data(), bytes.size());
  }());
}

Map::Map(formats::DmapFile file, const std::string& name, const MapOptions& options, std::string fingerprint)
    : file_(std::move(file)), fingerprint_(std::move(fingerprint)) {
  check_tables(file_, name);
  chain_ = MapChain(file_.steps);
  free_ = FreeSpace(file_.region, file_.obstacles);
  collapse_index_ = point_index(file_.collapse_points);
  hull_box_ = bounding_box(file_.hull);
  collapse_tol_ = 1e-9 * std::max(1.0, hull_box_.extent().norm());
  const double tol = options.requalify_tol * std::max(1e-300, hull_box_.extent().norm());
  build_phi_lookup(tol);
  build_phi_inv_lookup(tol);
}

void Map::build_phi_lookup(double tol) {
  const formats::PhiTable& f = file_.phi;
  f_origin_ = f.grid.origin;
  f_inv_dx_ = 1.0 / f.grid.spacing.x();
  f_inv_dy_ = 1.0 / f.grid.spacing.y();
  f_nx_ = f.grid.size.x();
  f_ny_ = f.grid.size.y();
  const std::size_t fn = f.grid.nodes();
  f_uv_.resize(2 * fn);
  for (std::size_t k = 0; k < fn; ++k) {
    f_uv_[2 * k] = f.u[k];
    f_uv_[2 * k + 1] = f.v[k];
  }
  f_fast_ = fast_cells(f.grid, f.flags, f.u, f.v, tol, [&](const Point2& x) { return chain_.phi(x); },
                       [&](int i, int j) { return phi_cell_clear(i, j); });
  // Cells still exact but wholly free get a refined 5×5 patch of exact values if bilinear
  // interpolation on it meets the tolerance (kinks of φ cross them): still a table lookup.
  build_phi_patches(tol);
}

// A flagged cell is re-qualified only if it lies wholly in the domain: the disc around its centre
// through its corners must be clear of every boundary edge (then no obstacle spike hides in it).
bool Map::phi_cell_clear(int i, int j) const {
  const formats::GridSpec& grid = file_.phi.grid;
  const Point2 c = grid.node(i, j) + 0.5 * grid.spacing;
  return free_.contains(c) && free_.clearance(c) > 0.5 * grid.spacing.norm();
}

void Map::build_phi_patches(double tol) {
  constexpr int R = kPatch;
  const formats::GridSpec& grid = file_.phi.grid;
  f_patch_.assign(static_cast<std::size_t>(f_nx_ - 1) * (f_ny_ - 1), -1);
  for (int j = 0; tol > 0.0 && j + 1 < f_ny_; ++j)
    for (int i = 0; i + 1 < f_nx_; ++i) {
      const std::size_t c = static_cast<std::size_t>(j) * (f_nx_ - 1) + i;
      if (test_bit(f_fast_, c) || (file_.phi.flags[grid.index(i, j)] & nf::kPinned) || !phi_cell_clear(i, j)) continue;
      const Point2 o = grid.node(i, j);
      const Vector2 h(grid.spacing.x() / R, grid.spacing.y() / R);
      const std::vector<double> patch = exact_patch<R>(chain_, o, h);
      if (!patch_fits<R>(chain_, o, h, patch, tol)) continue;
      f_patch_[c] = static_cast<std::int32_t>(f_patch_uv_.size() / patch.size());
      f_patch_uv_.insert(f_patch_uv_.end(), patch.begin(), patch.end());
    }
}

void Map::build_phi_inv_lookup(double tol) {
  const formats::PhiInvTable& g = file_.phi_inv;
  i_origin_ = g.grid.origin;
  i_inv_dx_ = 1.0 / g.grid.spacing.x();
  i_inv_dy_ = 1.0 / g.grid.spacing.y();
  i_nx_ = g.grid.size.x();
  i_ny_ = g.grid.size.y();
  i_fast_ = fast_cells(g.grid, g.flags, g.x, g.y, tol, [&](const Point2& y) { return chain_.phi_inv(y); },
                       [&](int i, int j) { return inverse_cell_clear(i, j); });
}

// φ⁻¹ lives on conv(Q) minus K: a re-qualified cell must be inside the hull, off the collapse points.
bool Map::inverse_cell_clear(int i, int j) const {
  const formats::GridSpec& grid = file_.phi_inv.grid;
  const Point2 c = grid.node(i, j) + 0.5 * grid.spacing;
  if (!point_in_ring(c, file_.hull) || distance_to_ring(file_.hull, c) <= 0.5 * grid.spacing.norm()) return false;
  bool near = false;
  const double r = grid.spacing.norm();
  collapse_index_.for_each_in({c - Vector2::Constant(r), c + Vector2::Constant(r)}, [&](std::int32_t k) {
    near = near || (file_.collapse_points[static_cast<std::size_t>(k)] - c).norm() <= r;
  });
  return !near;
}

bool Map::in_hull(const Point2& q) const {
  return hull_box_.contains(q) && point_in_ring(q, file_.hull);
}

bool Map::near_collapse(const Point2& q) const {
  bool near = false;
  const Vector2 r = Vector2::Constant(collapse_tol_);
  collapse_index_.for_each_in({q - r, q + r}, [&](std::int32_t k) {
    near = near || (q - file_.collapse_points[static_cast<std::size_t>(k)]).norm() <= collapse_tol_;
  });
  return near;
}

std::optional<Point2> Map::phi_exact(const Point2& p) const {
  if (!free_.contains(p)) return std::nullopt;
  return chain_.phi(p);
}

std::optional<Matrix2> Map::jacobian_exact(const Point2& p) const {
  if (!free_.contains(p)) return std::nullopt;
  Matrix2 j;
  chain_.phi(p, &j);
  return j;
}

std::optional<Point2> Map::phi_inv_exact(const Point2& q) const {
  if (!in_hull(q) || near_collapse(q)) return std::nullopt;
  return chain_.phi_inv(q);
}

std::optional<double> Map::det_jacobian_inv_exact(const Point2& q) const {
  if (!in_hull(q) || near_collapse(q)) return std::nullopt;
  Matrix2 jac;
  chain_.phi_inv(q, &jac);
  const double d = std::abs(jac.determinant());
  if (!std::isfinite(d)) return std::nullopt;
  return d;
}

std::optional<Point2> Map::phi_slow(const Point2& p) const {
  int i, j;
  double a, b;
  if (!locate(p, f_origin_, f_inv_dx_, f_inv_dy_, f_nx_, f_ny_, i, j, a, b)) return std::nullopt;
  const std::size_t c = static_cast<std::size_t>(j) * (f_nx_ - 1) + i;
  if (!test_bit(f_fast_, c)) {
    const std::int32_t patch = f_patch_[c];
    if (patch < 0) return phi_exact(p);
    constexpr int R = kPatch;
    const double fa = a * R, fb = b * R;
    const int sa = std::min(static_cast<int>(fa), R - 1), sb = std::min(static_cast<int>(fb), R - 1);
    const double ra = fa - sa, rb = fb - sb;
    const double* p00 = f_patch_uv_.data() + static_cast<std::size_t>(patch) * 2 * (R + 1) * (R + 1) +
                        2 * (sb * (R + 1) + sa);
    const double* p01 = p00 + 2 * (R + 1);
    return Point2(bilinear(p00[0], p00[2], p01[0], p01[2], ra, rb), bilinear(p00[1], p00[3], p01[1], p01[3], ra, rb));
  }
  const std::size_t k00 = static_cast<std::size_t>(j) * f_nx_ + i, k10 = k00 + 1, k01 = k00 + f_nx_,
                    k11 = k01 + 1;
  const formats::PhiTable& t = file_.phi;
  return Point2(bilerp(t.u, k00, k10, k01, k11, a, b), bilerp(t.v, k00, k10, k01, k11, a, b));
}

std::optional<Matrix2> Map::jacobian(const Point2& p) const {
  int i, j;
  double a, b;
  if (!locate(p, f_origin_, f_inv_dx_, f_inv_dy_, f_nx_, f_ny_, i, j, a, b)) return std::nullopt;
  if (!test_bit(f_fast_, static_cast<std::size_t>(j) * (f_nx_ - 1) + i)) return jacobian_exact(p);
  const std::size_t k00 = static_cast<std::size_t>(j) * f_nx_ + i, k10 = k00 + 1, k01 = k00 + f_nx_,
                    k11 = k01 + 1;
  const float* J = file_.phi.jacobian.data();
  const double w00 = (1 - a) * (1 - b), w10 = a * (1 - b), w01 = (1 - a) * b, w11 = a * b;
  Matrix2 m;
  for (int e = 0; e < 4; ++e)
    m(e / 2, e % 2) = w00 * J[4 * k00 + e] + w10 * J[4 * k10 + e] + w01 * J[4 * k01 + e] + w11 * J[4 * k11 + e];
  return m;
}

std::optional<Point2> Map::phi_inv(const Point2& q) const {
  int i, j;
  double a, b;
  if (!locate(q, i_origin_, i_inv_dx_, i_inv_dy_, i_nx_, i_ny_, i, j, a, b)) return std::nullopt;
  if (!test_bit(i_fast_, static_cast<std::size_t>(j) * (i_nx_ - 1) + i)) return phi_inv_exact(q);
  const std::size_t k00 = static_cast<std::size_t>(j) * i_nx_ + i, k10 = k00 + 1, k01 = k00 + i_nx_,
                    k11 = k01 + 1;
  const formats::PhiInvTable& t = file_.phi_inv;
  return Point2(bilerp(t.x, k00, k10, k01, k11, a, b), bilerp(t.y, k00, k10, k01, k11, a, b));
}

std::optional<double> Map::det_jacobian_inv(const Point2& q) const {
  int i, j;
  double a, b;
  if (!locate(q, i_origin_, i_inv_dx_, i_inv_dy_, i_nx_, i_ny_, i, j, a, b)) return std::nullopt;
  if (!test_bit(i_fast_, static_cast<std::size_t>(j) * (i_nx_ - 1) + i)) return det_jacobian_inv_exact(q);
  const std::size_t k00 = static_cast<std::size_t>(j) * i_nx_ + i, k10 = k00 + 1, k01 = k00 + i_nx_,
                    k11 = k01 + 1;
  return bilerp(file_.phi_inv.det, k00, k10, k01, k11, a, b);
}

void Map::phi(Span<const Point2> in, Span<Point2> out) const {
  DIFFEOMAP_ASSERT(in.size() == out.size(), "batch phi: output size must match input");
  for (std::size_t k = 0; k < in.size(); ++k) {
    const auto r = phi(in[k]);
    out[k] = r ? *r : Point2(kNaN, kNaN);
  }
}

void Map::phi_inv(Span<const Point2> in, Span<Point2> out) const {
  DIFFEOMAP_ASSERT(in.size() == out.size(), "batch phi_inv: output size must match input");
  for (std::size_t k = 0; k < in.size(); ++k) {
    const auto r = phi_inv(in[k]);
    out[k] = r ? *r : Point2(kNaN, kNaN);
  }
}

void Map::jacobian(Span<const Point2> in, Span<Matrix2> out) const {
  DIFFEOMAP_ASSERT(in.size() == out.size(), "batch jacobian: output size must match input");
  for (std::size_t k = 0; k < in.size(); ++k) {
    const auto r = jacobian(in[k]);
    out[k] = r ? *r : Matrix2::Constant(kNaN);
  }
}

namespace {
double slow_share(const std::vector<std::uint64_t>& bits, int nx, int ny) {
  const std::size_t n = static_cast<std::size_t>(nx - 1) * (ny - 1);
  if (n == 0) return 0.0;
  std::size_t slow = 0;
  for (std::size_t k = 0; k < n; ++k) slow += test_bit(bits, k) ? 0 : 1;
  return static_cast<double>(slow) / n;
}
}  // namespace

double Map::exact_inverse_cell_fraction() const { return slow_share(i_fast_, i_nx_, i_ny_); }

double Map::exact_cell_fraction() const {
  const double slow = slow_share(f_fast_, f_nx_, f_ny_);
  if (f_patch_.empty()) return slow;
  std::size_t patched = 0;
  for (std::int32_t p : f_patch_) patched += p >= 0 ? 1 : 0;
  return slow - static_cast<double>(patched) / f_patch_.size();
}

ResamplingTable Map::resampling_table(const CellGrid& cells, const std::vector<std::uint8_t>& blocked,
                                      int side) const {
  const formats::ResampleTable& r = file_.resample;
  if (r.grid.size.x() != side || r.grid.size.y() != side || r.grid.nodes() == 0)
    return Transform::resampling_table(cells, blocked, side);
  ResamplingTable t;
  t.nodes.origin = r.grid.origin - 0.5 * r.grid.spacing;
  t.nodes.dx = r.grid.spacing.x();
  t.nodes.dy = r.grid.spacing.y();
  t.nodes.nx = side;
  t.nodes.ny = side;
  const std::size_t n = r.grid.nodes();
  t.source.assign(n, -1);
  t.weight.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    if (!(r.weight[k] > 0.0) || !std::isfinite(r.weight[k])) continue;
    const auto c = cells.cell_of(Point2(r.x[k], r.y[k]));
    if (!c || (!blocked.empty() && blocked[*c])) continue;
    t.source[k] = *c;
    t.weight[k] = r.weight[k];
  }
  return t;
}

}  // namespace diffeomap::runtime
