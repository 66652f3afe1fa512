#pragma once
/// @file render.hpp
/// Pictures of environments and partitions with cairo (SVG and PNG), as in the paper's Fig. 5:
/// region, obstacles, decomposing lines (green), dividing lines (black), Situation labels,
/// legend and scale bar. The drawing functions take a cairo context and a world→pixel View so
/// that other layers (the φ grid, trajectories) can be drawn on the same picture.

#include <functional>
#include <string>
#include <vector>

#include "diffeomap/formats/environment.hpp"
#include "diffeomap/mapcompiler/partition.hpp"

typedef struct _cairo cairo_t;  // cairo's own declaration; include <cairo.h> to draw yourself

namespace diffeomap::mapcompiler {

/// Layers of a partition picture (bit flags).
enum RenderLayer : unsigned {
  layer_region = 1u << 0,      ///< the region Q (filled) and conv(Q) (dashed, when different)
  layer_obstacles = 1u << 1,   ///< obstacles and bays, filled grey
  layer_pieces = 1u << 2,      ///< decomposing lines, green
  layer_cells = 1u << 3,       ///< dividing lines, black; cells tinted by Situation
  layer_situations = 1u << 4,  ///< a Situation label in every cell (text)
  layer_legend = 1u << 5,      ///< legend (text)
  layer_scale = 1u << 6,       ///< scale bar (text)
  layer_all = 0x7fu,           ///< everything
  layer_no_text = layer_region | layer_obstacles | layer_pieces | layer_cells,  ///< font-free
};

/// Paints a white SVG or PNG surface (chosen by the extension of `path`), calls `draw` on it
/// and writes the file atomically (temporary file, then rename).
/// @throws diffeomap::Error on an unknown extension or a write failure
void draw_picture(const std::string& path, int width, int height,
                  const std::function<void(cairo_t*)>& draw);

/// Parses a comma-separated list of layer names: region, obstacles, pieces, cells, situations,
/// legend, scale, all, notext. @throws diffeomap::Error on an unknown name
unsigned parse_layers(const std::string& list);

/// World (file units) → pixel transform: uniform scale, y pointing up in the world.
struct View {
  double scale = 1.0;     ///< pixels per world unit
  Point2 world_min{0, 0};  ///< world point drawn at (margin, height - margin)
  double margin = 0.0;     ///< pixels
  int width = 0;           ///< picture width, pixels
  int height = 0;          ///< picture height, pixels
  /// Pixel coordinates (x right, y down) of a world point.
  Point2 to_pixel(const Point2& p) const {
    return Point2(margin + (p.x() - world_min.x()) * scale, height - margin - (p.y() - world_min.y()) * scale);
  }
};

/// A view that fits `world` into a width × height picture with `margin` pixels on every side.
View fit_view(const Box2& world, int width, int height, double margin);

/// Bounding box of an environment's region.
Box2 region_box(const formats::Environment& env);

/// Draws the chosen layers of a partition on `cr` (white background not included).
/// @param cr cairo context @param view world→pixel transform @param env environment (file units)
/// @param part its partition @param layers RenderLayer bits
void draw_partition(cairo_t* cr, const View& view, const formats::Environment& env, const Partition& part,
                    unsigned layers);

/// Draws a scale bar (a round length, about a fifth of the picture) in the lower-left corner.
/// @param units unit name printed after the length ("km", "m")
void draw_scale_bar(cairo_t* cr, const View& view, const std::string& units);

/// Draws the legend (region, obstacle, decomposing and dividing line, Situation tints) at the
/// upper-right corner; `extra` adds lines of text under it.
void draw_legend(cairo_t* cr, const View& view, const std::vector<std::string>& extra = {});

/// Picture options for render_partition.
struct RenderOptions {
  int width = 900;                ///< pixels
  int height = 900;               ///< pixels (the world keeps its aspect ratio)
  unsigned layers = layer_all;    ///< RenderLayer bits
  std::string title;              ///< drawn at the top when not empty (a text layer)
};

/// Renders a partition to FILE.svg or FILE.png (by extension), atomically (temp file + rename).
/// @throws diffeomap::Error on an unknown extension or when the file cannot be written
void render_partition(const std::string& path, const formats::Environment& env, const Partition& part,
                      const RenderOptions& options);

/// Result of comparing two decompositions of (possibly) different environments.
struct PartitionDiff {
  double area_a = 0.0;         ///< area of conv(Q) of A
  double area_b = 0.0;         ///< area of conv(Q) of B
  double differing_area = 0.0; ///< area of A's cells that are not cells of B (same polygon)
  double differing_area_b = 0.0; ///< area of B's cells that are not cells of A
  int cells_a = 0, cells_b = 0, pieces_a = 0, pieces_b = 0, common_cells = 0;  ///< counts
  int pieces_added = 0;    ///< pieces of B (obstacles and bays) that no piece of A equals
  int pieces_removed = 0;  ///< pieces of A that no piece of B equals
  /// Polygons (obstacles, then bays, by index) whose pieces differ, or that only one side has.
  int polygons_changed = 0;
  /// The same decomposition and partition: every piece and every cell has its equal.
  bool identical() const {
    return pieces_added == 0 && pieces_removed == 0 && polygons_changed == 0 && common_cells == cells_a &&
           common_cells == cells_b;
  }
};

/// Compares two partitions piece by piece and cell by cell (a piece or cell is common when the
/// other side has one with the same vertices, to 1e-9·diameter, from any start) and, when `png` is not empty, writes an overlay picture: A in
/// red, B in blue, cells that differ tinted. @throws diffeomap::Error when the file cannot be written
PartitionDiff diff_partitions(const formats::Environment& env_a, const Partition& a,
                              const formats::Environment& env_b, const Partition& b, const std::string& png,
                              const std::string& label_a, const std::string& label_b);

/// Pixel comparison of two PNG files of the same size.
struct ImageDiff {
  bool same_size = false;     ///< false when the sizes differ (or a file is unreadable)
  int width = 0, height = 0;  ///< size of the first image
  double differing_fraction = 1.0;  ///< pixels whose largest channel difference exceeds the threshold
  int max_channel_difference = 255; ///< over all pixels, 0-255
};

/// Compares two PNG images pixel by pixel; writes a diff picture (differing pixels red over a
/// faded copy of `a`) to `diff_png` when it is not empty.
/// @param threshold channel difference (0-255) above which a pixel counts as differing
ImageDiff compare_png(const std::string& a, const std::string& b, int threshold, const std::string& diff_png);

}  // namespace diffeomap::mapcompiler
