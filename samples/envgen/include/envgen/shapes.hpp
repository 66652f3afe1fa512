#pragma once
/// @file shapes.hpp
/// The building blocks of the random environments: a platform-independent random number
/// vocabulary, plain floating-point plane geometry (distances, point in polygon), ring clean-up
/// on the 1 m grid, unit shapes and region shapes in the 10 km box, and the GeoJSON writer.
/// Shared by envgen's generator (envgen.hpp), `searchsim safety` and searchsim's referee.
/// Lengths are in km unless a function says "unit" (the unit square [0, 1]²). No CGAL.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "diffeomap/types.hpp"

namespace envgen {

using diffeomap::Point2;
using diffeomap::Ring;
using diffeomap::Vector2;

/// The generator engine. std::mt19937_64's output sequence is fixed by the C++ standard, and
/// every draw below uses its raw bits (never a std:: distribution), so a seed gives the same
/// numbers on every platform.
using Rng = std::mt19937_64;

/// Side of the square box every region lies in, km.
inline constexpr double kSide = 10.0;

/// SplitMix64's finaliser: a bijective 64-bit mix, used to derive independent seeds from
/// (suite seed, index) pairs.
std::uint64_t mix(std::uint64_t x);

/// A uniform double in [0, 1) from 53 random bits (identical on every platform).
double uniform01(Rng& rng);
/// A uniform double in [lo, hi) (one uniform01 draw).
double uniform(Rng& rng, double lo, double hi);
/// A uniform integer in [lo, hi], both ends included (one uniform01 draw).
int uniform_int(Rng& rng, int lo, int hi);

/// Distance from p to the segment [a, b], unit of the coordinates.
double point_segment_distance(const Point2& p, const Point2& a, const Point2& b);
/// Distance between the segments [a, b] and [c, d] (0 when they intersect), unit of the coordinates.
double segment_segment_distance(const Point2& a, const Point2& b, const Point2& c, const Point2& d);

/// True when the boxes come within `pad` of each other (pad 0: they overlap or touch).
bool boxes_overlap(const diffeomap::Box2& a, const diffeomap::Box2& b, double pad);

/// A length rounded to the 1 m grid, km.
double round_mm(double v);
/// The ring with every coordinate on the 1 m grid, turned counter-clockwise (by its signed area).
Ring rounded_ccw(Ring r);
/// True when the ring is simple: at least three vertices, an area of at least 1e-6 km², no edge
/// shorter than 1 m, non-adjacent edges at least 1 m apart, adjacent edges not folding back.
bool simple(const Ring& r);
/// The ring without its straight vertices: a vertex whose neighbours lie on one line with it is
/// dropped. Exact for coordinates on the 1 m grid (the test is done in integer metres).
Ring without_collinear(const Ring& r);

/// Star-shaped polygon with `n` vertices at jittered angles around the centre of the unit square,
/// radii in [rmin, 1]·0.5 (concave unless rmin = 1), unit.
Ring star_unit(Rng& rng, int n, double rmin);
/// Convex polygon: n points on the circle inscribed in the unit square, at jittered angles, unit.
Ring convex_unit(Rng& rng, int n);
/// Orthogonal histogram over the unit square: columns of distinct heights on a common base, then
/// turned by a random multiple of 90° (L, U, ⊥/T, E and comb shapes), unit.
Ring orthogonal_unit(Rng& rng);

/// A kSide × kSide square with rectangular notches cut into some of its sides (at least one; a
/// side is cut with probability 0.6): each notch centred in [3.2, 6.8] km along its side, 1-2 km
/// wide and 1-2 km deep, so notches of different sides never meet. km, counter-clockwise.
Ring notched_square(Rng& rng);
/// Random star-shaped region around the centre of the kSide box: 10-18 vertices at jittered
/// angles, radii 0.8-1 × kSide / 2 (bays between its spikes). km, counter-clockwise.
Ring star_region(Rng& rng);
/// True when the box [lo, hi] lies inside the region with at least `gap` to its boundary (km).
bool box_inside(const Ring& region, const Point2& lo, const Point2& hi, double gap);

/// "PREFIX-NNN": the name of environment `index` of a suite (at least three digits).
std::string indexed_name(const std::string& prefix, int index);

/// An environment as a GeoJSON FeatureCollection: the region feature (role "region"), then one
/// feature per obstacle (role "obstacle"), closed rings, top-level "name" and "units": "km";
/// one line, ending in a newline.
std::string geojson(const std::string& name, const Ring& region, const std::vector<Ring>& obstacles);

}  // namespace envgen
