#include "diffeomap/runtime/box_grid.hpp"

#include <cmath>
#include <limits>

#include "diffeomap/geometry.hpp"

namespace diffeomap::runtime {

namespace {
bool valid(const Box2& b) {
  return b.min.x() <= b.max.x() && b.min.y() <= b.max.y() && b.min.allFinite() && b.max.allFinite();
}
}  // namespace

BoxGrid::BoxGrid(const std::vector<Box2>& boxes, double buckets_per_item) : items_(boxes.size()) {
  bool any = false;
  for (const Box2& b : boxes) {
    if (!valid(b)) continue;
    if (!any) {
      box_ = b;
      any = true;
    }
    box_.min = box_.min.cwiseMin(b.min);
    box_.max = box_.max.cwiseMax(b.max);
  }
  if (!any) return;
  // Buckets of about square shape, ~buckets_per_item per item.
  const Vector2 extent = box_.extent().cwiseMax(Vector2::Constant(1e-300));
  const double cells = std::max(1.0, buckets_per_item * static_cast<double>(boxes.size()));
  const double side = std::sqrt(extent.x() * extent.y() / cells);
  const auto count = [&](double length) {
    double n = side > 0.0 ? std::ceil(length / side) : 1.0;
    if (!(n >= 1.0)) n = 1.0;  // NaN from an overflowing extent (inf / inf)
    return static_cast<int>(std::min(n, static_cast<double>(kMaxBucketsPerSide)));
  };
  nx_ = count(extent.x());
  ny_ = count(extent.y());
  size_ = Vector2(extent.x() / nx_, extent.y() / ny_);
  // Counting sort: sizes, prefix sums, then the ids in increasing order per bucket.
  const std::size_t buckets = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  start_.assign(buckets + 1, 0);
  std::vector<Range> ranges(boxes.size());
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    if (!valid(boxes[k])) continue;
    ranges[k] = range(boxes[k], false);
    const Range& r = ranges[k];
    for (int j = r.j0; j <= r.j1; ++j)
      for (int i = r.i0; i <= r.i1; ++i) ++start_[static_cast<std::size_t>(j) * nx_ + i + 1];
  }
  for (std::size_t k = 0; k < buckets; ++k) start_[k + 1] += start_[k];
  ids_.resize(start_[buckets]);
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    const Range& r = ranges[k];
    for (int j = r.j0; j <= r.j1; ++j)
      for (int i = r.i0; i <= r.i1; ++i) ids_[fill[static_cast<std::size_t>(j) * nx_ + i]++] = static_cast<std::int32_t>(k);
  }
}

BoxGrid::Range BoxGrid::range(const Box2& b, bool clamp) const {
  if (!clamp && (b.max.x() < box_.min.x() || b.min.x() > box_.max.x() || b.max.y() < box_.min.y() ||
                 b.min.y() > box_.max.y() || !(b.min.x() <= b.max.x()) || !(b.min.y() <= b.max.y())))
    return {};
  const auto index = [](double v, double origin, double width, int n) {
    const double t = std::floor((v - origin) / width);
    return static_cast<int>(std::clamp(std::isnan(t) ? 0.0 : t, 0.0, static_cast<double>(n - 1)));
  };
  return {index(b.min.x(), box_.min.x(), size_.x(), nx_), index(b.min.y(), box_.min.y(), size_.y(), ny_),
          index(b.max.x(), box_.min.x(), size_.x(), nx_), index(b.max.y(), box_.min.y(), size_.y(), ny_)};
}

BoxGrid::Items BoxGrid::at(const Point2& p) const {
  if (nx_ == 0 || !p.allFinite() || !box_.contains(p)) return {};
  // p lies in the grid's box, so the quotients are ≥ 0 (truncation is floor) and at most n;
  // range() handles the extents that overflow (boxes near ±DBL_MAX).
  const double fx = (p.x() - box_.min.x()) / size_.x(), fy = (p.y() - box_.min.y()) / size_.y();
  if (!(fx <= nx_ && fy <= ny_)) {
    const Range r = range(Box2{p, p}, false);
    return bucket(r.i0, r.j0);
  }
  return bucket(std::min(nx_ - 1, static_cast<int>(fx)), std::min(ny_ - 1, static_cast<int>(fy)));
}

double BoxGrid::cover(const Box2& query, const Range& r) const {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const double left = r.i0 == 0 ? inf : query.min.x() - (box_.min.x() + r.i0 * size_.x());
  const double right = r.i1 == nx_ - 1 ? inf : box_.min.x() + (r.i1 + 1) * size_.x() - query.max.x();
  const double bottom = r.j0 == 0 ? inf : query.min.y() - (box_.min.y() + r.j0 * size_.y());
  const double top = r.j1 == ny_ - 1 ? inf : box_.min.y() + (r.j1 + 1) * size_.y() - query.max.y();
  // Less a hair, for the rounding of the bucket boundaries (floor((v − origin) / width)).
  return std::min({left, right, bottom, top}) - 1e-9 * std::max(size_.x(), size_.y());
}

BoxGrid ring_index(const std::vector<Ring>& rings) {
  std::vector<Box2> boxes;
  boxes.reserve(rings.size());
  for (const Ring& r : rings) boxes.push_back(bounding_box(r));
  return BoxGrid(boxes);
}

BoxGrid point_index(const std::vector<Point2>& points) {
  std::vector<Box2> boxes;
  boxes.reserve(points.size());
  for (const Point2& p : points) boxes.push_back({p, p});
  return BoxGrid(boxes);
}

}  // namespace diffeomap::runtime
