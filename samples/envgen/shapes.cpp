// Building blocks of the random environments (see shapes.hpp).
#include "envgen/shapes.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "diffeomap/formats/environment.hpp"

namespace envgen {

namespace {

using diffeomap::cross;
using diffeomap::kPi;
using diffeomap::point_in_ring;
using diffeomap::signed_area;
using nlohmann::json;

/// Metres of a km coordinate that lies on the 1 m grid (exact).
long long metres(double km) { return std::llround(km * 1000.0); }

}  // namespace

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

int uniform_int(Rng& rng, int lo, int hi) { return lo + static_cast<int>(uniform01(rng) * (hi - lo + 1)); }

double point_segment_distance(const Point2& p, const Point2& a, const Point2& b) {
  const Vector2 ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 == 0.0) return (p - a).norm();
  const double t = std::clamp((p - a).dot(ab) / l2, 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

double segment_segment_distance(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  const Vector2 r = b - a, s = d - c;
  const double denom = cross(r, s);
  if (denom != 0.0) {
    const double t = cross(c - a, s) / denom;
    const double u = cross(c - a, r) / denom;
    if (t >= 0.0 && t <= 1.0 && u >= 0.0 && u <= 1.0) return 0.0;
  }
  return std::min({point_segment_distance(a, c, d), point_segment_distance(b, c, d),
                   point_segment_distance(c, a, b), point_segment_distance(d, a, b)});
}



bool boxes_overlap(const diffeomap::Box2& a, const diffeomap::Box2& b, double pad) {
  return a.min.x() <= b.max.x() + pad && b.min.x() <= a.max.x() + pad &&
         a.min.y() <= b.max.y() + pad && b.min.y() <= a.max.y() + pad;
}

double round_mm(double v) { return std::round(v * 1000.0) / 1000.0; }

Ring rounded_ccw(Ring r) {
  for (Point2& p : r) p = Point2(round_mm(p.x()), round_mm(p.y()));
  if (signed_area(r) < 0) std::reverse(r.begin(), r.end());
  return r;
}

bool simple(const Ring& r) {
  const size_t n = r.size();
  if (n < 3 || std::abs(signed_area(r)) < 1e-6) return false;
  for (size_t i = 0; i < n; ++i) {
    const Point2 &a = r[i], &b = r[(i + 1) % n];
    if ((b - a).norm() < 1e-3) return false;
    for (size_t j = i + 1; j < n; ++j) {
      const Point2 &c = r[j], &d = r[(j + 1) % n];
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      if (adjacent) {
        // Folding back: the shared vertex's neighbours on the same line, on the same side.
        const Point2& shared = j == i + 1 ? b : a;
        const Point2& p = j == i + 1 ? a : b;
        const Point2& q = j == i + 1 ? d : c;
        const Vector2 u = p - shared, v = q - shared;
        if (std::abs(cross(u, v)) < 1e-9 * u.norm() * v.norm() && u.dot(v) > 0) return false;
        continue;
      }
      if (segment_segment_distance(a, b, c, d) < 1e-3) return false;
    }
  }
  return true;
}

Ring without_collinear(const Ring& r) {
  Ring out = r;
  for (bool dropped = true; dropped && out.size() > 3;) {
    dropped = false;
    for (size_t i = 0; i < out.size() && out.size() > 3; ++i) {
      const Point2& p = out[(i + out.size() - 1) % out.size()];
      const Point2& q = out[i];
      const Point2& s = out[(i + 1) % out.size()];
      const long long ux = metres(q.x()) - metres(p.x()), uy = metres(q.y()) - metres(p.y());
      const long long vx = metres(s.x()) - metres(q.x()), vy = metres(s.y()) - metres(q.y());
      if (ux * vy - uy * vx != 0) continue;
      out.erase(out.begin() + static_cast<std::ptrdiff_t>(i));
      dropped = true;
    }
  }
  return out;
}

Ring star_unit(Rng& rng, int n, double rmin) {
  Ring r;
  const double step = 2.0 * kPi / n, phase = uniform(rng, 0.0, step);
  for (int k = 0; k < n; ++k) {
    const double a = phase + step * (k + uniform(rng, -0.35, 0.35));
    const double rho = 0.5 * uniform(rng, rmin, 1.0);
    r.emplace_back(0.5 + rho * std::cos(a), 0.5 + rho * std::sin(a));
  }
  return r;
}

Ring convex_unit(Rng& rng, int n) {
  Ring r;
  const double step = 2.0 * kPi / n, phase = uniform(rng, 0.0, step);
  for (int k = 0; k < n; ++k) {
    const double a = phase + step * (k + uniform(rng, -0.3, 0.3));
    r.emplace_back(0.5 + 0.5 * std::cos(a), 0.5 + 0.5 * std::sin(a));
  }
  return r;
}

Ring orthogonal_unit(Rng& rng) {
  const int shape = uniform_int(rng, 0, 3);
  std::vector<double> heights;
  switch (shape) {
    case 0: heights = {1.0, uniform(rng, 0.25, 0.45)}; break;                               // L
    case 1: heights = {1.0, uniform(rng, 0.25, 0.45), uniform(rng, 0.7, 0.95)}; break;       // U
    case 2: heights = {uniform(rng, 0.25, 0.4), 1.0, uniform(rng, 0.45, 0.6)}; break;        // ⊥ / T
    default: {                                                                               // comb
      const int teeth = uniform_int(rng, 3, 5);
      for (int k = 0; k < 2 * teeth - 1; ++k)
        heights.push_back(k % 2 == 0 ? uniform(rng, 0.75, 1.0) : uniform(rng, 0.2, 0.35));
    }
  }
  const int cols = static_cast<int>(heights.size());
  std::vector<double> xs{0.0};
  for (int k = 1; k < cols; ++k) xs.push_back((k + uniform(rng, -0.2, 0.2)) / cols);
  xs.push_back(1.0);
  Ring r{{0.0, 0.0}, {1.0, 0.0}};
  for (int k = cols - 1; k >= 0; --k) {
    r.emplace_back(xs[k + 1], heights[k]);
    r.emplace_back(xs[k], heights[k]);
  }
  // Drop the repeated corner where a column edge meets the base line (x = 1 and x = 0 edges).
  Ring out;
  for (const Point2& p : r)
    if (out.empty() || (p - out.back()).norm() > 1e-12) out.push_back(p);
  if ((out.front() - out.back()).norm() < 1e-12) out.pop_back();
  const int quarter = uniform_int(rng, 0, 3);
  for (Point2& p : out) {
    for (int q = 0; q < quarter; ++q) p = Point2(1.0 - p.y(), p.x());
  }
  return out;
}

Ring notched_square(Rng& rng) {
  // Sides in CCW order: bottom (left→right), right (bottom→top), top, left. A notch on a side is
  // centred in [3.2, 6.8], 1-2 km wide and 1-2 km deep, so notches of different sides never meet.
  const Point2 corners[4] = {{0, 0}, {kSide, 0}, {kSide, kSide}, {0, kSide}};
  const Vector2 along[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  const Vector2 inward[4] = {{0, 1}, {-1, 0}, {0, -1}, {1, 0}};
  Ring r;
  int notches = 0;
  for (int s = 0; s < 4; ++s) {
    r.push_back(corners[s]);
    const bool cut = uniform01(rng) < 0.6 || (s == 3 && notches == 0);
    if (!cut) continue;
    ++notches;
    const double c = uniform(rng, 3.2, 6.8), w = uniform(rng, 1.0, 2.0), d = uniform(rng, 1.0, 2.0);
    const Point2 a = corners[s] + (c - 0.5 * w) * along[s], b = corners[s] + (c + 0.5 * w) * along[s];
    r.push_back(a);
    r.push_back(a + d * inward[s]);
    r.push_back(b + d * inward[s]);
    r.push_back(b);
  }
  return r;
}

Ring star_region(Rng& rng) {
  const int n = uniform_int(rng, 10, 18);
  Ring r;
  const double step = 2.0 * kPi / n, phase = uniform(rng, 0.0, step);
  for (int k = 0; k < n; ++k) {
    const double a = phase + step * (k + uniform(rng, -0.25, 0.25));
    const double rho = 0.5 * kSide * uniform(rng, 0.8, 1.0);
    r.emplace_back(0.5 * kSide + rho * std::cos(a), 0.5 * kSide + rho * std::sin(a));
  }
  return r;
}

bool box_inside(const Ring& region, const Point2& lo, const Point2& hi, double gap) {
  const Ring box{lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
  for (const Point2& p : box)
    if (!point_in_ring(p, region)) return false;
  for (size_t i = 0; i < region.size(); ++i)
    for (size_t k = 0; k < 4; ++k)
      if (segment_segment_distance(region[i], region[(i + 1) % region.size()], box[k], box[(k + 1) % 4]) < gap)
        return false;
  return true;
}

std::string indexed_name(const std::string& prefix, int index) {
  const std::string digits = std::to_string(index);
  return prefix + "-" + (digits.size() < 3 ? std::string(3 - digits.size(), '0') : std::string()) + digits;
}

std::string geojson(const std::string& name, const Ring& region, const std::vector<Ring>& obstacles) {
  auto coords = [](const Ring& r) {
    json ring = json::array();
    for (const Point2& p : r) ring.push_back({p.x(), p.y()});
    ring.push_back({r.front().x(), r.front().y()});
    return json::array({ring});
  };
  json features = json::array();
  features.push_back({{"type", "Feature"},
                      {"properties", {{"role", "region"}}},
                      {"geometry", {{"type", "Polygon"}, {"coordinates", coords(region)}}}});
  for (const Ring& o : obstacles)
    features.push_back({{"type", "Feature"},
                        {"properties", {{"role", "obstacle"}}},
                        {"geometry", {{"type", "Polygon"}, {"coordinates", coords(o)}}}});
  json fc = {{"type", "FeatureCollection"}, {"name", name}, {"units", "km"}, {"features", features}};
  return fc.dump() + "\n";
}

}  // namespace envgen
