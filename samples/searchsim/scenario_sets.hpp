#pragma once
/// @file scenario_sets.hpp
/// `searchsim scenarios generate`: frozen sets of random scenarios for measuring robustness on
/// environments nobody tuned on (issue 14, docs/scenarios.md "Scenario sets").
///
/// Scenario i of a set with seed S: environment envgen::random_environment(wide, S, index) (the
/// compiler's acceptance generator), renamed NAME-NNN; indices the compiler refuses are skipped,
/// so the set holds the first `count` environments that compile. Six targets at their means
/// (targets.truth "mean"), the samples' sensor, speed, grid and 500 s horizon (scenario1.json),
/// random starts per run. The means are drawn from kTargetCandidates free points (clearance
/// kTargetClearanceKm) with weight exp(kHiddenWeight · hiddenness), at least kTargetSeparationKm
/// apart (relaxed by halves when six do not fit), so that they fall preferentially in bays,
/// corners and behind obstacles:
///   hiddenness(p) = enclosure(p) + occlusion(p), each in [0, 1]:
///   enclosure: the share of kEnclosureRays rays of kEnclosureRayKm from p that hit an obstacle
///              or the region's boundary (high in bays and corners);
///   occlusion: the share of the free points of a kViewGrid × kViewGrid lattice over the box
///              from which p is hidden by an obstacle (high behind obstacles).
/// The same (name, seed, count) gives the same files on every platform (envgen's raw-bit draws).

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "geometry.hpp"

namespace searchsim {

inline constexpr int kTargetCandidates = 400;      ///< free points the means are drawn from
inline constexpr double kTargetClearanceKm = 0.2;  ///< their clearance from obstacles and ∂Q, km
inline constexpr double kTargetSeparationKm = 1.5; ///< least distance between two means, km
inline constexpr double kHiddenWeight = 4.0;       ///< weight exp(kHiddenWeight · hiddenness)
inline constexpr int kEnclosureRays = 16;          ///< rays of the enclosure score
inline constexpr double kEnclosureRayKm = 1.5;     ///< their length, km
inline constexpr int kViewGrid = 4;                ///< viewpoints per side of the occlusion score

/// hiddenness(p) of the file comment, in [0, 2].
double hiddenness(const FreeSpace& free, const Point2& p);

/// `count` target means in `free` drawn as the file comment says.
/// @throws diffeomap::Error when the free space has no point with the clearance
std::vector<Point2> hidden_targets(const FreeSpace& free, std::mt19937_64& rng, int count);

/// Options of `searchsim scenarios generate`.
struct SetOptions {
  std::string name = "measuring";  ///< set name: scenarios are NAME-NNN
  std::uint64_t seed = 1;          ///< environment and target seed
  int count = 30;                  ///< scenarios in the set
  int targets = 6;                 ///< targets per scenario
  std::string dir;                 ///< where environments, scenarios and cached maps go
  bool quiet = false;              ///< no progress on stderr
};

/// Writes the set: DIR/NAME-NNN.geojson and .json for every scenario (compiling each map into
/// its cache beside it to skip the environments the compiler refuses), and DIR/set.json
/// {name, seed, count, generator, scenarios: [...], skipped: [index: reason]}.
/// @return the scenario files, in order
/// @throws diffeomap::Error on a bad option, an unwritable file, or when too many are refused
std::vector<std::string> generate_set(const SetOptions& options);

}  // namespace searchsim
