#include "diffeomap/runtime/roadmap.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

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

/// How search() reaches what a queued leg ends at.
enum class Via : std::uint8_t { source_leg, roadmap_leg, target_leg };

/// A leg queued by search().
struct Item {
  double estimate;  // length from a + the heuristic, unit
  double length;    // length from a to the node (or target), unit
  int node;         // the node reached (the target's index for a target leg)
  int parent;       // the node it is reached from (-1 for a source leg)
  Via via;
  // Ties broken by length and node, so that the order (and the path among equal ones) does
  // not depend on the heap's implementation.
  bool operator>(const Item& o) const {
    return std::tie(estimate, length, node, parent) > std::tie(o.estimate, o.length, o.node, o.parent);
  }
};

/// search()'s open legs, smallest estimate first, and the A* heuristic towards its targets.
class Frontier {
 public:
  /// Queues the legs from a to every node at their straight length (unit), to be tested when popped.
  Frontier(const Point2& a, const std::vector<Point2>& nodes, const std::vector<Point2>& targets)
      : nodes_(nodes), targets_(targets) {
    const int n = static_cast<int>(nodes_.size());
    heap_.reserve(static_cast<std::size_t>(2 * n));
    for (int i = 0; i < n; ++i) {
      const double len = (a - nodes_[i]).norm();
      heap_.push_back({len + heuristic(i), len, i, -1, Via::source_leg});
    }
    std::make_heap(heap_.begin(), heap_.end(), std::greater<>());
  }

  /// True when no leg is queued.
  bool empty() const { return heap_.empty(); }

  /// Removes and returns the queued leg of smallest estimate.
  Item pop() {
    std::pop_heap(heap_.begin(), heap_.end(), std::greater<>());
    const Item it = heap_.back();
    heap_.pop_back();
    return it;
  }

  /// Queues the legs out of `from`'s node to nodes not settled nor reached shorter, updating `best` (unit).
  void push_roadmap_legs(const Item& from, const std::vector<std::pair<int, double>>& legs,
                         const std::vector<std::uint8_t>& settled, std::vector<double>& best) {
    for (const auto& [j, len] : legs) {
      const double length = from.length + len;
      if (settled[j] || !(length < best[j])) continue;
      best[j] = length;
      push({length + heuristic(j), length, j, from.node, Via::roadmap_leg});
    }
  }

  /// Queues the straight legs out of the node `from` settled into every target not reached yet.
  void push_target_legs(const Item& from, const std::vector<int>& last_node) {
    for (std::size_t t = 0; t < targets_.size(); ++t)
      if (last_node[t] < 0) {
        const double length = from.length + (targets_[t] - nodes_[from.node]).norm();
        push({length, length, static_cast<int>(t), from.node, Via::target_leg});
      }
  }

 private:
  /// The A* heuristic at node i: its straight distance to the target when there is one, else 0 (unit).
  double heuristic(int i) const { return targets_.size() == 1 ? (targets_[0] - nodes_[i]).norm() : 0.0; }

  /// Queues one leg.
  void push(const Item& item) {
    heap_.push_back(item);
    std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
  }

  const std::vector<Point2>& nodes_;
  const std::vector<Point2>& targets_;
  std::vector<Item> heap_;  // a binary heap under Item::operator>
};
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
  const Search s = search(a, {b});
  if (s.last_node[0] < 0) return {};
  std::vector<Point2> out{b};
  for (int i = s.last_node[0]; i >= 0; i = s.parent[i]) out.push_back(nodes_[i]);
  out.push_back(a);
  std::reverse(out.begin(), out.end());
  return out;
}

Roadmap::Search Roadmap::search(const Point2& a, const std::vector<Point2>& targets) const {
  // Dijkstra from a over the nodes, A* (the straight distance to the target as the heuristic:
  // admissible and consistent, every leg being a straight segment) when there is one target.
  // The legs a → node and node → target enter the queue at their straight length and are tested
  // for visibility only when popped, so only the nodes nearer than the farthest target's length
  // (with one target: inside the ellipse |a n| + |n b| < length) are tested, not every node
  // twice. Lengths add up in the order of a plain Dijkstra from a, so they are its lengths.
  const int n = static_cast<int>(nodes_.size());
  Frontier frontier(a, nodes_, targets);
  Search s;
  s.parent.assign(static_cast<std::size_t>(n), -1);
  s.length.assign(targets.size(), std::numeric_limits<double>::infinity());
  s.last_node.assign(targets.size(), -1);
  std::vector<std::uint8_t> settled(static_cast<std::size_t>(n), 0);
  std::vector<double> best(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  std::size_t open_targets = targets.size();
  while (!frontier.empty() && open_targets > 0) {
    const Item it = frontier.pop();
    if (it.via == Via::target_leg) {
      const auto t = static_cast<std::size_t>(it.node);
      if (s.last_node[t] >= 0 || !visible(nodes_[it.parent], targets[t])) continue;
      s.last_node[t] = it.parent;
      s.length[t] = it.length;
      --open_targets;
      continue;
    }
    if (settled[it.node] || (it.via == Via::source_leg && !visible(a, nodes_[it.node]))) continue;
    settled[it.node] = 1;
    s.parent[it.node] = it.parent;
    frontier.push_roadmap_legs(it, legs_[it.node], settled, best);
    frontier.push_target_legs(it, s.last_node);
  }
  return s;
}

std::vector<std::vector<double>> Roadmap::path_lengths(const std::vector<Point2>& from,
                                                       const std::vector<Point2>& to) const {
  const double none = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> lengths(from.size(), std::vector<double>(to.size(), none));
  if (free_ == nullptr) return lengths;
  std::vector<std::uint8_t> to_in_free(to.size());
  for (std::size_t j = 0; j < to.size(); ++j) to_in_free[j] = free_->contains(to[j]);
  for (std::size_t i = 0; i < from.size(); ++i) {
    if (!free_->contains(from[i])) continue;
    // The targets out of sight go to one search from from[i].
    std::vector<Point2> hidden;
    std::vector<std::size_t> column;
    for (std::size_t j = 0; j < to.size(); ++j) {
      if (!to_in_free[j]) continue;
      if (visible(from[i], to[j])) {
        lengths[i][j] = (to[j] - from[i]).norm();
      } else {
        hidden.push_back(to[j]);
        column.push_back(j);
      }
    }
    if (hidden.empty()) continue;
    const Search s = search(from[i], hidden);
    for (std::size_t k = 0; k < hidden.size(); ++k) lengths[i][column[k]] = s.length[k];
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
