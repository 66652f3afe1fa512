#include "diffeomap/runtime/coverage.hpp"

#include "diffeomap/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace diffeomap::runtime {

Ring clip_halfplane(const Ring& poly, const Vector2& n, double c) {
  Ring out;
  const std::size_t m = poly.size();
  if (m == 0) return out;
  out.reserve(m + 1);
  for (std::size_t i = 0; i < m; ++i) {
    const Point2& a = poly[i];
    const Point2& b = poly[(i + 1) % m];
    const double fa = n.dot(a) - c, fb = n.dot(b) - c;
    if (fa <= 0) out.push_back(a);
    if ((fa < 0 && fb > 0) || (fa > 0 && fb < 0)) {
      const double t = fa / (fa - fb);
      out.push_back(a + t * (b - a));
    }
  }
  if (out.size() < 3) out.clear();
  return out;
}

Ring voronoi_cell(const Box2& box, const Point2& self, Span<const Point2> others) {
  Ring poly{box.min, {box.max.x(), box.min.y()}, box.max, {box.min.x(), box.max.y()}};
  const double eps = 1e-12 * std::max(1.0, box.extent().norm());
  for (const Point2& o : others) {
    const Vector2 n = o - self;
    if (n.norm() <= eps) continue;
    poly = clip_halfplane(poly, n, n.dot(0.5 * (self + o)));
    if (poly.empty()) break;
  }
  return poly;
}

Point2 polygon_centroid(const Ring& poly) {
  double a = 0.0, cx = 0.0, cy = 0.0;
  const std::size_t m = poly.size();
  for (std::size_t i = 0; i < m; ++i) {
    const Point2& p = poly[i];
    const Point2& q = poly[(i + 1) % m];
    const double w = cross(p, q);
    a += w;
    cx += (p.x() + q.x()) * w;
    cy += (p.y() + q.y()) * w;
  }
  DIFFEOMAP_ASSERT(a != 0.0, "polygon_centroid needs a polygon with non-zero area");
  return {cx / (3.0 * a), cy / (3.0 * a)};
}

namespace {

// Calls row(j, i0, i1) for every row j of `g` whose centre line crosses the convex polygon `cell`,
// with the nodes i0..i1 of that row whose centres lie inside (x and y half-open); returns the
// number of nodes visited.
template <class Row>
long scan_nodes(const CellGrid& g, const Ring& cell, Row&& row) {
  if (cell.size() < 3) return 0;
  double ymin = cell[0].y(), ymax = cell[0].y();
  for (const Point2& p : cell) {
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  // Rows whose centre y_j = y0 + (j + 0.5)·dy lies in [ymin, ymax).
  const int j0 = std::max(0, static_cast<int>(std::ceil((ymin - g.origin.y()) / g.dy - 0.5)));
  const int j1 = std::min(g.ny - 1, static_cast<int>(std::ceil((ymax - g.origin.y()) / g.dy - 0.5)) - 1);
  const std::size_t m = cell.size();
  long visited = 0;
  for (int j = j0; j <= j1; ++j) {
    const double y = g.origin.y() + (j + 0.5) * g.dy;
    double xl = INFINITY, xr = -INFINITY;
    for (std::size_t e = 0; e < m; ++e) {
      const Point2& a = cell[e];
      const Point2& b = cell[(e + 1) % m];
      if ((a.y() <= y && b.y() >= y) || (b.y() <= y && a.y() >= y)) {
        if (a.y() == b.y()) {
          xl = std::min({xl, a.x(), b.x()});
          xr = std::max({xr, a.x(), b.x()});
        } else {
          const double x = a.x() + (y - a.y()) / (b.y() - a.y()) * (b.x() - a.x());
          xl = std::min(xl, x);
          xr = std::max(xr, x);
        }
      }
    }
    if (!(xr > xl)) continue;
    const int i0 = std::max(0, static_cast<int>(std::ceil((xl - g.origin.x()) / g.dx - 0.5)));
    const int i1 = std::min(g.nx - 1, static_cast<int>(std::ceil((xr - g.origin.x()) / g.dx - 0.5)) - 1);
    if (i1 < i0) continue;
    row(j, i0, i1);
    visited += i1 - i0 + 1;
  }
  return visited;
}

}  // namespace

CellMoments gather_moments(const ResamplingTable& table, const Ring& cell, const float* density) {
  CellMoments r;
  const CellGrid& g = table.nodes;
  const std::int32_t* src = table.source.data();
  const double* wgt = table.weight.data();
  double mass = 0.0, sx = 0.0, sy = 0.0;
  float best = 0.0f;
  std::size_t best_node = 0;
  r.nodes = scan_nodes(g, cell, [&](int j, int i0, int i1) {
    const std::size_t base = static_cast<std::size_t>(j) * g.nx;
    double rm = 0.0, rx = 0.0;
    for (int i = i0; i <= i1; ++i) {
      const std::int32_t s = src[base + i];
      if (s < 0) continue;
      const float d = density[s];
      const double w = static_cast<double>(d) * wgt[base + i];
      if (d > best && wgt[base + i] > 0.0) {
        best = d;
        best_node = base + static_cast<std::size_t>(i);
      }
      rm += w;
      rx += w * i;
    }
    mass += rm;
    sx += rx;
    sy += rm * j;
  });
  r.mass = mass;
  r.peak_density = best;
  if (best > 0.0f) {
    r.peak = g.center(static_cast<int>(best_node));
    r.peak_node = static_cast<long>(best_node);
    r.peak_cell = src[best_node];
  }
  if (mass > 0.0)
    r.centroid = Point2(g.origin.x() + (sx / mass + 0.5) * g.dx, g.origin.y() + (sy / mass + 0.5) * g.dy);
  return r;
}

PushforwardTable pushforward_table(const Transform& map, const CellGrid& cells,
                                   const std::vector<std::uint8_t>& blocked, int side) {
  DIFFEOMAP_ASSERT(side >= 1, "density grid needs at least one cell per side");
  DIFFEOMAP_ASSERT(blocked.empty() || blocked.size() == static_cast<std::size_t>(cells.cells()),
                   "blocked mask must match the probability grid");
  PushforwardTable t;
  t.nodes = CellGrid::over(map.image_box(), side, side);
  t.cell_area = cells.cell_area();
  const int n = cells.cells();
  std::vector<std::int32_t> node_of;
  std::vector<Point2> image;
  std::vector<std::int32_t> cell;
  for (int c = 0; c < n; ++c) {
    if (!blocked.empty() && blocked[c]) continue;
    const auto q = map.phi(cells.center(c));
    if (!q) continue;
    const auto k = t.nodes.cell_of(*q);
    if (!k) continue;
    cell.push_back(c);
    image.push_back(*q);
    node_of.push_back(*k);
  }
  // Counting sort by node: entries of a node stay in increasing cell order.
  t.first.assign(static_cast<std::size_t>(t.nodes.cells()) + 1, 0);
  for (std::int32_t k : node_of) ++t.first[static_cast<std::size_t>(k) + 1];
  for (std::size_t k = 1; k < t.first.size(); ++k) t.first[k] += t.first[k - 1];
  t.cell.resize(cell.size());
  t.image.resize(cell.size());
  std::vector<std::int32_t> next(t.first.begin(), t.first.end() - 1);
  for (std::size_t e = 0; e < cell.size(); ++e) {
    const std::int32_t at = next[static_cast<std::size_t>(node_of[e])]++;
    t.cell[at] = cell[e];
    t.image[at] = image[e];
  }
  return t;
}

CellMoments gather_moments(const PushforwardTable& table, const Ring& cell, const float* density) {
  CellMoments r;
  const CellGrid& g = table.nodes;
  const std::int32_t* first = table.first.data();
  const std::int32_t* cells = table.cell.data();
  const Point2* image = table.image.data();
  double mass = 0.0, sx = 0.0, sy = 0.0;
  float best = 0.0f;
  std::int32_t best_entry = -1;
  r.nodes = scan_nodes(g, cell, [&](int j, int i0, int i1) {
    const std::size_t base = static_cast<std::size_t>(j) * g.nx;
    for (std::int32_t e = first[base + i0], end = first[base + i1 + 1]; e < end; ++e) {
      const float d = density[cells[e]];
      if (!(d > 0.0f)) continue;
      if (d > best) {
        best = d;
        best_entry = e;
      }
      mass += d;
      sx += d * image[e].x();
      sy += d * image[e].y();
    }
  });
  r.mass = mass * table.cell_area;
  r.peak_density = best;
  if (best_entry >= 0) {
    r.peak = image[best_entry];
    r.peak_node = best_entry;
    r.peak_cell = cells[best_entry];
  }
  if (mass > 0.0) r.centroid = Point2(sx / mass, sy / mass);
  return r;
}

}  // namespace diffeomap::runtime
