#pragma once
/// @file envgen.hpp
/// Random environments for measuring the compiler (issue 12): two tiers of deterministic random
/// environments, and named special cases for tests. The distributions below were fixed before
/// the compiler was tuned on them; they are a measuring instrument and must never be changed to
/// make a number better (add a new tier instead).
///
/// All lengths are in km. diam = hypot(kSide, kSide) ≈ 14.142 km (the box, whatever the region).
///
/// Region (inside the kSide × kSide box, the kind by index % 3, i.e. one third each):
///  - "square": the box itself;
///  - "convex": 5-12 vertices on an ellipse centred in the box, semi-axes 0.42-0.49 × kSide, at
///    angles jittered by ±0.3 of the angular step;
///  - "notched": notched_square (1-4 rectangular notches, 1-2 km wide and deep).
///
/// Obstacles: the count is uniform in [1, 10] (wide) or [1, 16] (narrow). Each obstacle's family
/// is uniform among kShapeFamilies:
///  - "convex": 3-9 vertices on a circle at jittered angles, squeezed to an aspect of 1-3;
///  - "rectangle": aspect 1-6;
///  - "L", "T", "plus": orthogonal bars 0.2-0.45 of the size thick, arms of random lengths;
///  - "U": a bay between two arms, bay width log-uniform in [2.5 × clearance, 0.6 × size];
///  - "comb" (E for 3 teeth): 3-5 teeth; bays log-uniform in [2.5 × clearance,
///    0.6 × size / (teeth − 1)] wide (the size grows until such bays fit);
///  - "star": star-shaped, 5-14 vertices, radii 0.3-1 of the outer radius;
///  - "spiral": a square spiral wall of 2-3 turns; the corridor takes 0.4-0.6 of the pitch (the
///    wall the rest, so their widths are comparable) and is at least 2 × clearance wide.
/// Sizes (the longest side of the unrotated bounding box) are uniform in [0.6, 3] km (a U or a
/// comb is widened until its bays fit), for spirals in [0.6, 4] km (raised to what the corridors
/// need; 3 turns drop to 2 when 4 km do not suffice). Every obstacle is turned by an angle
/// uniform in [0, 2π).
///
/// Cluster: with probability 0.3 an environment of two obstacles or more places min(count, 3-5)
/// small obstacles (convex, rectangle, L, T, plus or star, 0.3-0.8 km) first, as a cluster: the
/// first at a random point, each further one slid from a random direction towards the first
/// member until its gap to the cluster is a target drawn uniformly in [1, 2] × clearance (never
/// below the placement threshold + 2 m, so that rounding keeps it above the threshold).
///
/// Placement by rejection: position (uniform in the box) and angle are drawn up to 200 times per
/// obstacle; a draw is accepted when, after rounding every coordinate to 1 m and removing
/// straight vertices, the ring is simple, lies inside the region and its distance to the region
/// boundary, to every accepted obstacle and (min_feature_distance) to itself is at least
/// 1.02 × clearance. An obstacle that finds no place is dropped (the count is then smaller).
/// clearance = 1e-2 × diam (wide) or 2e-3 × diam (narrow).
///
/// The same (tier, seed, index) gives the same environment on every platform: one
/// std::mt19937_64 seeded with mix() of the three, raw bits only (shapes.hpp), and coordinates
/// rounded to 1 m (so last-bit differences of libm's sin, cos and pow could only matter at a
/// rounding tie).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "diffeomap/types.hpp"
#include "envgen/shapes.hpp"

namespace envgen {

/// A difficulty tier: how close features may come, and how many obstacles there are.
enum class Tier {
  wide,    ///< clearance ≥ 1e-2 × diam, 1-10 obstacles
  narrow,  ///< clearance ≥ 2e-3 × diam, 1-16 obstacles; comb bays from 2.5 × clearance
};

/// "wide" or "narrow".
const char* to_string(Tier tier);

/// diam of every generated environment: the diagonal of the kSide box, km.
inline constexpr double kDiameterKm = 14.142135623730951;

/// The tier's clearance (no margin): the smallest distance between features it guarantees, km.
double clearance_km(Tier tier);

/// The tier's largest obstacle count.
int max_obstacles(Tier tier);

/// Region kinds, as Environment::region_kind names them.
inline constexpr std::array<const char*, 3> kRegionKinds{"square", "convex", "notched"};

/// Obstacle shape families, as Environment::shapes names them (a member of a cluster is named
/// "FAMILY (cluster)").
inline constexpr std::array<const char*, 9> kShapeFamilies{"convex", "rectangle", "L",    "U",     "T",
                                                           "plus",   "comb",      "star", "spiral"};

/// A generated environment, km.
struct Environment {
  std::string name;                        ///< "<tier>-NNN", or the special case's name
  std::string region_kind;                 ///< one of kRegionKinds (special cases: their own)
  std::vector<std::string> shapes;         ///< family of each obstacle, in obstacle order
  diffeomap::Ring region;                  ///< Q, counter-clockwise, simple, on the 1 m grid
  std::vector<diffeomap::Ring> obstacles;  ///< counter-clockwise, simple, inside Q, pairwise apart
  double min_gap_km = 0.0;                 ///< min_feature_distance(region, obstacles)
};

/// Draws environment `index` of the tier's suite with seed `seed` (see the file comment for the
/// distributions). Deterministic per (tier, seed, index) on every platform.
Environment random_environment(Tier tier, std::uint64_t seed, int index);

/// The environment as a GeoJSON FeatureCollection in km, roles "region" and "obstacle" (the
/// format `searchsim safety` writes; mapcompiler reads it).
std::string to_geojson(const Environment& env);

/// The smallest distance between boundary features, km: between two different rings (0 when
/// they cross), and within one ring from a vertex to an edge not incident to it where the arc
/// length along the ring from the vertex to its nearest point of the edge (the shorter way
/// round) exceeds 10 × that distance (narrow bays, corridors, necks and slivers; 0 when two
/// non-adjacent edges of a ring meet). Infinity when there is nothing to measure.
/// @param region the region ring Q
/// @param obstacles the obstacle rings
double min_feature_distance(const diffeomap::Ring& region, const std::vector<diffeomap::Ring>& obstacles);

/// The within-ring part of min_feature_distance for one ring, km.
double ring_self_distance(const diffeomap::Ring& ring);

/// An L-shaped obstacle (4 km arms, 1.2 km wide) in the corner of an L-shaped region (10 km arms,
/// 5 km wide), 0.5 km from both outer walls. Named "l-in-l".
Environment l_in_l();

/// A square spiral obstacle (walls as wide as the corridors, as many turns as fit in 8 km)
/// centred in the kSide square. Named "square-spiral".
/// @param corridor_km corridor (and wall) width, km, in [0.05, 1] (asserted)
Environment square_spiral(double corridor_km = 0.4);

/// The median of the values (NaN when there are none), for the benchmarks' summaries.
inline double median(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

}  // namespace envgen
