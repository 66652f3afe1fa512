#pragma once
/// @file mapcache.hpp
/// The scenario's compiled map, cached beside its environment (scenario1.geojson →
/// scenario1.dmap) and rebuilt with the `mapcompiler` executable when it is missing or is not the
/// compile of the environment's bytes by that compiler (by content: the map's SOURCE hash and
/// generator; maps without a hash by modification times).

#include <memory>
#include <string>

#include "diffeomap/formats/scenario.hpp"
#include "diffeomap/runtime/transform.hpp"

namespace searchsim {

/// Path of the cached map of an environment: same directory and stem, extension .dmap.
std::string cached_map_path(const std::string& environment_path);

/// Path of the mapcompiler executable: $DIFFEOMAP_MAPCOMPILER, else the one CMake built
/// (compile definition), else "mapcompiler" on PATH.
std::string mapcompiler_path();

/// Makes sure the cached map exists and is the compile of the environment as it is now by the
/// compiler (its hash of the environment's bytes and its generator match; a map without a hash:
/// not older than the environment nor than the compiler executable); compiles it otherwise
/// (`mapcompiler compile ENV -o MAP -q`, which writes atomically). A matching map is used
/// whatever its modification time and wherever it lies (a shipped map in a read-only folder).
/// @param quiet do not print the "compiling ..." notice (shown only when stderr is a terminal)
///              nor the compiler's warnings on stderr
/// @return the map's path
/// @throws diffeomap::Error when the environment file is missing or not a regular file, or when
///         the compiler fails: then the message is the compiler's one-line message (file, place,
///         problem)
std::string ensure_map(const std::string& environment_path, bool quiet);

/// Loads a transformation: "identity" (φ = id on the environment's region with its obstacles
/// visible to the safety step only), or a .dmap path.
/// @throws diffeomap::Error when the file cannot be read
std::shared_ptr<const diffeomap::runtime::Transform> load_transform(const std::string& what,
                                                                     const std::string& environment_path);

/// Refuses a map whose frame is not the scenario's: a geographic scenario's positions were
/// projected into its environment's frame, so the map must be geographic with the same origin
/// (and a planar scenario needs a planar map).
/// @throws diffeomap::Error "SCENARIO: the map's frame (...) is not the environment's (...)"
void check_same_frame(const diffeomap::formats::Scenario& s, const diffeomap::runtime::Transform& transform,
                      const std::string& scenario_path);

}  // namespace searchsim
