#pragma once
/// @file safety.hpp
/// Safety at scale (`searchsim safety`): many full-horizon runs of every algorithm over random
/// environments, judged by the referee (World's FreeSpace::segment_free, independent of the
/// runtime's own safety step), totalling UAV-steps, obstacle incursions and kinematic violations.
///
/// Environment e of a suite is drawn from the suite seed and e only: a 10 × 10 km region (a
/// square, a random star-shaped polygon with bays, or a square with rectangular notches) and 1-9
/// random obstacles (star-shaped concave polygons, orthogonal L/T/U/comb shapes, convex
/// polygons), each inside its own slot of a 3 × 3 grid so that they never overlap; gaps between
/// obstacles and to the region's boundary vary from 0.3 km up. It is written as GeoJSON with
/// its scenario, compiled by `mapcompiler compile` into the map cache beside it, and every run
/// can be replayed with `searchsim run DIR/safety-EEE.json -a ALG --seed S --full`. The shapes,
/// random draws and GeoJSON writer are envgen's (envgen/shapes.hpp).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "diffeomap/types.hpp"

namespace searchsim {

/// A random environment of the safety suite, in km.
struct SafetyEnvironment {
  std::string name;                     ///< "safety-EEE"
  diffeomap::Ring region;               ///< Q, counter-clockwise
  std::vector<diffeomap::Ring> obstacles;  ///< counter-clockwise, pairwise disjoint, inside Q
};

/// Draws environment `index` of the suite with seed `seed` (the same pair always gives the same
/// environment, on every platform).
SafetyEnvironment safety_environment(std::uint64_t seed, int index);

/// The environment as a GeoJSON FeatureCollection (units km).
std::string safety_geojson(const SafetyEnvironment& env);

/// Options of a safety suite.
struct SafetyOptions {
  int environments = 30;        ///< random environments
  int seeds = 5;                ///< runs per algorithm and environment (seeds 1..seeds)
  std::uint64_t seed = 1;       ///< suite seed (environment generator)
  double horizon_s = 500.0;     ///< every run flies the whole horizon (no stop when all found)
  int uavs = 5;                 ///< UAVs per run
  std::vector<std::string> algorithms{"coverage", "sweep", "random"};  ///< algorithms run
  int threads = 0;              ///< worker threads (0: hardware threads)
  std::string dir;              ///< where environments, scenarios and maps are written
};

/// One run that the referee faulted.
struct SafetyFault {
  std::string scenario;   ///< scenario file of the environment
  std::string algorithm;  ///< algorithm
  std::uint64_t seed = 0; ///< run seed
  int incursions = 0;     ///< steps whose segment entered an obstacle or left Q
  int kinematic_violations = 0;  ///< steps over the speed or turn limit
};

/// Totals of a safety suite.
struct SafetyReport {
  int environments = 0;              ///< environments compiled and flown
  int runs = 0;                      ///< runs flown
  long long uav_steps = 0;           ///< moves judged by the referee (runs × UAVs × steps)
  long long incursions = 0;          ///< total obstacle/region incursions
  long long kinematic_violations = 0;  ///< total speed/turn limit violations
  double seconds = 0.0;              ///< wall time, including map compilation
  std::vector<std::string> rejected; ///< environments the compiler refused (file: reason)
  std::vector<SafetyFault> faults;   ///< runs with an incursion or a violation
  /// Per algorithm: UAV-steps, incursions and kinematic violations.
  struct PerAlgorithm {
    std::string algorithm;
    long long uav_steps = 0, incursions = 0, kinematic_violations = 0;
  };
  std::vector<PerAlgorithm> per_algorithm;  ///< in the order of SafetyOptions::algorithms
};

/// Runs the suite: writes, compiles and flies every environment.
/// @param progress called after every run with (runs done, runs in all); may be empty
/// @throws diffeomap::Error on a bad option or when a file cannot be written
SafetyReport run_safety(const SafetyOptions& options,
                        const std::function<void(int, int)>& progress = {});

/// `searchsim safety`: runs the suite (progress on stderr when it is a terminal) and prints the
/// totals per algorithm, as a table or as JSON.
/// @throws diffeomap::Error "safety: N incursions and M kinematic violations in K of R runs"
///         (after printing the totals and a `searchsim run` line for every faulted run) when the
///         referee counted any
void safety_command(const SafetyOptions& options, bool as_json);

}  // namespace searchsim
