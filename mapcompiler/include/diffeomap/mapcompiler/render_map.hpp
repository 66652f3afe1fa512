#pragma once
/// @file render_map.hpp
/// Pictures of a compiled transformation map (.dmap), as in the paper's Fig. 6: the free space F
/// on the left, the transformed domain conv(Q) \ K on the right, with φ-warped grid lines,
/// sampled points and their images in matching colours, and a heat map of cond(Jφ).

#include <string>

#include "diffeomap/formats/dmap.hpp"

namespace diffeomap::mapcompiler {

/// Layers of a map picture (bit flags).
enum MapLayer : unsigned {
  map_layer_warp = 1u << 0,    ///< grid lines over F and their images under φ
  map_layer_points = 1u << 1,  ///< sampled free points and their images, colour-matched
  map_layer_cond = 1u << 2,    ///< heat map of cond(Jφ) over F (log scale, 1 … ≥ 100)
  map_layer_text = 1u << 3,    ///< titles, colour bar and scale bar
  map_layer_all = 0xfu,        ///< everything
};

/// Parses a comma-separated list of map layer names: warp, points, cond, text, all, notext.
/// @throws diffeomap::Error on an unknown name
unsigned parse_map_layers(const std::string& list);

/// Options of render_map.
struct MapRenderOptions {
  int width = 1600;                 ///< pixels (two panels side by side)
  int height = 800;                 ///< pixels
  unsigned layers = map_layer_all;  ///< MapLayer bits
  int grid_lines = 21;              ///< warped grid lines per direction (≥ 2)
  int point_side = 15;              ///< sampled points per side of bbox(F) (≥ 2)
  int cond_side = 160;              ///< heat-map cells per side of bbox(F) (≥ 2)
  double cond_saturation = 100.0;   ///< cond(Jφ) drawn darkest red, log scale from 1 (> 1)
  std::string title;                ///< drawn above the left panel when not empty
};

/// Draws a compiled map to an SVG or PNG file (by extension), written atomically.
/// Uses the exact elementary maps (not the tables), so the picture shows φ itself.
/// @param path output .svg or .png
/// @param map a loaded, validated map (formats::read_dmap)
/// @throws diffeomap::Error on a bad extension, bad options or a write failure
void render_map(const std::string& path, const formats::DmapFile& map, const MapRenderOptions& options);

}  // namespace diffeomap::mapcompiler
