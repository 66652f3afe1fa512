#pragma once
/// @file box_grid.hpp
/// runtime::BoxGrid: a uniform grid of buckets over a set of axis-aligned boxes, for the queries
/// whose cost must not grow with the number of obstacles (issue 13): the elementary maps whose
/// cell can contain a point, the obstacle edges near a point or a segment, the obstacles that can
/// contain a point. The grid only narrows the candidates; every caller still applies its own
/// exact test to each, so answers are those of a scan of every item.

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

/// Buckets of a uniform grid over the union of the items' boxes; each lists, in increasing order,
/// the items whose box meets it (closed boxes, so an item is listed in every bucket its box
/// touches). Immutable after construction, so concurrent queries are safe. Lengths in any unit
/// (the boxes').
class BoxGrid {
 public:
  /// Candidate items of one bucket, in increasing order.
  struct Items {
    const std::int32_t* first = nullptr;  ///< first item id
    const std::int32_t* last = nullptr;   ///< one past the last item id
    const std::int32_t* begin() const { return first; }
    const std::int32_t* end() const { return last; }
    bool empty() const { return first == last; }
  };

  /// An empty grid (every query finds nothing).
  BoxGrid() = default;
  /// @param boxes the items' boxes, item i = boxes[i]; inverted boxes (min > max) are left out
  /// @param buckets_per_item about how many buckets to make per item (the grid has
  ///        ⌈√(buckets_per_item · n)⌉ buckets on its longer side, at most kMaxBucketsPerSide)
  explicit BoxGrid(const std::vector<Box2>& boxes, double buckets_per_item = 4.0);

  /// Largest number of buckets on a side.
  static constexpr int kMaxBucketsPerSide = 1024;

  /// The items whose box can contain p: a superset of them, in increasing order; empty when p
  /// lies outside every box (or is not finite).
  Items at(const Point2& p) const;

  /// The smallest value of distance(i) over the items, found by visiting buckets in growing
  /// rings around `query` and stopping once no unvisited bucket can hold a closer item.
  /// @param query the box the distances are measured from (a point: min = max)
  /// @param distance fn(item id) → distance from `query` to the item (≥ the distance between
  ///        `query` and the item's box); called at least once for every item that can be nearest,
  ///        possibly more than once for an item
  /// @param stop_below stop early once a distance below this is found (its value is returned)
  /// @return +∞ when there is no item
  template <class Distance>
  double nearest(const Box2& query, Distance&& distance,
                 double stop_below = -1.0) const;

  /// Calls fn(item id) for the items of every bucket that meets `box` (ids may repeat across
  /// buckets; fn must tolerate that).
  template <class Fn>
  void for_each_in(const Box2& box, Fn&& fn) const;

  /// The shorter side of a bucket (0 for an empty grid).
  double bucket_size() const { return nx_ == 0 ? 0.0 : std::min(size_.x(), size_.y()); }

  /// Number of items the grid was built over.
  std::size_t size() const { return items_; }

 private:
  struct Range {
    int i0 = 0, j0 = 0, i1 = -1, j1 = -1;
  };
  /// The buckets that meet b; with `clamp`, the nearest ones when b lies outside the grid
  /// (never empty), otherwise an empty range then.
  Range range(const Box2& b, bool clamp) const;
  Items bucket(int i, int j) const {
    const std::size_t k = static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(i);
    return {ids_.data() + start_[k], ids_.data() + start_[k + 1]};
  }
  /// Distance from `query` to the part of the plane outside the buckets of `r` (+∞ on the sides
  /// where r reaches the edge of the grid, beyond which there is nothing).
  double cover(const Box2& query, const Range& r) const;

  Box2 box_;
  Vector2 size_{1.0, 1.0};  // bucket width and height
  int nx_ = 0, ny_ = 0;
  std::size_t items_ = 0;
  std::vector<std::uint32_t> start_;  // bucket k holds ids_[start_[k], start_[k + 1])
  std::vector<std::int32_t> ids_;
};

/// A BoxGrid over the rings' bounding boxes (item i = rings[i]).
BoxGrid ring_index(const std::vector<Ring>& rings);
/// A BoxGrid over points (item i = points[i]).
BoxGrid point_index(const std::vector<Point2>& points);

template <class Distance>
double BoxGrid::nearest(const Box2& query, Distance&& distance, double stop_below) const {
  double best = std::numeric_limits<double>::infinity();
  if (nx_ == 0) return best;
  Range r = range(query, true);
  const auto visit = [&](int i, int j) {
    for (std::int32_t id : bucket(i, j)) {
      const double d = distance(id);
      if (d < best) best = d;
    }
  };
  for (int j = r.j0; j <= r.j1; ++j)
    for (int i = r.i0; i <= r.i1; ++i) visit(i, j);
  while (!(best < stop_below) && best > cover(query, r)) {
    if (r.i0 == 0 && r.j0 == 0 && r.i1 == nx_ - 1 && r.j1 == ny_ - 1) break;
    const Range old = r;
    r = {std::max(0, r.i0 - 1), std::max(0, r.j0 - 1), std::min(nx_ - 1, r.i1 + 1), std::min(ny_ - 1, r.j1 + 1)};
    for (int j = r.j0; j <= r.j1; ++j)
      for (int i = r.i0; i <= r.i1; ++i)
        if (i < old.i0 || i > old.i1 || j < old.j0 || j > old.j1) visit(i, j);
  }
  return best;
}

template <class Fn>
void BoxGrid::for_each_in(const Box2& box, Fn&& fn) const {
  if (nx_ == 0) return;
  const Range r = range(box, false);
  for (int j = r.j0; j <= r.j1; ++j)
    for (int i = r.i0; i <= r.i1; ++i)
      for (std::int32_t id : bucket(i, j)) fn(id);
}

}  // namespace diffeomap::runtime
