#pragma once
/// @file mapcache.hpp
/// The scenario's compiled map, cached beside its environment (scenario1.geojson →
/// scenario1.dmap) and rebuilt with the `mapcompiler` executable when it is missing or older than
/// the environment file or the executable.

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

/// Makes sure the cached map exists and is not older than the environment nor than the compiler
/// executable (when mapcompiler_path() is a path); compiles it otherwise
/// (`mapcompiler compile ENV -o MAP -q`, which writes atomically).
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
