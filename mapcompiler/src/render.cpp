// Pictures of environments and partitions with cairo (SVG, PNG). No CGAL here.
#include "diffeomap/mapcompiler/render.hpp"

#include <cairo-svg.h>
#include <cairo.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"

namespace diffeomap::mapcompiler {
namespace {

struct Rgb {
  double r, g, b;
};

// Situation tints: 0 (no obstacle) .. 6
const Rgb kSituation[7] = {{0.97, 0.97, 0.97}, {0.80, 0.90, 1.00}, {0.82, 0.96, 0.82}, {1.00, 0.93, 0.75},
                           {0.97, 0.82, 0.90}, {0.86, 0.82, 0.98}, {1.00, 0.85, 0.80}};
const Rgb kGreen{0.0, 0.62, 0.0};
const Rgb kObstacle{0.55, 0.55, 0.58};
const Rgb kBay{0.72, 0.72, 0.74};

void set(cairo_t* cr, const Rgb& c, double alpha = 1.0) { cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha); }

void ring_path(cairo_t* cr, const View& v, const Ring& r) {
  if (r.empty()) return;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Point2 p = v.to_pixel(r[i]);
    if (i == 0)
      cairo_move_to(cr, p.x(), p.y());
    else
      cairo_line_to(cr, p.x(), p.y());
  }
  cairo_close_path(cr);
}

void segment_path(cairo_t* cr, const View& v, const Segment2& s) {
  const Point2 a = v.to_pixel(s.a), b = v.to_pixel(s.b);
  cairo_move_to(cr, a.x(), a.y());
  cairo_line_to(cr, b.x(), b.y());
}

Point2 centroid(const Ring& r) {
  double a = 0, cx = 0, cy = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Point2& p = r[i];
    const Point2& q = r[(i + 1) % r.size()];
    const double w = p.x() * q.y() - q.x() * p.y();
    a += w;
    cx += (p.x() + q.x()) * w;
    cy += (p.y() + q.y()) * w;
  }
  if (std::abs(a) < 1e-300) return r.empty() ? Point2(0, 0) : r[0];
  return Point2(cx / (3 * a), cy / (3 * a));
}

std::string fmt_len(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

/// Writes via a temporary file beside `path`, then renames.
template <class Writer>
void write_atomically(const std::string& path, Writer write) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  fs::path tmp = target;
  tmp += ".tmp" + std::to_string(::getpid());
  std::string err;
  if (!write(tmp.string(), err)) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw Error(path + ": " + err);
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(path + ": cannot rename temporary file into place");
  }
}

std::string extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

/// Draws with `draw(cr)` onto an SVG or PNG surface of the given size and writes it atomically.
template <class Draw>
void draw_to_file(const std::string& path, int width, int height, Draw draw) {
  const std::string ext = extension(path);
  if (ext != ".png" && ext != ".svg") throw Error(path + ": unknown picture format (use .svg or .png)");
  write_atomically(path, [&](const std::string& tmp, std::string& err) {
    cairo_surface_t* surface = ext == ".svg" ? cairo_svg_surface_create(tmp.c_str(), width, height)
                                             : cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height);
    if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
      err = "cannot create picture: " + std::string(cairo_status_to_string(cairo_surface_status(surface)));
      cairo_surface_destroy(surface);
      return false;
    }
    cairo_t* cr = cairo_create(surface);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    draw(cr);
    cairo_destroy(cr);
    cairo_status_t st = CAIRO_STATUS_SUCCESS;
    if (ext == ".png") st = cairo_surface_write_to_png(surface, tmp.c_str());
    cairo_surface_finish(surface);
    if (st == CAIRO_STATUS_SUCCESS) st = cairo_surface_status(surface);
    cairo_surface_destroy(surface);
    if (st != CAIRO_STATUS_SUCCESS) {
      err = "cannot write picture: " + std::string(cairo_status_to_string(st));
      return false;
    }
    return true;
  });
}

double diameter(const Ring& r) {
  double d = 0;
  for (const auto& p : r)
    for (const auto& q : r) d = std::max(d, (p - q).norm());
  return d;
}

}  // namespace

void draw_picture(const std::string& path, int width, int height,
                  const std::function<void(cairo_t*)>& draw) {
  draw_to_file(path, width, height, draw);
}

unsigned parse_layers(const std::string& list) {
  static const std::map<std::string, unsigned> names = {
      {"region", layer_region},       {"obstacles", layer_obstacles}, {"pieces", layer_pieces},
      {"cells", layer_cells},         {"situations", layer_situations}, {"legend", layer_legend},
      {"scale", layer_scale},         {"all", layer_all},             {"notext", layer_no_text}};
  unsigned out = 0;
  std::stringstream s(list);
  std::string item;
  while (std::getline(s, item, ',')) {
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    if (item.empty()) continue;
    const auto it = names.find(item);
    if (it == names.end())
      throw Error("--layers: unknown layer '" + item +
                  "' (expected region, obstacles, pieces, cells, situations, legend, scale, all, notext)");
    out |= it->second;
  }
  if (!out) throw Error("--layers: no layer given");
  return out;
}

View fit_view(const Box2& world, int width, int height, double margin) {
  View v;
  v.width = width;
  v.height = height;
  v.margin = margin;
  const Vector2 e = world.extent();
  const double sx = (width - 2 * margin) / std::max(e.x(), 1e-300);
  const double sy = (height - 2 * margin) / std::max(e.y(), 1e-300);
  v.scale = std::min(sx, sy);
  // centre the world in the picture
  v.world_min = world.min - Point2((width - 2 * margin) / v.scale - e.x(), (height - 2 * margin) / v.scale - e.y()) / 2;
  return v;
}

Box2 region_box(const formats::Environment& env) { return bounding_box(env.region); }

void draw_partition(cairo_t* cr, const View& view, const formats::Environment& env, const Partition& part,
                    unsigned layers) {
  cairo_save(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  const double lw = std::max(1.0, view.width / 600.0);
  if (layers & layer_region) {
    ring_path(cr, view, env.region);
    cairo_set_source_rgb(cr, 0.995, 0.995, 0.995);
    cairo_fill(cr);
  }
  if (layers & layer_cells) {
    for (const auto& c : part.cells) {
      ring_path(cr, view, c.ring);
      set(cr, kSituation[situation_number(c.situation)]);
      cairo_fill(cr);
    }
  }
  if (layers & layer_obstacles) {
    for (const auto& ob : env.obstacles) {
      ring_path(cr, view, ob.ring);
      set(cr, kObstacle);
      cairo_fill(cr);
    }
    for (const auto& bay : part.bays) {
      ring_path(cr, view, bay);
      set(cr, kBay);
      cairo_fill(cr);
    }
  }
  if (layers & layer_cells) {
    cairo_set_line_width(cr, lw);
    cairo_set_source_rgb(cr, 0, 0, 0);
    for (const auto& s : part.dividing_lines) segment_path(cr, view, s);
    cairo_stroke(cr);
  }
  if (layers & layer_pieces) {
    cairo_set_line_width(cr, 1.5 * lw);
    set(cr, kGreen);
    for (const auto& d : part.obstacles)
      for (const auto& s : d.decomposing_lines) segment_path(cr, view, s);
    for (const auto& d : part.bay_pieces)
      for (const auto& s : d.decomposing_lines) segment_path(cr, view, s);
    cairo_stroke(cr);
  }
  if (layers & layer_obstacles) {
    cairo_set_line_width(cr, lw);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.22);
    for (const auto& ob : env.obstacles) ring_path(cr, view, ob.ring);
    cairo_stroke(cr);
  }
  if (layers & layer_region) {
    cairo_set_line_width(cr, 2 * lw);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.4);
    ring_path(cr, view, env.region);
    cairo_stroke(cr);
    if (!part.bays.empty()) {
      const double dash[] = {6 * lw, 4 * lw};
      cairo_set_dash(cr, dash, 2, 0);
      cairo_set_line_width(cr, lw);
      ring_path(cr, view, part.hull);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0);
    }
  }
  if (layers & layer_situations) {
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    const double base = std::max(9.0, view.width / 70.0);
    for (const auto& c : part.cells) {
      // label in the free part: the centroid of the cell, moved off the piece towards the cell's
      // centroid-to-piece direction if needed (simple: centroid of the cell)
      Point2 at = centroid(c.ring);
      if (c.piece) {
        const Ring& piece = c.piece->bay ? part.bay_pieces[c.piece->polygon].pieces[c.piece->piece]
                                         : part.obstacles[c.piece->polygon].pieces[c.piece->piece];
        const Point2 pc = centroid(piece);
        at = pc;  // on the piece: readable against the grey
      }
      const int number = situation_number(c.situation);
      const std::string text = number ? "S" + std::to_string(number) : "0";
      const double size = number ? base : base * 0.8;
      cairo_set_font_size(cr, size);
      cairo_text_extents_t ext;
      cairo_text_extents(cr, text.c_str(), &ext);
      const Point2 p = view.to_pixel(at);
      cairo_move_to(cr, p.x() - ext.width / 2 - ext.x_bearing, p.y() + ext.height / 2);
      if (number)
        cairo_set_source_rgb(cr, 0.05, 0.05, 0.3);
      else
        cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
      cairo_show_text(cr, text.c_str());
    }
  }
  cairo_restore(cr);
}

void draw_scale_bar(cairo_t* cr, const View& view, const std::string& units) {
  const double target = 0.2 * (view.width - 2 * view.margin) / view.scale;
  const double p10 = std::pow(10.0, std::floor(std::log10(target)));
  double len = p10;
  for (double m : {1.0, 2.0, 5.0})
    if (m * p10 <= target) len = m * p10;
  const double px = len * view.scale;
  const double x0 = view.margin, y0 = view.height - view.margin / 2.5;
  cairo_save(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 2);
  cairo_move_to(cr, x0, y0 - 4);
  cairo_line_to(cr, x0, y0);
  cairo_line_to(cr, x0 + px, y0);
  cairo_line_to(cr, x0 + px, y0 - 4);
  cairo_stroke(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, std::max(9.0, view.width / 80.0));
  cairo_move_to(cr, x0 + px + 6, y0 + 2);
  cairo_show_text(cr, (fmt_len(len) + " " + units).c_str());
  cairo_restore(cr);
}

namespace {

/// One row of the partition legend.
struct LegendItem {
  bool line;  ///< a line sample (else a filled swatch)
  Rgb color;
  std::string text;
};

std::vector<LegendItem> legend_items() {
  std::vector<LegendItem> items = {{false, kObstacle, "obstacle / bay"},
                                   {true, kGreen, "decomposing line"},
                                   {true, {0, 0, 0}, "dividing line"}};
  const char* names[7] = {"0: no obstacle", "S1: no common edge", "S2: one common edge", "S3: two parallel",
                          "S4: two meeting", "S5: three", "S6: four or more"};
  for (int s = 0; s < 7; ++s) items.push_back({false, kSituation[s], names[s]});
  return items;
}

/// The legend's font size (px) for a picture `width_px` wide.
double legend_font_px(double width_px) { return std::max(9.0, width_px / 85.0); }

/// Width (px) of the legend box at font size `fs`: swatch, gaps and the widest text as cairo sets
/// it, so that no text runs past the box (or the picture's right edge).
double legend_width(double fs, const std::vector<std::string>& extra) {
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1);
  cairo_t* cr = cairo_create(s);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, fs);
  auto advance = [&](const std::string& text) {
    cairo_text_extents_t ext;
    cairo_text_extents(cr, text.c_str(), &ext);
    return ext.x_advance;
  };
  double item_text = 0.0, extra_text = 0.0;
  for (const auto& it : legend_items()) item_text = std::max(item_text, advance(it.text));
  for (const auto& t : extra) extra_text = std::max(extra_text, advance(t));
  cairo_destroy(cr);
  cairo_surface_destroy(s);
  // swatch at 6 .. 6 + 1.6 fs, text from 12 + 1.6 fs; extra lines from 6; 8 px to the right
  return std::max({fs * 13, 12 + fs * 1.6 + item_text + 8, 6 + extra_text + 8});
}

}  // namespace

void draw_legend(cairo_t* cr, const View& view, const std::vector<std::string>& extra) {
  const double fs = legend_font_px(view.width);
  const double row = fs * 1.5;
  const std::vector<LegendItem> items = legend_items();
  const double w = legend_width(fs, extra);
  const double h = row * (items.size() + extra.size()) + fs;
  const double x0 = view.width - w - 6, y0 = 6;
  cairo_save(cr);
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, fs);
  double y = y0 + fs;
  for (const auto& it : items) {
    if (!it.line) {
      cairo_rectangle(cr, x0 + 6, y - fs * 0.75, fs * 1.6, fs * 0.9);
      set(cr, it.color);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
      cairo_stroke(cr);
    } else {
      cairo_set_line_width(cr, 2);
      set(cr, it.color);
      cairo_move_to(cr, x0 + 6, y - fs * 0.3);
      cairo_line_to(cr, x0 + 6 + fs * 1.6, y - fs * 0.3);
      cairo_stroke(cr);
      cairo_set_line_width(cr, 1);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, x0 + 12 + fs * 1.6, y);
    cairo_show_text(cr, it.text.c_str());
    y += row;
  }
  for (const auto& t : extra) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, x0 + 6, y);
    cairo_show_text(cr, t.c_str());
    y += row;
  }
  cairo_restore(cr);
}

void render_partition(const std::string& path, const formats::Environment& env, const Partition& part,
                      const RenderOptions& o) {
  const bool text = o.layers & (layer_situations | layer_legend | layer_scale);
  const double margin = text ? o.width / 14.0 : o.width / 40.0;
  // the legend gets a column of its own on the right
  const int legend_w =
      (o.layers & layer_legend) ? static_cast<int>(std::ceil(legend_width(legend_font_px(o.width), {}) + 12)) : 0;
  View view = fit_view(region_box(env), o.width - legend_w, o.height, margin);
  const double line_scale = o.width;  // keep line widths and fonts tied to the picture size
  view.width = static_cast<int>(line_scale);
  draw_to_file(path, o.width, o.height, [&](cairo_t* cr) {
    draw_partition(cr, view, env, part, o.layers);
    if (o.layers & layer_scale) draw_scale_bar(cr, view, formats::to_string(env.units));
    if (o.layers & layer_legend) draw_legend(cr, view);
    if (!o.title.empty() && text) {
      cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
      cairo_set_font_size(cr, std::max(10.0, o.width / 60.0));
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_move_to(cr, view.margin, view.margin / 2);
      cairo_show_text(cr, o.title.c_str());
    }
  });
}

namespace {
/// The counts of diff_partitions; `matched_a` / `matched_b` flag the cells the other side shares.
PartitionDiff compare_partitions(const Partition& a, const Partition& b, std::vector<char>& matched_a,
                                 std::vector<char>& matched_b) {
  PartitionDiff d;
  d.area_a = signed_area(a.hull);
  d.area_b = signed_area(b.hull);
  d.cells_a = static_cast<int>(a.cells.size());
  d.cells_b = static_cast<int>(b.cells.size());
  for (const auto& o : a.obstacles) d.pieces_a += static_cast<int>(o.pieces.size());
  for (const auto& o : a.bay_pieces) d.pieces_a += static_cast<int>(o.pieces.size());
  for (const auto& o : b.obstacles) d.pieces_b += static_cast<int>(o.pieces.size());
  for (const auto& o : b.bay_pieces) d.pieces_b += static_cast<int>(o.pieces.size());
  const double tol = 1e-9 * std::max(diameter(a.hull), diameter(b.hull));
  auto same = [tol](const Ring& x, const Ring& y) {
    if (x.size() != y.size() || x.empty()) return false;
    for (std::size_t s = 0; s < y.size(); ++s) {
      bool ok = true;
      for (std::size_t i = 0; i < x.size() && ok; ++i) ok = (x[i] - y[(i + s) % y.size()]).norm() <= tol;
      if (ok) return true;
    }
    return false;
  };
  // Pairs every ring of xs with an equal ring of ys, each used once; the flags say which were paired.
  auto pair_up = [&same](const auto& xs, const auto& ys, auto ring_of, std::vector<char>& paired_x,
                         std::vector<char>& paired_y) {
    paired_x.assign(xs.size(), 0);
    paired_y.assign(ys.size(), 0);
    int common = 0;
    for (std::size_t i = 0; i < xs.size(); ++i)
      for (std::size_t j = 0; j < ys.size(); ++j)
        if (!paired_y[j] && same(ring_of(xs[i]), ring_of(ys[j]))) {
          paired_x[i] = paired_y[j] = 1;
          ++common;
          break;
        }
    return common;
  };
  d.common_cells = pair_up(a.cells, b.cells, [](const Cell& c) -> const Ring& { return c.ring; }, matched_a, matched_b);
  // Pieces polygon by polygon: obstacles, then bays, by index.
  auto polygons_of = [](const Partition& p) {
    std::vector<const PolygonDecomposition*> out;
    for (const auto& o : p.obstacles) out.push_back(&o);
    for (const auto& o : p.bay_pieces) out.push_back(&o);
    return out;
  };
  const auto polys_a = polygons_of(a), polys_b = polygons_of(b);
  const auto identity = [](const Ring& r) -> const Ring& { return r; };
  for (std::size_t k = 0; k < std::max(polys_a.size(), polys_b.size()); ++k) {
    static const PolygonDecomposition kNone;
    const auto& pa = k < polys_a.size() ? polys_a[k]->pieces : kNone.pieces;
    const auto& pb = k < polys_b.size() ? polys_b[k]->pieces : kNone.pieces;
    std::vector<char> in_a, in_b;
    const int common = pair_up(pa, pb, identity, in_a, in_b);
    d.pieces_removed += static_cast<int>(pa.size()) - common;
    d.pieces_added += static_cast<int>(pb.size()) - common;
    if (common != static_cast<int>(pa.size()) || common != static_cast<int>(pb.size()) || k >= polys_a.size() ||
        k >= polys_b.size())
      ++d.polygons_changed;
  }
  for (std::size_t i = 0; i < a.cells.size(); ++i)
    if (!matched_a[i]) d.differing_area += signed_area(a.cells[i].ring);
  for (std::size_t j = 0; j < b.cells.size(); ++j)
    if (!matched_b[j]) d.differing_area_b += signed_area(b.cells[j].ring);
  return d;
}

/// diff_partitions' overlay picture: A in red, B in blue dashed, the cells only one side has tinted.
void draw_partition_diff(const std::string& png, const formats::Environment& env_a, const Partition& a,
                         const formats::Environment& env_b, const Partition& b, const std::vector<char>& matched_a,
                         const PartitionDiff& d, const std::string& label_a, const std::string& label_b) {

  Box2 box = region_box(env_a);
  const Box2 bb = region_box(env_b);
  box.min = box.min.cwiseMin(bb.min);
  box.max = box.max.cwiseMax(bb.max);
  const int W = 900, H = 900;
  const View view = fit_view(box, W, H, W / 14.0);
  draw_to_file(png, W, H, [&](cairo_t* cr) {
    const double lw = 1.5;
    // differing cells tinted
    for (std::size_t i = 0; i < a.cells.size(); ++i)
      if (!matched_a[i]) {
        ring_path(cr, view, a.cells[i].ring);
        cairo_set_source_rgba(cr, 1.0, 0.85, 0.2, 0.35);
        cairo_fill(cr);
      }
    for (const auto* env : {&env_a, &env_b}) {
      for (const auto& ob : env->obstacles) ring_path(cr, view, ob.ring);
      set(cr, kObstacle, 0.5);
      cairo_fill(cr);
    }
    auto lines = [&](const formats::Environment& env, const Partition& p, Rgb color, double dash) {
      cairo_set_line_width(cr, lw);
      set(cr, color, 0.85);
      if (dash > 0) {
        const double pattern[] = {dash, dash};
        cairo_set_dash(cr, pattern, 2, 0);
      }
      for (const auto& c : p.cells) ring_path(cr, view, c.ring);
      for (const auto& o : p.obstacles)
        for (const auto& s : o.decomposing_lines) segment_path(cr, view, s);
      for (const auto& o : p.bay_pieces)
        for (const auto& s : o.decomposing_lines) segment_path(cr, view, s);
      ring_path(cr, view, env.region);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0);
    };
    lines(env_a, a, {0.85, 0.1, 0.1}, 0);
    lines(env_b, b, {0.1, 0.2, 0.9}, 6);
    draw_scale_bar(cr, view, formats::to_string(env_a.units));
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 13);
    std::ostringstream s1, s2, s3;
    s1 << "A (red): " << label_a << " - " << d.cells_a << " cells, " << d.pieces_a << " pieces";
    s2 << "B (blue, dashed): " << label_b << " - " << d.cells_b << " cells, " << d.pieces_b << " pieces";
    s3.precision(4);
    s3 << "differing cells (yellow): area " << d.differing_area << " of " << d.area_a << "; common cells "
       << d.common_cells;
    double y = 18;
    for (const auto& t : {s1.str(), s2.str(), s3.str()}) {
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_move_to(cr, 10, y);
      cairo_show_text(cr, t.c_str());
      y += 17;
    }
  });
}
}  // namespace

PartitionDiff diff_partitions(const formats::Environment& env_a, const Partition& a, const formats::Environment& env_b,
                              const Partition& b, const std::string& png, const std::string& label_a,
                              const std::string& label_b) {
  std::vector<char> matched_a, matched_b;
  const PartitionDiff d = compare_partitions(a, b, matched_a, matched_b);
  if (!png.empty()) draw_partition_diff(png, env_a, a, env_b, b, matched_a, d, label_a, label_b);
  return d;
}

ImageDiff compare_png(const std::string& a, const std::string& b, int threshold, const std::string& diff_png) {
  ImageDiff out;
  cairo_surface_t* sa = cairo_image_surface_create_from_png(a.c_str());
  cairo_surface_t* sb = cairo_image_surface_create_from_png(b.c_str());
  auto cleanup = [&] {
    cairo_surface_destroy(sa);
    cairo_surface_destroy(sb);
  };
  if (cairo_surface_status(sa) != CAIRO_STATUS_SUCCESS || cairo_surface_status(sb) != CAIRO_STATUS_SUCCESS) {
    cleanup();
    return out;
  }
  // normalise both to ARGB32
  auto to_argb = [](cairo_surface_t* s) {
    const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
    cairo_surface_t* t = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
    cairo_t* cr = cairo_create(t);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_source_surface(cr, s, 0, 0);
    cairo_paint(cr);
    cairo_destroy(cr);
    cairo_surface_flush(t);
    return t;
  };
  cairo_surface_t* ta = to_argb(sa);
  cairo_surface_t* tb = to_argb(sb);
  cleanup();
  out.width = cairo_image_surface_get_width(ta);
  out.height = cairo_image_surface_get_height(ta);
  out.same_size = out.width == cairo_image_surface_get_width(tb) && out.height == cairo_image_surface_get_height(tb);
  if (!out.same_size) {
    cairo_surface_destroy(ta);
    cairo_surface_destroy(tb);
    return out;
  }
  const int stride = cairo_image_surface_get_stride(ta);
  const unsigned char* pa = cairo_image_surface_get_data(ta);
  const unsigned char* pb = cairo_image_surface_get_data(tb);
  cairo_surface_t* td = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, out.width, out.height);
  unsigned char* pd = cairo_image_surface_get_data(td);
  const int dstride = cairo_image_surface_get_stride(td);
  long differing = 0;
  out.max_channel_difference = 0;
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const unsigned char* ca = pa + y * stride + 4 * x;
      const unsigned char* cb = pb + y * stride + 4 * x;
      int m = 0;
      for (int k = 0; k < 4; ++k) m = std::max(m, std::abs(int(ca[k]) - int(cb[k])));
      out.max_channel_difference = std::max(out.max_channel_difference, m);
      unsigned char* cd = pd + y * dstride + 4 * x;
      if (m > threshold) {
        ++differing;
        cd[0] = 0; cd[1] = 0; cd[2] = 255; cd[3] = 255;  // BGRA: red
      } else {
        for (int k = 0; k < 3; ++k) cd[k] = static_cast<unsigned char>(255 - (255 - ca[k]) / 4);
        cd[3] = 255;
      }
    }
  cairo_surface_mark_dirty(td);
  out.differing_fraction = double(differing) / (double(out.width) * out.height);
  if (!diff_png.empty()) {
    write_atomically(diff_png, [&](const std::string& tmp, std::string& err) {
      if (cairo_surface_write_to_png(td, tmp.c_str()) != CAIRO_STATUS_SUCCESS) {
        err = "cannot write diff picture";
        return false;
      }
      return true;
    });
  }
  cairo_surface_destroy(ta);
  cairo_surface_destroy(tb);
  cairo_surface_destroy(td);
  return out;
}

}  // namespace diffeomap::mapcompiler
