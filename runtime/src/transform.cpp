#include "diffeomap/runtime/transform.hpp"

#include <cmath>

#include "diffeomap/geometry.hpp"
#include "diffeomap/text.hpp"

namespace diffeomap::runtime {

double ResamplingTable::total_weight() const {
  double s = 0.0;
  for (double w : weight) s += w;
  return s;
}

ResamplingTable Transform::resampling_table(const CellGrid& cells,
                                            const std::vector<std::uint8_t>& blocked,
                                            int side) const {
  DIFFEOMAP_ASSERT(side >= 1, "density grid needs at least one cell per side");
  DIFFEOMAP_ASSERT(blocked.empty() || blocked.size() == static_cast<std::size_t>(cells.cells()),
                   "blocked mask must match the probability grid");
  ResamplingTable t;
  t.nodes = CellGrid::over(image_box(), side, side);
  const std::size_t n = static_cast<std::size_t>(t.nodes.cells());
  t.source.assign(n, -1);
  t.weight.assign(n, 0.0);
  const double area = t.nodes.cell_area();
  for (std::size_t k = 0; k < n; ++k) {
    const Point2 w = t.nodes.center(static_cast<int>(k));
    const auto x = phi_inv(w);
    if (!x) continue;
    const auto c = cells.cell_of(*x);
    if (!c) continue;
    if (!blocked.empty() && blocked[*c]) continue;
    const auto det = det_jacobian_inv(w);
    if (!det || !(*det > 0.0) || !std::isfinite(*det)) continue;
    t.source[k] = *c;
    t.weight[k] = *det * area;
  }
  return t;
}

IdentityTransform::IdentityTransform(Ring region, std::vector<Ring> obstacles)
    : free_(std::move(region), std::move(obstacles)) {
  const Box2& b = free_.box();
  fingerprint_ = printf_string("identity:%.17g,%.17g,%.17g,%.17g:%zu", b.min.x(), b.min.y(),
                               b.max.x(), b.max.y(), free_.obstacles().size());
}

IdentityTransform IdentityTransform::square(double side) {
  return IdentityTransform(Ring{{0.0, 0.0}, {side, 0.0}, {side, side}, {0.0, side}});
}

std::optional<Point2> IdentityTransform::phi(const Point2& p) const {
  if (!free_.contains(p)) return std::nullopt;
  return p;
}
std::optional<Point2> IdentityTransform::phi_inv(const Point2& q) const {
  if (!point_in_ring(q, free_.region())) return std::nullopt;
  return q;
}
std::optional<Matrix2> IdentityTransform::jacobian(const Point2& p) const {
  if (!free_.contains(p)) return std::nullopt;
  return Matrix2::Identity();
}
std::optional<double> IdentityTransform::det_jacobian_inv(const Point2& q) const {
  if (!point_in_ring(q, free_.region())) return std::nullopt;
  return 1.0;
}

}  // namespace diffeomap::runtime
