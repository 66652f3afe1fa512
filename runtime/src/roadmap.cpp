#include "diffeomap/runtime/roadmap.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"

namespace diffeomap::runtime {

namespace {
/// Roadmaps with more nodes than this get the raster (below it the exact tests are cheap).
constexpr int kRasterMinNodes = 64;
/// The raster's cells: at least a quarter of the margin, at most this many on the longer side.
constexpr double kRasterMaxCellsPerSide = 1024;

// Pushes every vertex of `ring` by `margin` into the side of F (left of each edge when
// `free_left`), along the bisector of the two edges' inward normals, far enough to be `margin`
// from both edge lines (capped for very sharp vertices).
void push_vertices(const Ring& ring, bool free_left, double margin, std::vector<Point2>& out) {
  const std::size_t n = ring.size();
  auto inward = [&](const Point2& a, const Point2& b) {
    Vector2 t = b - a;
    const double len = t.norm();
    if (!(len > 0.0)) return Vector2(0.0, 0.0);
    t /= len;
    const Vector2 left(-t.y(), t.x());
    return free_left ? left : Vector2(-left);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& prev = ring[(i + n - 1) % n];
    const Point2& v = ring[i];
    const Point2& next = ring[(i + 1) % n];
    const Vector2 n1 = inward(prev, v), n2 = inward(v, next);
    const Vector2 s = n1 + n2;
    if (s.norm() < 1e-9) continue;  // a spike: no bisector
    const Vector2 dir = s.normalized();
    const double c = std::max(0.25, dir.dot(n1));  // distance to each edge line per unit along dir
    out.push_back(v + (margin / c) * dir);
  }
}
}  // namespace

Roadmap::Roadmap(const FreeSpace& free, double margin, double clearance)
    : free_(&free), half_(0.5 * clearance) {
  DIFFEOMAP_ASSERT(margin > clearance && clearance >= 0.0, "roadmap margin must exceed the clearance");
  std::vector<Point2> cand;
  push_vertices(free.region(), signed_area(free.region()) > 0, margin, cand);
  for (const Ring& o : free.obstacles()) push_vertices(o, signed_area(o) < 0, margin, cand);
  for (const Point2& c : cand)
    if (free.contains(c) && free.clearance(c) >= 0.5 * margin) nodes_.push_back(c);
  const int n = static_cast<int>(nodes_.size());
  if (n > kRasterMinNodes) build_raster(free, margin);
  legs_.assign(static_cast<std::size_t>(n), {});
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (visible(nodes_[i], nodes_[j])) {
        const double d = (nodes_[i] - nodes_[j]).norm();
        legs_[i].push_back({j, d});
        legs_[j].push_back({i, d});
      }
}

void Roadmap::build_raster(const FreeSpace& free, double margin) {
  const Box2 box = free.box();
  const double side = std::max(box.extent().x(), box.extent().y());
  raster_cell_ = std::max(margin / 4, side / kRasterMaxCellsPerSide);
  raster_origin_ = box.min;
  raster_nx_ = static_cast<int>(std::ceil(box.extent().x() / raster_cell_)) + 1;
  raster_ny_ = static_cast<int>(std::ceil(box.extent().y() / raster_cell_)) + 1;
  outside_.assign(static_cast<std::size_t>(raster_nx_) * static_cast<std::size_t>(raster_ny_), 0);
  const double half_diagonal = std::sqrt(0.5) * raster_cell_;
  for (int j = 0; j < raster_ny_; ++j)
    for (int i = 0; i < raster_nx_; ++i) {
      const Point2 c = raster_origin_ + Vector2((i + 0.5) * raster_cell_, (j + 0.5) * raster_cell_);
      if (!free.contains(c) && free.clearance(c) > half_diagonal)
        outside_[static_cast<std::size_t>(j) * raster_nx_ + i] = 1;
    }
}

bool Roadmap::surely_blocked(const Point2& a, const Point2& b) const {
  if (outside_.empty()) return false;
  const Vector2 d = b - a;
  const int samples = static_cast<int>(std::min(1e6, std::ceil(2.0 * d.norm() / raster_cell_))) + 1;
  const auto outside = [&](int k) {
    const Point2 p = a + (static_cast<double>(k) / samples) * d;
    const double fx = (p.x() - raster_origin_.x()) / raster_cell_, fy = (p.y() - raster_origin_.y()) / raster_cell_;
    if (!(fx >= 0.0 && fy >= 0.0)) return false;
    const int i = static_cast<int>(fx), j = static_cast<int>(fy);
    return i < raster_nx_ && j < raster_ny_ && outside_[static_cast<std::size_t>(j) * raster_nx_ + i] != 0;
  };
  // Every kCoarseStride-th sample first: an obstacle a few raster cells wide stops the walk
  // after a stride of its distance rather than a sample, and most legs of a district are hidden.
  // The fine pass then visits the rest, so the answer is that of every sample.
  for (int k = 0; k <= samples; k += kCoarseStride)
    if (outside(k)) return true;
  for (int k = 0; k <= samples; ++k)
    if (k % kCoarseStride != 0 && outside(k)) return true;
  return false;
}

bool Roadmap::visible(const Point2& a, const Point2& b) const {
  if (free_ == nullptr || surely_blocked(a, b)) return false;
  return free_->segment_clearance_at_least(a, b, half_) >= half_;
}

std::vector<Point2> Roadmap::path(const Point2& a, const Point2& b) const {
  if (free_ == nullptr || !free_->contains(a) || !free_->contains(b)) return {};
  if (visible(a, b)) return {a, b};
  // Dijkstra over the nodes, with a as source (index n) and b as sink (index n + 1).
  const int n = static_cast<int>(nodes_.size());
  const int src = n, dst = n + 1;
  std::vector<double> to_b(static_cast<std::size_t>(n), -1.0);
  for (const auto& [i, len] : visible_nodes(b, true)) to_b[i] = len;
  std::vector<double> dist(static_cast<std::size_t>(n + 2), std::numeric_limits<double>::infinity());
  std::vector<int> from(static_cast<std::size_t>(n + 2), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  for (const auto& [i, len] : visible_nodes(a, false)) {
    dist[i] = len;
    from[i] = src;
    open.push({len, i});
  }
  while (!open.empty()) {
    // Not a structured binding: the lambda below captures d and i, which C++17 forbids for
    // bindings (clang rejects it; the fuzz build uses clang).
    const double d = open.top().first;
    const int i = open.top().second;
    open.pop();
    if (d > dist[i]) continue;
    if (i == dst) break;
    auto relax = [&](int j, double len) {
      if (d + len < dist[j]) {
        dist[j] = d + len;
        from[j] = i;
        open.push({dist[j], j});
      }
    };
    for (const auto& [j, len] : legs_[i]) relax(j, len);
    if (to_b[i] >= 0.0) relax(dst, to_b[i]);
  }
  if (from[dst] < 0) return {};
  std::vector<Point2> out{b};
  for (int i = from[dst]; i != src; i = from[i]) out.push_back(nodes_[i]);
  out.push_back(a);
  std::reverse(out.begin(), out.end());
  return out;
}

std::vector<std::pair<int, double>> Roadmap::visible_nodes(const Point2& p, bool arriving) const {
  std::vector<std::pair<int, double>> out;
  if (free_ == nullptr || !free_->contains(p)) return out;
  for (int i = 0; i < static_cast<int>(nodes_.size()); ++i)
    if (arriving ? visible(nodes_[i], p) : visible(p, nodes_[i])) out.emplace_back(i, (p - nodes_[i]).norm());
  return out;
}

std::vector<double> Roadmap::node_distances(const std::vector<std::pair<int, double>>& sources) const {
  std::vector<double> dist(nodes_.size(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  for (const auto& [i, len] : sources)
    if (len < dist[i]) {
      dist[i] = len;
      open.push({len, i});
    }
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (d > dist[i]) continue;
    for (const auto& [j, len] : legs_[i])
      if (d + len < dist[j]) {
        dist[j] = d + len;
        open.push({dist[j], j});
      }
  }
  return dist;
}

std::vector<std::vector<double>> Roadmap::path_lengths(const std::vector<Point2>& from,
                                                       const std::vector<Point2>& to) const {
  const double none = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> lengths(from.size(), std::vector<double>(to.size(), none));
  if (free_ == nullptr) return lengths;
  std::vector<std::vector<std::pair<int, double>>> arrivals(to.size());
  for (std::size_t j = 0; j < to.size(); ++j) arrivals[j] = visible_nodes(to[j], true);
  for (std::size_t i = 0; i < from.size(); ++i) {
    if (!free_->contains(from[i])) continue;
    const std::vector<double> dist = node_distances(visible_nodes(from[i], false));
    for (std::size_t j = 0; j < to.size(); ++j) {
      if (!free_->contains(to[j])) continue;
      if (visible(from[i], to[j])) {
        lengths[i][j] = (to[j] - from[i]).norm();
        continue;
      }
      for (const auto& [node, len] : arrivals[j]) lengths[i][j] = std::min(lengths[i][j], dist[node] + len);
    }
  }
  return lengths;
}

Point2 Roadmap::waypoint(const Point2& a, const Point2& b) const {
  const std::vector<Point2> p = path(a, b);
  if (p.size() < 2) return b;
  for (std::size_t k = p.size() - 1; k >= 2; --k)
    if (visible(a, p[k])) return p[k];
  return p[1];
}

}  // namespace diffeomap::runtime
