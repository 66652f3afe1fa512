#pragma once
/// @file city.hpp
/// A district of k buildings for measuring cost against the number of obstacles (issue 13):
/// a deterministic generator owned by the benchmarks, so that no tuning of the compiler on
/// envgen's sets can shape it.
///
/// All lengths are in km. The region is the kSideKm square. The buildings sit on a lattice of
/// n × ⌈k / n⌉ cells (n = ⌈√k⌉, cells of pitch kSideKm / n), one per cell in row-major order,
/// and are either a rotated rectangle (aspect 1-3) or a rotated L (a rectangle with one corner
/// cut, 0.35-0.65 of each side). Each building keeps a margin of half its gap g to the edges of
/// its cell, g uniform in [kMinGapKm, min(kMaxGapKm, pitch / 2)], so that two neighbours are at
/// least kMinGapKm apart; its size fills 0.75-1 of what is left, and it is shifted at random
/// within the slack. With probability kTouchProbability a building of the outer lattice ring
/// is instead an axis-aligned block that crosses the region's edge; normalisation cuts it out
/// of the region as a bay.
///
/// Coordinates are rounded to 1 m, and the generator uses std::mt19937_64 raw bits only, so the
/// same (k, seed) gives the same district on every platform.

#include <cstdint>
#include <string>

#include "diffeomap/formats/environment.hpp"

namespace city {

/// Side of the square region, km.
inline constexpr double kSideKm = 10.0;
/// Smallest gap between two buildings, km.
inline constexpr double kMinGapKm = 0.03;
/// Largest gap drawn between two buildings, km (smaller when the lattice is finer).
inline constexpr double kMaxGapKm = 0.3;
/// Probability that a building of the outer lattice ring crosses the region's edge.
inline constexpr double kTouchProbability = 0.3;

/// The raw environment (region and k building rings, before normalisation) of a district of
/// `buildings` buildings drawn with `seed`. @param buildings k ≥ 1 @param seed generator seed
diffeomap::formats::RawEnvironment district(int buildings, std::uint64_t seed);

/// The same district as a GeoJSON FeatureCollection ("units": "km"), for the command-line tools.
std::string district_geojson(int buildings, std::uint64_t seed);

}  // namespace city
