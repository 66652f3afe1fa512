#pragma once
/// @file look.hpp
/// Quick looks (`decompose`, `render`, `diff`): the decomposition and partition that compile
/// builds, of an environment file or of a compiled map, at about the cost of `--method paper`.
///
/// For an environment and `--method auto` the answer comes, in this order, from
///  1. the choice cache: what `mapcompiler compile` chose for the same file bytes with the same
///     compiler (kCompilerGenerator), remembered by content hash, never by modification time;
///  2. a prediction: one construction with BuildPurpose::decomposition_choice, which decides per
///     polygon as compile's first build stage does. compile's verification can still move a
///     polygon to another decomposition (how often: docs/performance.md, "Quick looks").
/// A compiled map shows its own METHODS section and cells.

#include <optional>
#include <string>
#include <vector>

#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/formats/environment.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"
#include "diffeomap/mapcompiler/partition.hpp"

namespace diffeomap::mapcompiler {

/// Where a quick look's decomposition comes from.
enum class LookOrigin {
  named_method,  ///< a method other than auto, for every polygon
  compiled_map,  ///< a .dmap's own METHODS and cells
  compile_cache, ///< what compile chose for the same environment bytes (the choice cache)
  predicted,     ///< a choosing construction (BuildPurpose::decomposition_choice)
};

/// "method", "map", "compile cache" or "predicted", as reports print it.
const char* to_string(LookOrigin origin);

/// An environment with the decomposition and partition compile builds for it.
struct Look {
  formats::Environment env;  ///< the environment (of a map: its region and obstacles, unnamed)
  Partition partition;       ///< pieces of every obstacle and bay, and the cells around them
  LookOrigin origin = LookOrigin::predicted;  ///< where the per-polygon choice came from
  std::string source;  ///< the environment file (of a map: the one it was compiled from, as it records)
};

/// Whether a path names a compiled map (extension .dmap), not an environment file.
bool is_map_path(const std::string& path);

/// The quick look at an environment file or a compiled map (by the extension .dmap).
/// @param path environment file (GeoJSON, WKT) or .dmap
/// @param method decomposition of an environment; a map takes its own (any value but
///        `automatic` is then refused)
/// @throws diffeomap::Error on unreadable input, or when it cannot be decomposed or partitioned
Look look_at(const std::string& path, DecompositionMethod method);

/// The quick look at a loaded environment: `method` for every polygon, or for `automatic` the
/// choice cache, else the prediction. @throws diffeomap::Error as decompose
Look look_at_environment(const formats::Environment& env, DecompositionMethod method);

/// The decomposition and cells a compiled map stores: every polygon decomposed by its METHODS
/// entry, the cells of its CELLS section, dividing lines = the cells' edges off conv(Q)'s
/// boundary. @param path for messages
/// @throws diffeomap::Error when the map has no METHODS section (written before it) or it does
///         not match the map's polygons
Look look_at_map(const formats::DmapFile& map, const std::string& path);

/// The choice cache's folder: $DIFFEOMAP_CACHE_DIR, else $XDG_CACHE_HOME/diffeomap, else
/// $HOME/.cache/diffeomap; empty when none of them is set (no cache).
std::string choice_cache_dir();

/// Remembers a compiled map's METHODS under its source hash and generator (one small JSON file
/// in choice_cache_dir()/choices, written atomically). The cache only saves time: a map without
/// a source hash, or a folder that cannot be written, is passed over.
/// @return whether it was written
bool remember_choice(const formats::DmapFile& map);

/// The methods compile chose for environment bytes with this content hash, by this compiler
/// (one per obstacle, then per bay), or nullopt when the cache has none.
std::optional<std::vector<formats::DecompositionRecord>> recall_choice(const std::string& source_hash);

}  // namespace diffeomap::mapcompiler
