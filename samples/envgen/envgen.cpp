// Random environments of the acceptance tiers and the named special cases (see envgen.hpp).
#include "envgen/envgen.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "diffeomap/geometry.hpp"
#include <limits>
#include <utility>

#include "diffeomap/error.hpp"

namespace envgen {

namespace {

using diffeomap::bounding_box;
using diffeomap::kPi;
using diffeomap::point_in_ring;

// ---- the distributions (envgen.hpp); never tune these to make a number better ----
constexpr double kWideClearanceFraction = 1e-2;    // of diam
constexpr double kNarrowClearanceFraction = 2e-3;  // of diam
constexpr int kWideMaxObstacles = 10;
constexpr int kNarrowMaxObstacles = 16;
constexpr double kPlacementMargin = 1.02;          // accepted gaps are ≥ this × clearance
constexpr int kPlacementTries = 200;               // position and angle draws per obstacle
constexpr double kSizeMinKm = 0.6, kSizeMaxKm = 3.0, kSpiralSizeMaxKm = 4.0;
constexpr double kBayMinFactor = 2.5;              // U and comb bays: ≥ this × clearance
constexpr double kBayMaxShare = 0.6;               // bays take at most this share of the width
constexpr double kSpiralCorridorMinFactor = 2.0;   // spiral corridors: ≥ this × clearance
constexpr int kSpiralTurnsMin = 2, kSpiralTurnsMax = 3;
constexpr double kClusterProbability = 0.3;
constexpr int kClusterMin = 3, kClusterMax = 5;
constexpr double kClusterSizeMinKm = 0.3, kClusterSizeMaxKm = 0.8;
constexpr double kClusterGapMin = 1.0, kClusterGapMax = 2.0;  // × clearance
constexpr double kRoundingSlackKm = 0.002;         // cluster gaps keep this above the threshold
constexpr int kSlideSteps = 40;                    // bisection steps of a cluster member's slide
// ---- measurement ----
constexpr double kArcFactor = 10.0;  // within one ring, parts count when this much farther apart
                                     // along the ring than across
constexpr std::uint64_t kWideSalt = 0x77696465ull, kNarrowSalt = 0x6e6172726f77ull;  // "wide", "narrow"

enum class Family { convex, rectangle, L, U, T, plus, comb, star, spiral };
constexpr Family kClusterFamilies[] = {Family::convex, Family::rectangle, Family::L,
                                       Family::T,      Family::plus,      Family::star};

const char* family_name(Family f) { return kShapeFamilies[static_cast<std::size_t>(f)]; }

// ---- ring geometry ----

/// Smallest distance between the edges of two rings, stopping as soon as it is below `stop`
/// (then some value below `stop`), km.
double ring_distance(const Ring& a, const Ring& b, double stop = 0.0) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t k = 0; k < b.size(); ++k) {
      d = std::min(d, segment_segment_distance(a[i], a[(i + 1) % a.size()], b[k], b[(k + 1) % b.size()]));
      if (d < stop) return d;
    }
  return d;
}

/// True when the edges of the rings keep at least `gap` apart.
bool rings_apart(const Ring& a, const Ring& b, double gap) {
  if (!boxes_overlap(bounding_box(a), bounding_box(b), gap)) return true;
  return ring_distance(a, b, gap) >= gap;
}

/// 0 when the rings overlap (cross, or one holds the other), else their boundaries' distance.
double separation(const Ring& a, const Ring& b) {
  if (point_in_ring(a.front(), b) || point_in_ring(b.front(), a)) return 0.0;
  return ring_distance(a, b);
}

/// Arc length along the ring at each vertex (size n + 1: the last is the perimeter), km.
std::vector<double> arc_lengths(const Ring& r) {
  std::vector<double> s{0.0};
  for (std::size_t i = 0; i < r.size(); ++i) s.push_back(s.back() + (r[(i + 1) % r.size()] - r[i]).norm());
  return s;
}

/// The shorter way round between arc positions a and b on a ring of the given perimeter.
double arc_between(double a, double b, double perimeter) {
  const double d = std::abs(a - b);
  return std::min(d, perimeter - d);
}

/// True when the ring's non-adjacent edges i and j meet.
bool edges_cross(const Ring& r, std::size_t i, std::size_t j) {
  const std::size_t n = r.size();
  if (i == j || (i + 1) % n == j || (j + 1) % n == i) return false;
  return segment_segment_distance(r[i], r[(i + 1) % n], r[j], r[(j + 1) % n]) == 0.0;
}

// ---- shapes in a local frame (bounding box centred on the origin), km ----

/// The ring moved so that its bounding box is centred on the origin and scaled so that the box's
/// longer side is `size`.
Ring centred(Ring r, double size) {
  const diffeomap::Box2 b = bounding_box(r);
  const Point2 mid = 0.5 * (b.min + b.max);
  const double scale = size / b.extent().maxCoeff();
  for (Point2& p : r) p = scale * (p - mid);
  return r;
}

/// A number log-uniform in [lo, hi] (lo when hi ≤ lo).
double log_uniform(Rng& rng, double lo, double hi) {
  const double u = uniform01(rng);
  return hi <= lo ? lo : lo * std::pow(hi / lo, u);
}

/// Convex: 3-9 vertices on a circle, squeezed to an aspect of 1-3.
Ring convex_blob(Rng& rng, double size) {
  Ring r = convex_unit(rng, uniform_int(rng, 3, 9));
  const double squeeze = 1.0 / uniform(rng, 1.0, 3.0);
  for (Point2& p : r) p.y() *= squeeze;
  return centred(r, size);
}

/// A rectangle of aspect 1-6.
Ring rectangle(Rng& rng, double size) {
  const double h = 1.0 / uniform(rng, 1.0, 6.0);
  return centred(Ring{{0, 0}, {1, 0}, {1, h}, {0, h}}, size);
}

/// An L: two bars 0.2-0.45 of the size thick, the upright 0.5-1 of the size tall.
Ring l_shape(Rng& rng, double size) {
  const double h = uniform(rng, 0.5, 1.0), a = uniform(rng, 0.2, 0.45), b = uniform(rng, 0.2, 0.45);
  return centred(Ring{{0, 0}, {1, 0}, {1, a}, {b, a}, {b, h}, {0, h}}, size);
}

/// A T: a top bar and a stem (centred at 0.3-0.7 of the width), 0.2-0.45 of the size thick.
Ring t_shape(Rng& rng, double size) {
  const double h = uniform(rng, 0.5, 1.0), a = uniform(rng, 0.2, 0.45), s = uniform(rng, 0.2, 0.45);
  const double c = uniform(rng, 0.3, 0.7), l = c - 0.5 * s, r = c + 0.5 * s;
  return centred(Ring{{l, 0}, {r, 0}, {r, h - a}, {1, h - a}, {1, h}, {0, h}, {0, h - a}, {l, h - a}}, size);
}

/// A plus: two crossing bars 0.2-0.4 thick, crossing at 0.3-0.7 of the width and height.
Ring plus_shape(Rng& rng, double size) {
  const double h = uniform(rng, 0.6, 1.0), s = uniform(rng, 0.2, 0.4), a = h * uniform(rng, 0.2, 0.4);
  const double cx = uniform(rng, 0.3, 0.7), cy = h * uniform(rng, 0.3, 0.7);
  const double l = cx - 0.5 * s, r = cx + 0.5 * s, b = cy - 0.5 * a, t = cy + 0.5 * a;
  return centred(Ring{{l, 0}, {r, 0}, {r, b}, {1, b}, {1, t}, {r, t}, {r, h}, {l, h}, {l, t}, {0, t}, {0, b}, {l, b}},
                 size);
}

/// A U: two arms on a base around a bay at least kBayMinFactor × clearance wide (the width grows
/// to fit it).
Ring u_shape(Rng& rng, double size, double clearance) {
  const double bay_min = kBayMinFactor * clearance;
  const double width = std::max(size, bay_min / kBayMaxShare);
  const double bay = log_uniform(rng, bay_min, kBayMaxShare * width);
  const double left = (width - bay) * uniform(rng, 0.35, 0.65), right = width - bay - left;
  const double h = width * uniform(rng, 0.5, 1.0), base = h * uniform(rng, 0.2, 0.45);
  const double h_right = h * uniform(rng, 0.7, 1.0);
  return centred(Ring{{0, 0}, {width, 0}, {width, h_right}, {width - right, h_right}, {width - right, base},
                      {left, base}, {left, h}, {0, h}},
                 width);
}

/// A comb (an E for three teeth): 3-5 teeth on a base, bays at least kBayMinFactor × clearance
/// wide (the width grows to fit them).
Ring comb(Rng& rng, double size, double clearance) {
  const int teeth = uniform_int(rng, 3, 5);
  const double bay_min = kBayMinFactor * clearance;
  const double width = std::max(size, bay_min * (teeth - 1) / kBayMaxShare);
  const double bay = log_uniform(rng, bay_min, kBayMaxShare * width / (teeth - 1));
  const double tooth = (width - (teeth - 1) * bay) / teeth;
  const double h = width * uniform(rng, 0.5, 1.0), base = h * uniform(rng, 0.15, 0.35);
  Ring r{{0, 0}, {width, 0}};
  for (int k = teeth - 1; k >= 0; --k) {
    const double x = k * (tooth + bay), top = h * uniform(rng, 0.7, 1.0);
    r.emplace_back(x + tooth, top);
    r.emplace_back(x, top);
    if (k > 0) {
      r.emplace_back(x, base);
      r.emplace_back(x - bay, base);
    }
  }
  return centred(r, std::max(width, h));
}

/// Star-shaped: 5-14 vertices, radii 0.3-1 of the outer radius.
Ring star(Rng& rng, double size) { return centred(star_unit(rng, uniform_int(rng, 5, 14), 0.3), size); }

/// A square spiral wall: the centre line runs east, north, west, south, … with leg lengths
/// pitch × 1, 1, 2, 2, 3, 3, … (4 legs a turn), thickened to `wall` with mitred corners and flat
/// ends; corridors are pitch − wall wide. Centred on the origin.
Ring spiral_ring(int turns, double pitch, double wall) {
  const Vector2 dirs[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  std::vector<Point2> line{{0, 0}};
  for (int k = 0; k < 4 * turns; ++k) line.push_back(line.back() + pitch * (k / 2 + 1) * dirs[k % 4]);
  const double h = 0.5 * wall;
  auto left = [&](std::size_t k) { return Vector2(-dirs[k % 4].y(), dirs[k % 4].x()); };  // of leg k
  Ring right_side, left_side;  // mitred: at a right-angle corner the offset is h·(n₁ + n₂)
  for (std::size_t i = 0; i < line.size(); ++i) {
    const Vector2 n = i == 0 ? left(0) : i + 1 == line.size() ? left(i - 1) : Vector2(left(i - 1) + left(i));
    right_side.push_back(line[i] - h * n);
    left_side.push_back(line[i] + h * n);
  }
  Ring r = right_side;
  r.insert(r.end(), left_side.rbegin(), left_side.rend());
  const diffeomap::Box2 b = bounding_box(r);
  for (Point2& p : r) p -= 0.5 * (b.min + b.max);
  return r;
}

/// A spiral whose corridors are at least kSpiralCorridorMinFactor × clearance wide.
Ring spiral(Rng& rng, double clearance) {
  int turns = uniform_int(rng, kSpiralTurnsMin, kSpiralTurnsMax);
  const double corridor_share = uniform(rng, 0.4, 0.6);
  auto min_size = [&](int t) {
    const double extent = 2.0 * t + (1.0 - corridor_share);  // longest side at pitch 1
    return std::max(kSizeMinKm, kSpiralCorridorMinFactor * clearance * extent / corridor_share);
  };
  if (min_size(turns) > kSpiralSizeMaxKm && turns > kSpiralTurnsMin) --turns;
  const double lo = min_size(turns);
  const double size = uniform(rng, lo, std::max(lo, kSpiralSizeMaxKm));
  const double pitch = size / (2.0 * turns + (1.0 - corridor_share));
  return spiral_ring(turns, pitch, (1.0 - corridor_share) * pitch);
}

/// A shape of the family, in the local frame; `size` is the drawn longest side (the spiral
/// draws its own).
Ring draw_shape(Rng& rng, Family family, double size, double clearance) {
  switch (family) {
    case Family::convex: return convex_blob(rng, size);
    case Family::rectangle: return rectangle(rng, size);
    case Family::L: return l_shape(rng, size);
    case Family::U: return u_shape(rng, size, clearance);
    case Family::T: return t_shape(rng, size);
    case Family::plus: return plus_shape(rng, size);
    case Family::comb: return comb(rng, size, clearance);
    case Family::star: return star(rng, size);
    case Family::spiral: return spiral(rng, clearance);
  }
  return {};
}

/// The local shape turned by `angle` (rad) and moved to `at`, unrounded.
Ring posed(const Ring& local, double angle, const Point2& at) {
  const double c = std::cos(angle), s = std::sin(angle);
  Ring r;
  for (const Point2& p : local) r.emplace_back(at.x() + c * p.x() - s * p.y(), at.y() + s * p.x() + c * p.y());
  return r;
}

/// The ring as the generator emits it: on the 1 m grid, counter-clockwise, no straight vertex.
Ring finished(const Ring& r) { return without_collinear(rounded_ccw(r)); }

// ---- placement ----

/// The accepted obstacles and the region they must fit in, with the threshold gap.
struct Layout {
  Ring region;
  std::vector<Ring> obstacles;
  std::vector<std::string> shapes;
  double gap = 0.0;  // km: every accepted distance is at least this
};

/// True when the (finished) candidate is simple, inside the region, and at least `gap` from the
/// region boundary, from every accepted obstacle and from itself.
bool fits(const Ring& candidate, const Layout& layout) {
  if (!simple(candidate) || !point_in_ring(candidate.front(), layout.region)) return false;
  if (!rings_apart(candidate, layout.region, layout.gap)) return false;
  for (const Ring& o : layout.obstacles) {
    if (point_in_ring(candidate.front(), o) || point_in_ring(o.front(), candidate)) return false;
    if (!rings_apart(candidate, o, layout.gap)) return false;
  }
  return ring_self_distance(candidate) >= layout.gap;
}

/// Up to kPlacementTries uniform positions and angles for the shape; adds the first that fits.
bool place_anywhere(Rng& rng, const Ring& local, const std::string& name, Layout& layout) {
  for (int attempt = 0; attempt < kPlacementTries; ++attempt) {
    const Point2 at(uniform(rng, 0.0, kSide), uniform(rng, 0.0, kSide));
    const Ring candidate = finished(posed(local, uniform(rng, 0.0, 2.0 * kPi), at));
    if (!fits(candidate, layout)) continue;
    layout.obstacles.push_back(candidate);
    layout.shapes.push_back(name);
    return true;
  }
  return false;
}

/// Smallest separation of the ring from the members, km (0 when it overlaps one).
double separation_from(const Ring& ring, const std::vector<Ring>& members) {
  double d = std::numeric_limits<double>::infinity();
  for (const Ring& m : members) d = std::min(d, separation(ring, m));
  return d;
}

/// How far along `dir` from `anchor` the (turned) shape must sit so that its separation from the
/// members is just at least `target` (bisection from a distance where it surely is).
double slide_distance(const Ring& turned, const Point2& anchor, const Vector2& dir,
                      const std::vector<Ring>& members, double target) {
  double reach = 0.0;
  for (const Ring& m : members)
    for (const Point2& p : m) reach = std::max(reach, (p - anchor).norm());
  double radius = 0.0;
  for (const Point2& p : turned) radius = std::max(radius, p.norm());
  double lo = 0.0, hi = reach + radius + 2.0 * target;
  for (int step = 0; step < kSlideSteps; ++step) {
    const double mid = 0.5 * (lo + hi);
    Ring moved = turned;
    for (Point2& p : moved) p += anchor + mid * dir;
    (separation_from(moved, members) >= target ? hi : lo) = mid;
  }
  return hi;
}

/// A cluster of `size` small obstacles (see envgen.hpp): the first anywhere, each further one
/// slid towards the first until its gap is a target in [1, 2] × clearance.
void place_cluster(Rng& rng, int size, double clearance, Layout& layout) {
  const std::size_t first = layout.obstacles.size();
  for (int m = 0; m < size; ++m) {
    const Family family = kClusterFamilies[uniform_int(rng, 0, static_cast<int>(std::size(kClusterFamilies)) - 1)];
    const Ring local = draw_shape(rng, family, uniform(rng, kClusterSizeMinKm, kClusterSizeMaxKm), clearance);
    const std::string name = std::string(family_name(family)) + " (cluster)";
    if (layout.obstacles.size() == first) {
      place_anywhere(rng, local, name, layout);
      continue;
    }
    const diffeomap::Box2 b = bounding_box(layout.obstacles[first]);
    const Point2 anchor = 0.5 * (b.min + b.max);
    const std::vector<Ring> members(layout.obstacles.begin() + static_cast<std::ptrdiff_t>(first),
                                    layout.obstacles.end());
    const double target =
        std::max(clearance * uniform(rng, kClusterGapMin, kClusterGapMax), layout.gap + kRoundingSlackKm);
    for (int attempt = 0; attempt < kPlacementTries; ++attempt) {
      const double heading = uniform(rng, 0.0, 2.0 * kPi);
      const Ring turned = posed(local, uniform(rng, 0.0, 2.0 * kPi), Point2(0, 0));
      const Vector2 dir(std::cos(heading), std::sin(heading));
      const double t = slide_distance(turned, anchor, dir, members, target);
      const Ring candidate = finished(posed(turned, 0.0, anchor + t * dir));
      if (!fits(candidate, layout)) continue;
      layout.obstacles.push_back(candidate);
      layout.shapes.push_back(name);
      break;
    }
  }
}

/// The region of the given kind (index into kRegionKinds), finished.
Ring random_region(Rng& rng, int kind) {
  switch (kind) {
    case 0: return Ring{{0, 0}, {kSide, 0}, {kSide, kSide}, {0, kSide}};
    case 1: {
      const Ring unit = convex_unit(rng, uniform_int(rng, 5, 12));
      const double rx = 0.5 * kSide * uniform(rng, 0.84, 0.98), ry = 0.5 * kSide * uniform(rng, 0.84, 0.98);
      Ring r;
      const Point2 centre(0.5 * kSide, 0.5 * kSide);
      for (const Point2& p : unit) r.push_back(centre + Vector2(2.0 * rx * (p.x() - 0.5), 2.0 * ry * (p.y() - 0.5)));
      return finished(r);
    }
    default: return finished(notched_square(rng));
  }
}

/// An environment from a finished layout, with its measured smallest gap.
Environment assemble(std::string name, std::string region_kind, Layout layout) {
  Environment env;
  env.name = std::move(name);
  env.region_kind = std::move(region_kind);
  env.region = std::move(layout.region);
  env.obstacles = std::move(layout.obstacles);
  env.shapes = std::move(layout.shapes);
  env.min_gap_km = min_feature_distance(env.region, env.obstacles);
  return env;
}

}  // namespace

const char* to_string(Tier tier) { return tier == Tier::wide ? "wide" : "narrow"; }

double clearance_km(Tier tier) {
  return (tier == Tier::wide ? kWideClearanceFraction : kNarrowClearanceFraction) * kDiameterKm;
}

int max_obstacles(Tier tier) { return tier == Tier::wide ? kWideMaxObstacles : kNarrowMaxObstacles; }

Environment random_environment(Tier tier, std::uint64_t seed, int index) {
  Rng rng(mix(mix(mix(seed) ^ (tier == Tier::wide ? kWideSalt : kNarrowSalt)) ^ static_cast<std::uint64_t>(index)));
  const double clearance = clearance_km(tier);
  const int kind = static_cast<int>(static_cast<std::uint64_t>(index) % kRegionKinds.size());
  Layout layout;
  layout.region = random_region(rng, kind);
  layout.gap = kPlacementMargin * clearance;
  const int count = uniform_int(rng, 1, max_obstacles(tier));
  int clustered = 0;
  if (uniform01(rng) < kClusterProbability) clustered = std::min(count, uniform_int(rng, kClusterMin, kClusterMax));
  if (clustered < 2) clustered = 0;  // one obstacle is no cluster
  if (clustered > 0) place_cluster(rng, clustered, clearance, layout);
  for (int k = clustered; k < count; ++k) {
    const Family family = static_cast<Family>(uniform_int(rng, 0, static_cast<int>(kShapeFamilies.size()) - 1));
    const Ring local = draw_shape(rng, family, uniform(rng, kSizeMinKm, kSizeMaxKm), clearance);
    place_anywhere(rng, local, family_name(family), layout);
  }
  return assemble(indexed_name(to_string(tier), index), kRegionKinds[kind], std::move(layout));
}

std::string to_geojson(const Environment& env) { return geojson(env.name, env.region, env.obstacles); }

double ring_self_distance(const Ring& r) {
  const std::size_t n = r.size();
  const std::vector<double> s = arc_lengths(r);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < n; ++j) {
    const Point2 &c = r[j], &d = r[(j + 1) % n];
    const double len = (d - c).norm();
    for (std::size_t i = 0; i < n; ++i) {
      if (i == j || i == (j + 1) % n) continue;  // the edge's own vertex
      if (edges_cross(r, i, j)) return 0.0;
      const double t = len == 0.0 ? 0.0 : std::clamp((r[i] - c).dot(d - c) / (len * len), 0.0, 1.0);
      const double dist = (r[i] - (c + t * (d - c))).norm();
      if (dist < best && arc_between(s[i], s[j] + t * len, s[n]) > kArcFactor * dist) best = dist;
    }
  }
  return best;
}

double min_feature_distance(const Ring& region, const std::vector<Ring>& obstacles) {
  double best = ring_self_distance(region);
  for (std::size_t a = 0; a < obstacles.size(); ++a) {
    best = std::min({best, ring_self_distance(obstacles[a]), ring_distance(obstacles[a], region)});
    for (std::size_t b = a + 1; b < obstacles.size(); ++b)
      if (boxes_overlap(bounding_box(obstacles[a]), bounding_box(obstacles[b]), best))
        best = std::min(best, ring_distance(obstacles[a], obstacles[b]));
  }
  return best;
}

Environment l_in_l() {
  Layout layout;
  layout.region = Ring{{0, 0}, {10, 0}, {10, 5}, {5, 5}, {5, 10}, {0, 10}};
  layout.obstacles = {Ring{{0.5, 0.5}, {4.5, 0.5}, {4.5, 1.7}, {1.7, 1.7}, {1.7, 4.5}, {0.5, 4.5}}};
  layout.shapes = {"L"};
  return assemble("l-in-l", "L", std::move(layout));
}

Environment square_spiral(double corridor_km) {
  DIFFEOMAP_ASSERT(corridor_km >= 0.05 && corridor_km <= 1.0, "square_spiral: corridor_km outside [0.05, 1]");
  constexpr double kSpan = 8.0;  // km the spiral may take of the kSide square
  const double pitch = 2.0 * corridor_km;
  const int turns = std::max(1, static_cast<int>((kSpan - corridor_km) / (2.0 * pitch)));
  Ring ring = spiral_ring(turns, pitch, corridor_km);
  for (Point2& p : ring) p += Vector2(0.5 * kSide, 0.5 * kSide);
  Layout layout;
  layout.region = Ring{{0, 0}, {kSide, 0}, {kSide, kSide}, {0, kSide}};
  layout.obstacles = {finished(ring)};
  layout.shapes = {"spiral"};
  return assemble("square-spiral", "square", std::move(layout));
}

}  // namespace envgen
