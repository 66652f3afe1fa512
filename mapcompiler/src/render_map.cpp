// Pictures of a compiled map (Fig. 6 of the paper): F and conv(Q) \ K side by side, φ-warped
// grid lines, colour-matched sample points and a cond(Jφ) heat map. No CGAL here.
#include "diffeomap/mapcompiler/render_map.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/render.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"

namespace diffeomap::mapcompiler {
namespace {


void ring_path(cairo_t* cr, const View& v, const Ring& r) {
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Point2 p = v.to_pixel(r[i]);
    if (i == 0) cairo_move_to(cr, p.x(), p.y());
    else cairo_line_to(cr, p.x(), p.y());
  }
  cairo_close_path(cr);
}

void polyline(cairo_t* cr, const View& v, const std::vector<Point2>& pts) {
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Point2 p = v.to_pixel(pts[i]);
    if (i == 0) cairo_move_to(cr, p.x(), p.y());
    else cairo_line_to(cr, p.x(), p.y());
  }
}

/// HSV (h in [0,1)) to RGB, for position-coded point colours.
void hsv(cairo_t* cr, double h, double s, double v) {
  const double i = std::floor(h * 6.0), f = h * 6.0 - i;
  const double p = v * (1 - s), q = v * (1 - f * s), t = v * (1 - (1 - f) * s);
  double r = v, g = t, b = p;
  switch (static_cast<int>(i) % 6) {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  cairo_set_source_rgb(cr, r, g, b);
}

/// Heat colour for cond ≥ 1 on a log scale: 1 → pale yellow, ≥ saturation → dark red.
void heat(cairo_t* cr, double cond, double saturation) {
  const double t = std::clamp(std::log10(std::max(cond, 1.0)) / std::log10(saturation), 0.0, 1.0);
  cairo_set_source_rgb(cr, 1.0, 1.0 - 0.75 * t, 0.85 * (1.0 - t));
}

/// The panel frame: hull light grey, region white, obstacles (left only) grey.
void draw_domain(cairo_t* cr, const View& v, const formats::DmapFile& map, bool original) {
  ring_path(cr, v, map.hull);
  cairo_set_source_rgb(cr, original ? 0.85 : 0.98, original ? 0.85 : 0.98, original ? 0.87 : 0.98);
  cairo_fill(cr);
  if (original) {
    ring_path(cr, v, map.region);
    cairo_set_source_rgb(cr, 0.98, 0.98, 0.98);
    cairo_fill(cr);
  }
}

void draw_outlines(cairo_t* cr, const View& v, const formats::DmapFile& map, bool original) {
  cairo_set_line_width(cr, 1.5);
  if (original) {
    for (const auto& o : map.obstacles) {
      ring_path(cr, v, o);
      cairo_set_source_rgb(cr, 0.55, 0.55, 0.58);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
      cairo_stroke(cr);
    }
    ring_path(cr, v, map.region);
  } else {
    ring_path(cr, v, map.hull);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_stroke(cr);
  if (!original) {
    cairo_set_source_rgb(cr, 0.85, 0.0, 0.0);
    for (const auto& k : map.collapse_points) {
      const Point2 p = v.to_pixel(k);
      cairo_arc(cr, p.x(), p.y(), 4.0, 0, 2 * kPi);
      cairo_fill(cr);
    }
  }
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, s.c_str());
}

}  // namespace

unsigned parse_map_layers(const std::string& list) {
  unsigned out = 0;
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    if (name == "warp") out |= map_layer_warp;
    else if (name == "points") out |= map_layer_points;
    else if (name == "cond") out |= map_layer_cond;
    else if (name == "text") out |= map_layer_text;
    else if (name == "all") out |= map_layer_all;
    else if (name == "notext") out |= map_layer_all & ~map_layer_text;
    else if (!name.empty())
      throw Error("--layers: unknown map layer \"" + name +
                  "\" (warp, points, cond, text, all, notext)");
  }
  if (!out) throw Error("--layers: no layer given");
  return out;
}

void render_map(const std::string& path, const formats::DmapFile& map, const MapRenderOptions& o) {
  if (o.width < 64 || o.height < 32 || o.width > 20000 || o.height > 20000)
    throw Error("--width/--height: between 64x32 and 20000 pixels");
  if (o.grid_lines < 2 || o.point_side < 2 || o.cond_side < 2)
    throw Error("render: grid lines, point side and cond side must be at least 2");
  if (!(o.cond_saturation > 1.0)) throw Error("--cond-max: must be above 1");
  if (map.hull.size() < 3 || map.region.size() < 3) throw Error(path + ": map has no region");
  const MapEvaluator ev(map);
  const Box2 box_f = bounding_box(map.region);
  const Box2 box_q = bounding_box(map.hull);
  const int half = o.width / 2;
  const double top = (o.layers & map_layer_text) ? 40.0 : 0.0;
  const double margin = 24.0;
  // Two views of the same scale, each centred in its half of the picture.
  View left = fit_view(box_q, half, o.height - static_cast<int>(top), margin);
  // fit_view fitted a picture of height (height - top); drawing on the full height pushes the
  // panels down by the title band. The right panel is the left one moved by half the width.
  left.height = o.height;
  View right = left;
  right.world_min.x() -= half / left.scale;

  const WarpedGrid warp = (o.layers & map_layer_warp)
                              ? warped_grid(ev, o.grid_lines, 8 * o.grid_lines)
                              : WarpedGrid{};
  std::vector<double> cond;
  formats::GridSpec cg;
  if (o.layers & map_layer_cond) {
    cg.size = Size2(o.cond_side, o.cond_side);
    cg.spacing = (box_q.extent().array() / (o.cond_side - 1)).matrix();
    cg.origin = box_q.min;
    cond = cond_field(ev, cg);
  }

  draw_picture(path, o.width, o.height, [&](cairo_t* cr) {
    for (int side = 0; side < 2; ++side) {
      const bool original = side == 0;
      const View& v = original ? left : right;
      draw_domain(cr, v, map, original);
      if (original && (o.layers & map_layer_cond)) {
        // Cells centred on the grid nodes, coloured by cond(Jφ) at the node.
        const double w = cg.spacing.x() * v.scale + 0.5, h = cg.spacing.y() * v.scale + 0.5;
        for (int j = 0; j < cg.size.y(); ++j)
          for (int i = 0; i < cg.size.x(); ++i) {
            const double c = cond[cg.index(i, j)];
            if (!std::isfinite(c)) continue;
            const Point2 p = v.to_pixel(cg.node(i, j));
            heat(cr, c, o.cond_saturation);
            cairo_rectangle(cr, p.x() - w / 2, p.y() - h / 2, w, h);
            cairo_fill(cr);
          }
      }
      if (o.layers & map_layer_warp) {
        cairo_set_line_width(cr, 0.8);
        cairo_set_source_rgba(cr, 0.1, 0.3, 0.8, 0.8);
        for (const auto& line : original ? warp.original : warp.image) {
          polyline(cr, v, line);
          cairo_stroke(cr);
        }
      }
      draw_outlines(cr, v, map, original);
    }
    if (o.layers & map_layer_points) {
      const Vector2 e = box_f.extent();
      for (int j = 0; j < o.point_side; ++j)
        for (int i = 0; i < o.point_side; ++i) {
          const Point2 x = box_f.min + Vector2(e.x() * (i + 0.5) / o.point_side,
                                               e.y() * (j + 0.5) / o.point_side);
          const auto y = ev.phi(x, true);
          if (!y) continue;
          hsv(cr, (i + 0.5) / o.point_side, 0.35 + 0.65 * (j + 0.5) / o.point_side, 0.85);
          for (const auto& [v, p] : {std::pair{&left, x}, std::pair{&right, *y}}) {
            const Point2 q = v->to_pixel(p);
            cairo_arc(cr, q.x(), q.y(), 3.2, 0, 2 * kPi);
            cairo_fill(cr);
          }
        }
    }
    if (o.layers & map_layer_text) {
      text(cr, margin, 26, o.title.empty() ? "free space F (original)" : o.title, 16);
      text(cr, half + margin, 26, "conv(Q) \\ K (transformed by phi; red: collapse points)", 16);
      if (o.layers & map_layer_cond) {
        char top[32];
        std::snprintf(top, sizeof top, "%g+", o.cond_saturation);
        // room for the top label beyond the bar's end: "100+" fits the margin, longer ones shift it
        const double label_shift =
            16.0 * std::max(0.0, static_cast<double>(std::strlen(top)) - 4.0);
        const double x0 = o.width - margin - 200 - label_shift, y0 = o.height - 18;
        for (int k = 0; k < 200; ++k) {
          heat(cr, std::pow(o.cond_saturation, k / 199.0), o.cond_saturation);
          cairo_rectangle(cr, x0 + k, y0 - 10, 1.2, 10);
          cairo_fill(cr);
        }
        text(cr, x0 - 120, y0, "cond(J phi): 1", 12);
        text(cr, x0 + 204, y0, top, 12);
      }
    }
  });
}

}  // namespace diffeomap::mapcompiler
