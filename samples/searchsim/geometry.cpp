// Referee geometry of the simulator (see geometry.hpp).
#include "geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "diffeomap/error.hpp"

namespace searchsim {

namespace {

double cross(const Vector2& a, const Vector2& b) { return a.x() * b.y() - a.y() * b.x(); }

/// The bounding box of a ring (at least one vertex); the referee's own (see point_in_ring).
Box2 ring_box(const Ring& r) {
  Box2 b;
  b.min = b.max = r.front();
  for (const Point2& p : r) {
    b.min = b.min.cwiseMin(p);
    b.max = b.max.cwiseMax(p);
  }
  return b;
}

/// Parameters t ∈ [0, 1] along [a, b] where it meets the ring's edges (crossings, touches and the
/// ends of collinear overlaps), plus 0 and 1, sorted.
std::vector<double> split_params(const Point2& a, const Point2& b, const Ring& ring, double eps) {
  std::vector<double> ts{0.0, 1.0};
  const Vector2 r = b - a;
  const double rr = r.squaredNorm();
  if (rr == 0.0) return ts;
  const double len = std::sqrt(rr);
  for (size_t i = 0; i < ring.size(); ++i) {
    const Point2& c = ring[i];
    const Point2& d = ring[(i + 1) % ring.size()];
    const Vector2 s = d - c;
    const double denom = cross(r, s);
    const double slen = s.norm();
    if (std::abs(denom) <= 1e-15 * len * slen) {
      // Parallel: if collinear within eps, add the projections of c and d.
      if (std::abs(cross(r, c - a)) / len <= eps) {
        for (const Point2& q : {c, d}) {
          const double t = (q - a).dot(r) / rr;
          if (t > 0.0 && t < 1.0) ts.push_back(t);
        }
      }
      continue;
    }
    const double t = cross(c - a, s) / denom;
    const double u = cross(c - a, r) / denom;
    const double tt = eps / len, tu = eps / slen;
    if (t >= -tt && t <= 1.0 + tt && u >= -tu && u <= 1.0 + tu) ts.push_back(std::clamp(t, 0.0, 1.0));
  }
  std::sort(ts.begin(), ts.end());
  return ts;
}

}  // namespace

double ring_area(const Ring& ring) {
  double a = 0.0;
  for (size_t i = 0; i < ring.size(); ++i) a += cross(ring[i], ring[(i + 1) % ring.size()]);
  return 0.5 * a;
}

bool point_in_ring(const Point2& p, const Ring& ring) {
  bool inside = false;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Point2& a = ring[i];
    const Point2& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

double distance_to_ring(const Point2& p, const Ring& ring) {
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < ring.size(); ++i)
    d = std::min(d, point_segment_distance(p, ring[i], ring[(i + 1) % ring.size()]));
  return d;
}

FreeSpace::FreeSpace(Ring region, std::vector<Ring> obstacles)
    : region_(std::move(region)), obstacles_(std::move(obstacles)) {
  DIFFEOMAP_ASSERT(region_.size() >= 3, "the region needs at least three vertices");
  if (ring_area(region_) < 0) std::reverse(region_.begin(), region_.end());
  std::vector<Box2> boxes;
  for (Ring& o : obstacles_) {
    DIFFEOMAP_ASSERT(o.size() >= 3, "an obstacle needs at least three vertices");
    if (ring_area(o) < 0) std::reverse(o.begin(), o.end());
    boxes.push_back(ring_box(o));
  }
  obstacle_index_ = diffeomap::runtime::BoxGrid(boxes);
  std::vector<Box2> edges;
  for (std::size_t i = 0; i < region_.size(); ++i)
    edges.push_back(ring_box({region_[i], region_[(i + 1) % region_.size()]}));
  region_edge_index_ = diffeomap::runtime::BoxGrid(edges);
  bbox_ = ring_box(region_);
  diameter_ = bbox_.extent().norm();
  eps_ = 1e-9 * diameter_;
  build_clearance_raster();
}

double FreeSpace::free_area() const {
  double a = ring_area(region_);
  for (const Ring& o : obstacles_) a -= ring_area(o);
  return a;
}

bool FreeSpace::contains(const Point2& p, double clearance) const {
  if (clearance > 0.0 && !(clearance_bound(p) >= clearance)) return false;
  // The region's distance only when it can decide (a point outside the ring, or a clearance).
  const bool in_region = point_in_ring(p, region_);
  if (!in_region || clearance > 0.0) {
    const double dr = distance_to_region_within(p, std::max(eps_, clearance));
    if (!in_region && dr > eps_) return false;
    if (clearance > 0.0 && dr < clearance) return false;
  }
  const Vector2 reach = Vector2::Constant(clearance + eps_);
  bool free = true;
  obstacle_index_.for_each_in({p - reach, p + reach}, [&](std::int32_t k) {
    if (!free) return;
    const Ring& o = obstacles_[static_cast<std::size_t>(k)];
    const double d = distance_to_ring(p, o);
    if ((point_in_ring(p, o) && d > eps_) || (clearance > 0.0 && d < clearance)) free = false;
  });
  return free;
}

double FreeSpace::clearance(const Point2& p) const {
  if (!contains(p)) return 0.0;
  return distance_to_rings(p);
}

double FreeSpace::distance_to_rings(const Point2& p) const {
  const double to_obstacles = obstacle_index_.nearest(
      Box2{p, p}, [&](std::int32_t k) { return distance_to_ring(p, obstacles_[static_cast<std::size_t>(k)]); });
  return std::min(distance_to_region(p), to_obstacles);
}

void FreeSpace::build_clearance_raster() {
  const Vector2 extent = bbox_.extent();
  bound_cell_ = std::max(extent.x(), extent.y()) / kBoundCellsPerSide;
  if (!(bound_cell_ > 0.0)) return;
  bound_nx_ = static_cast<int>(std::ceil(extent.x() / bound_cell_)) + 1;
  bound_ny_ = static_cast<int>(std::ceil(extent.y() / bound_cell_)) + 1;
  // The distance to the nearest ring is 1-Lipschitz, so within a cell it stays below its value
  // at the centre plus the half diagonal (widened by a hair for rounding).
  const double half_diagonal = std::sqrt(0.5) * bound_cell_ * (1.0 + 1e-9) + eps_;
  clearance_bound_.resize(static_cast<std::size_t>(bound_nx_) * static_cast<std::size_t>(bound_ny_));
  for (int j = 0; j < bound_ny_; ++j)
    for (int i = 0; i < bound_nx_; ++i) {
      const Point2 c = bbox_.min + bound_cell_ * Vector2(i + 0.5, j + 0.5);
      clearance_bound_[static_cast<std::size_t>(j) * bound_nx_ + i] = distance_to_rings(c) + half_diagonal;
    }
}

double FreeSpace::clearance_bound(const Point2& p) const {
  const double fx = (p.x() - bbox_.min.x()) / bound_cell_, fy = (p.y() - bbox_.min.y()) / bound_cell_;
  if (clearance_bound_.empty() || !(fx >= 0.0 && fy >= 0.0 && fx < bound_nx_ && fy < bound_ny_))
    return std::numeric_limits<double>::infinity();  // outside the raster: no bound
  return clearance_bound_[static_cast<std::size_t>(fy) * bound_nx_ + static_cast<std::size_t>(fx)];
}

double FreeSpace::distance_to_region_edge(const Point2& p, std::int32_t edge) const {
  const auto i = static_cast<std::size_t>(edge);
  return point_segment_distance(p, region_[i], region_[(i + 1) % region_.size()]);
}

double FreeSpace::distance_to_region_within(const Point2& p, double limit) const {
  const Vector2 reach = Vector2::Constant(limit);
  double d = std::numeric_limits<double>::infinity();
  region_edge_index_.for_each_in({p - reach, p + reach},
                                 [&](std::int32_t k) { d = std::min(d, distance_to_region_edge(p, k)); });
  return d;
}

double FreeSpace::distance_to_region(const Point2& p) const {
  return region_edge_index_.nearest(Box2{p, p}, [&](std::int32_t k) { return distance_to_region_edge(p, k); });
}

template <class Test>
bool FreeSpace::any_obstacle_along(const Point2& a, const Point2& b, double reach, Test&& test) const {
  // Pieces about one bucket long from a to b, so that a segment blocked near a costs a few
  // buckets, not every obstacle of its bounding box; each obstacle is tested once.
  if (obstacle_index_.size() == 0) return false;  // (and an empty grid has no bucket size)
  const Vector2 d = b - a;
  const double step = obstacle_index_.bucket_size();
  const int pieces = std::max(1, static_cast<int>(std::min(1e6, std::ceil(d.norm() / step))));
  const Vector2 pad = Vector2::Constant(reach);
  std::vector<std::int32_t> tested;
  bool hit = false;
  for (int k = 0; k < pieces && !hit; ++k) {
    const Point2 p = a + (static_cast<double>(k) / pieces) * d;
    const Point2 q = k + 1 == pieces ? b : Point2(a + (static_cast<double>(k + 1) / pieces) * d);
    obstacle_index_.for_each_in({p.cwiseMin(q) - pad, p.cwiseMax(q) + pad}, [&](std::int32_t id) {
      if (hit || std::find(tested.begin(), tested.end(), id) != tested.end()) return;
      tested.push_back(id);
      hit = test(obstacles_[static_cast<std::size_t>(id)]);
    });
  }
  return hit;
}

bool FreeSpace::segment_free(const Point2& a, const Point2& b) const {
  const Vector2 r = b - a;
  // Only obstacles whose box comes within eps of the segment can hold a point of it.
  const bool enters = any_obstacle_along(a, b, eps_, [&](const Ring& o) {
    // The segment's ends and the midpoint of every piece between consecutive boundary contacts:
    // a piece between two contacts lies wholly inside or outside; a piece that ends at a or b can
    // be deepest at that end (a midpoint alone would see only half the depth).
    auto inside = [&](const Point2& m) { return point_in_ring(m, o) && distance_to_ring(m, o) > eps_; };
    if (inside(a) || inside(b)) return true;
    const auto ts = split_params(a, b, o, eps_);
    for (size_t i = 0; i + 1 < ts.size(); ++i) {
      if (ts[i + 1] - ts[i] <= 1e-12) continue;
      if (inside(a + 0.5 * (ts[i] + ts[i + 1]) * r)) return true;
    }
    return false;
  });
  if (enters) return false;
  auto outside = [&](const Point2& m) { return !point_in_ring(m, region_) && distance_to_ring(m, region_) > eps_; };
  if (outside(a) || outside(b)) return false;
  const auto ts = split_params(a, b, region_, eps_);
  for (size_t i = 0; i + 1 < ts.size(); ++i) {
    if (ts[i + 1] - ts[i] <= 1e-12) continue;
    if (outside(a + 0.5 * (ts[i] + ts[i + 1]) * r)) return false;
  }
  return true;
}

bool FreeSpace::segment_clear(const Point2& a, const Point2& b, double clearance) const {
  if (!segment_free(a, b)) return false;
  if (clearance <= 0.0) return true;
  return !any_obstacle_along(a, b, clearance + eps_, [&](const Ring& o) {
    for (size_t i = 0; i < o.size(); ++i)
      if (segment_segment_distance(a, b, o[i], o[(i + 1) % o.size()]) < clearance) return true;
    return false;
  });
}

std::optional<Point2> random_free_point(const FreeSpace& free, std::mt19937_64& rng, double clearance) {
  const Box2& b = free.bbox();
  for (int i = 0; i < 100000; ++i) {
    const Point2 p(b.min.x() + uniform01(rng) * b.extent().x(), b.min.y() + uniform01(rng) * b.extent().y());
    if (free.contains(p, clearance)) return p;
  }
  return std::nullopt;
}

// ---- visibility-graph planner ----

PathPlanner::PathPlanner(const FreeSpace& free, double margin) : free_(free), margin_(margin) {
  auto add_offsets = [&](const Ring& ring, double side) {
    const size_t n = ring.size();
    for (size_t i = 0; i < n; ++i) {
      const Point2& prev = ring[(i + n - 1) % n];
      const Point2& v = ring[i];
      const Point2& next = ring[(i + 1) % n];
      const Vector2 e1 = (v - prev).normalized(), e2 = (next - v).normalized();
      // Outward normal of a CCW ring is to the right of the edge direction; side = -1 flips it.
      const Vector2 n1 = side * Vector2(e1.y(), -e1.x()), n2 = side * Vector2(e2.y(), -e2.x());
      Vector2 bis = n1 + n2;
      if (bis.norm() < 1e-9) bis = n1;
      bis.normalize();
      const double c = std::max(0.35, bis.dot(n1));
      const Point2 p = v + (margin_ * 1.05 / c) * bis;
      if (free_.contains(p, 0.5 * margin_)) nodes_.push_back(p);
    }
  };
  for (const Ring& o : free_.obstacles()) add_offsets(o, 1.0);
  add_offsets(free_.region(), -1.0);
  adj_.assign(nodes_.size(), {});
  for (size_t i = 0; i < nodes_.size(); ++i)
    for (size_t j = i + 1; j < nodes_.size(); ++j)
      if (leg_ok(nodes_[i], nodes_[j], 0.5 * margin_)) {
        const double d = (nodes_[i] - nodes_[j]).norm();
        adj_[i].push_back({static_cast<int>(j), d});
        adj_[j].push_back({static_cast<int>(i), d});
      }
  label_components();
}

void PathPlanner::label_components() {
  component_.assign(nodes_.size(), -1);
  int label = 0;
  for (std::size_t seed = 0; seed < nodes_.size(); ++seed) {
    if (component_[seed] >= 0) continue;
    std::vector<int> stack{static_cast<int>(seed)};
    component_[seed] = label;
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      for (const auto& [v, len] : adj_[u])
        if (component_[v] < 0) {
          component_[v] = label;
          stack.push_back(v);
        }
    }
    ++label;
  }
  components_ = label;
}

bool PathPlanner::leg_ok(const Point2& a, const Point2& b, double clear) const {
  return free_.segment_clear(a, b, clear);
}

std::optional<std::vector<Point2>> PathPlanner::path(const Point2& from, const Point2& to) const {
  return Departure(*this, from).path_to(to);
}

Departure::Departure(const PathPlanner& planner, const Point2& from)
    : planner_(planner), from_(from),
      clearance_(std::min(0.5 * planner.margin_, 0.9 * planner.free_.clearance(from))) {}

void Departure::depart() {
  departed_ = true;
  const std::vector<Point2>& nodes = planner_.nodes_;
  reached_.assign(static_cast<std::size_t>(planner_.components_), 0);
  for (int i = 0; i < static_cast<int>(nodes.size()); ++i)
    if (planner_.leg_ok(from_, nodes[i], clearance_)) {
      legs_.push_back({i, (nodes[i] - from_).norm()});
      reached_[static_cast<std::size_t>(planner_.component_[i])] = 1;
    }
}

std::optional<std::vector<Point2>> Departure::path_to(const Point2& to) {
  const FreeSpace& free = planner_.free_;
  if (!free.contains(to)) return std::nullopt;
  const double cg = std::min(0.5 * planner_.margin_, 0.9 * free.clearance(to));
  if (planner_.leg_ok(from_, to, std::min(clearance_, cg))) return std::vector<Point2>{to};
  if (!departed_) depart();
  const std::vector<Point2>& nodes = planner_.nodes_;
  const int n = static_cast<int>(nodes.size());
  const int S = n, G = n + 1;
  std::vector<double> dist(n + 2, std::numeric_limits<double>::infinity());
  std::vector<int> prev(n + 2, -1);
  // Nodes of the components no leg from the start reaches are never reached: not tested.
  std::vector<char> to_goal(n, 0);
  for (int i = 0; i < n; ++i)
    to_goal[i] = reached_[static_cast<std::size_t>(planner_.component_[i])] && planner_.leg_ok(nodes[i], to, cg);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
  dist[S] = 0.0;
  for (const auto& [i, len] : legs_) {
    dist[i] = len;
    prev[i] = S;
    pq.push({dist[i], i});
  }
  while (!pq.empty()) {
    auto [d, u] = pq.top();
    pq.pop();
    if (d > dist[u]) continue;
    if (u == G) break;
    if (to_goal[u]) {
      const double nd = d + (to - nodes[u]).norm();
      if (nd < dist[G]) {
        dist[G] = nd;
        prev[G] = u;
        pq.push({nd, G});
      }
    }
    for (auto [v, w] : planner_.adj_[u])
      if (d + w < dist[v]) {
        dist[v] = d + w;
        prev[v] = u;
        pq.push({dist[v], v});
      }
  }
  if (prev[G] < 0) return std::nullopt;
  std::vector<Point2> out{to};
  for (int u = prev[G]; u != S; u = prev[u]) out.push_back(nodes[u]);
  std::reverse(out.begin(), out.end());
  return out;
}

}  // namespace searchsim
