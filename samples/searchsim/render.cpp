// cairo pictures of a run (see render.hpp).
#include "render.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <unistd.h>
#include <vector>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/sensor.hpp"
#include "diffeomap/text.hpp"

namespace searchsim {

namespace {

constexpr int kSize = 800;     // picture side, pixels
constexpr double kPad = 40.0;  // frame padding, pixels

/// Maps world coordinates of a box to pixels (y up).
struct View {
  Box2 box;
  double scale = 1.0;
  double ox = 0.0, oy = 0.0;
  explicit View(const Box2& b) : box(b) {
    const double w = b.extent().x(), h = b.extent().y();
    scale = (kSize - 2 * kPad) / std::max(w, h);
    ox = kPad + 0.5 * ((kSize - 2 * kPad) - scale * w);
    oy = kPad + 0.5 * ((kSize - 2 * kPad) - scale * h);
  }
  double x(const Point2& p) const { return ox + scale * (p.x() - box.min.x()); }
  double y(const Point2& p) const { return kSize - (oy + scale * (p.y() - box.min.y())); }
};

const double kColors[][3] = {{0.12, 0.47, 0.71}, {1.0, 0.5, 0.05}, {0.17, 0.63, 0.17}, {0.84, 0.15, 0.16},
                             {0.58, 0.4, 0.74},  {0.55, 0.34, 0.29}, {0.89, 0.47, 0.76}, {0.5, 0.5, 0.5},
                             {0.74, 0.74, 0.13}, {0.09, 0.75, 0.81}};

void color(cairo_t* cr, int i, double a = 1.0) {
  const auto c = uav_rgb(i);
  cairo_set_source_rgba(cr, c[0], c[1], c[2], a);
}

void ring_path(cairo_t* cr, const View& v, const Ring& r) {
  for (size_t i = 0; i < r.size(); ++i) {
    if (i == 0) cairo_move_to(cr, v.x(r[i]), v.y(r[i]));
    else cairo_line_to(cr, v.x(r[i]), v.y(r[i]));
  }
  cairo_close_path(cr);
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size = 14.0) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, s.c_str());
}

void cross(cairo_t* cr, double x, double y, double r) {
  cairo_move_to(cr, x - r, y - r);
  cairo_line_to(cr, x + r, y + r);
  cairo_move_to(cr, x - r, y + r);
  cairo_line_to(cr, x + r, y - r);
  cairo_stroke(cr);
}

/// A new white canvas of side_px² pixels, drawn on in kSize² units (scaled); the caller writes it
/// with finish() or reads its pixels with rgb().
struct Canvas {
  cairo_surface_t* surface;
  cairo_t* cr;
  int side_px;
  explicit Canvas(int side = kSize) : side_px(side) {
    surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, side, side);
    cr = cairo_create(surface);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_scale(cr, double(side) / kSize, double(side) / kSize);
  }
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;
  /// The pixels as RGB triples, row-major from the top (the canvas is opaque).
  void rgb(std::vector<std::uint8_t>& out) {
    cairo_surface_flush(surface);
    const unsigned char* data = cairo_image_surface_get_data(surface);
    const int stride = cairo_image_surface_get_stride(surface);
    out.resize(size_t(side_px) * side_px * 3);
    for (int y = 0; y < side_px; ++y) {
      const auto* row = reinterpret_cast<const std::uint32_t*>(data + size_t(y) * stride);
      for (int x = 0; x < side_px; ++x) {
        const std::uint32_t argb = row[x];  // native-endian 0xAARRGGBB
        std::uint8_t* o = &out[(size_t(y) * side_px + x) * 3];
        o[0] = (argb >> 16) & 0xff;
        o[1] = (argb >> 8) & 0xff;
        o[2] = argb & 0xff;
      }
    }
  }
  ~Canvas() {
    cairo_destroy(cr);
    cairo_surface_destroy(surface);
  }
  void finish(const std::string& png) {
    namespace fs = std::filesystem;
    cairo_surface_flush(surface);
    const std::string tmp = png + ".tmp" + std::to_string(::getpid()) + ".png";
    if (cairo_surface_write_to_png(surface, tmp.c_str()) != CAIRO_STATUS_SUCCESS) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw diffeomap::Error(png + ": cannot write PNG");
    }
    std::error_code ec;
    fs::rename(tmp, png, ec);
    if (ec) {
      fs::remove(tmp, ec);
      throw diffeomap::Error(png + ": cannot rename temporary file into place");
    }
  }
};

size_t step_at(const Trace& tr, double t_s) {
  size_t k = 0;
  while (k + 1 < tr.t_s.size() && tr.t_s[k + 1] <= t_s + 1e-9) ++k;
  return k;
}

void draw_obstacles(cairo_t* cr, const View& v, const FreeSpace& free) {
  cairo_set_line_width(cr, 2.0);
  ring_path(cr, v, free.region());
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_stroke(cr);
  for (const Ring& o : free.obstacles()) {
    ring_path(cr, v, o);
    cairo_set_source_rgb(cr, 0.55, 0.55, 0.55);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_stroke(cr);
  }
}

/// Targets (x: true position, green when found by `t_s`) and means (small circles).
/// @param found_time_s per target, NaN while not found
void draw_targets(cairo_t* cr, const View& v, const GroundTruth& truth, const std::vector<double>& found_time_s,
                  double t_s, const std::function<std::optional<Point2>(const Point2&)>& f) {
  cairo_set_line_width(cr, 1.0);
  for (const Point2& m : truth.means)
    if (auto q = f(m)) {
      cairo_arc(cr, v.x(*q), v.y(*q), 5, 0, 2 * diffeomap::kPi);
      cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
      cairo_stroke(cr);
    }
  cairo_set_line_width(cr, 3.0);
  for (size_t k = 0; k < truth.targets.size(); ++k) {
    auto q = f(truth.targets[k]);
    if (!q) continue;
    const double ft = k < found_time_s.size() ? found_time_s[k] : std::nan("");
    if (!std::isnan(ft) && ft <= t_s + 1e-9) cairo_set_source_rgb(cr, 0.0, 0.7, 0.0);
    else cairo_set_source_rgb(cr, 0.85, 0.0, 0.0);
    cross(cr, v.x(*q), v.y(*q), 7);
  }
}

/// The paths flown up to `t_s` (the trace's steps), a dot at each start, an arrow at each UAV.
void draw_paths(cairo_t* cr, const View& v, const Trace& tr, double t_s,
                const std::function<std::optional<Point2>(const Point2&)>& f) {
  const size_t last = step_at(tr, t_s);
  const size_t uavs = tr.poses.front().size();
  for (size_t i = 0; i < uavs; ++i) {
    cairo_set_line_width(cr, 1.6);
    color(cr, static_cast<int>(i), 0.9);
    bool open = false;
    for (size_t k = 0; k <= last; ++k) {
      const auto q = f(tr.poses[k][i].position);
      if (!q) {
        open = false;
        continue;
      }
      if (!open) cairo_move_to(cr, v.x(*q), v.y(*q));
      else cairo_line_to(cr, v.x(*q), v.y(*q));
      open = true;
    }
    cairo_stroke(cr);
    if (auto q0 = f(tr.poses[0][i].position)) {
      color(cr, static_cast<int>(i));
      cairo_arc(cr, v.x(*q0), v.y(*q0), 4, 0, 2 * diffeomap::kPi);
      cairo_fill(cr);
    }
    if (auto q = f(tr.poses[last][i].position)) {
      const double h = tr.poses[last][i].heading_rad;
      const double x = v.x(*q), y = v.y(*q);
      color(cr, static_cast<int>(i));
      cairo_move_to(cr, x + 11 * std::cos(h), y - 11 * std::sin(h));
      cairo_line_to(cr, x + 6 * std::cos(h + 2.4), y - 6 * std::sin(h + 2.4));
      cairo_line_to(cr, x + 6 * std::cos(h - 2.4), y - 6 * std::sin(h - 2.4));
      cairo_close_path(cr);
      cairo_fill(cr);
    }
  }
}

std::string caption(const World& w, const RunResult& run, double t_s, const char* what) {
  const Trace& tr = *run.trace;
  const size_t k = step_at(tr, t_s);
  return diffeomap::printf_string("%s  %s  %s  seed %llu  t = %.0f s  found %d/%zu",
                                  w.scenario.name.c_str(), to_string(run.algorithm), what,
                                  static_cast<unsigned long long>(run.seed), tr.t_s[k], tr.found[k],
                                  run.truth.targets.size());
}

/// Viridis-like colour ramp for v in [0, 1].
void ramp(double v, double& r, double& g, double& b) {
  static const double c[5][3] = {{0.27, 0.0, 0.33}, {0.23, 0.32, 0.55}, {0.13, 0.57, 0.55},
                                 {0.37, 0.79, 0.38}, {0.99, 0.91, 0.14}};
  v = std::clamp(v, 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(v));
  const double f = v - i;
  r = c[i][0] + f * (c[i + 1][0] - c[i][0]);
  g = c[i][1] + f * (c[i + 1][1] - c[i][1]);
  b = c[i][2] + f * (c[i + 1][2] - c[i][2]);
}

/// The probability map (colour ramp scaled to its maximum, obstacle cells grey) with the obstacles
/// outlined in white. @return the maximum the ramp is scaled to
double draw_probability_cells(cairo_t* cr, const View& v, const World& world, const std::vector<double>& tp) {
  const auto& g = world.grid;
  double vmax = 1e-12;
  for (double p : tp) vmax = std::max(vmax, p);
  // Each cell reaches one device pixel into the next one drawn, so that antialiased edges leave
  // no lighter seams at any canvas scale.
  double overlap = 1.0, unused = 0.0;
  cairo_device_to_user_distance(cr, &overlap, &unused);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const int idx = g.index(i, j);
      double r, gg, b;
      if (world.blocked[idx]) {
        r = gg = b = 0.55;
      } else {
        ramp(tp[idx] / vmax, r, gg, b);
      }
      cairo_set_source_rgb(cr, r, gg, b);
      const Point2 lo = g.origin + Vector2(i * g.dx, j * g.dy);
      cairo_rectangle(cr, v.x(lo), v.y(lo) - v.scale * g.dy, v.scale * g.dx + overlap, v.scale * g.dy + overlap);
      cairo_fill(cr);
    }
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_set_line_width(cr, 1.0);
  for (const Ring& o : world.free.obstacles()) {
    ring_path(cr, v, o);
    cairo_stroke(cr);
  }
  return vmax;
}

/// Each UAV as a dot in its colour ringed in white.
void draw_uav_dots(cairo_t* cr, const View& v, const std::vector<Pose2>& poses) {
  for (size_t i = 0; i < poses.size(); ++i) {
    const Point2& p = poses[i].position;
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_arc(cr, v.x(p), v.y(p), 5, 0, 2 * diffeomap::kPi);
    cairo_fill(cr);
    color(cr, static_cast<int>(i));
    cairo_arc(cr, v.x(p), v.y(p), 3.5, 0, 2 * diffeomap::kPi);
    cairo_fill(cr);
  }
}

}  // namespace

std::array<double, 3> uav_rgb(int i) {
  const double* c = kColors[((i % 10) + 10) % 10];
  return {c[0], c[1], c[2]};
}

void draw_trajectories(const World& world, const RunResult& run, double t_s, const std::string& png) {
  DIFFEOMAP_ASSERT(run.trace.has_value(), "pictures need a trace");
  Canvas c;
  View v(world.free.bbox());
  auto id = [](const Point2& p) -> std::optional<Point2> { return p; };
  draw_obstacles(c.cr, v, world.free);
  draw_paths(c.cr, v, *run.trace, t_s, id);
  draw_targets(c.cr, v, run.truth, run.metrics.found_time_s, t_s, id);
  text(c.cr, 10, 22, caption(world, run, t_s, "original domain"));
  c.finish(png);
}

void draw_transformed(const World& world, const RunResult& run, double t_s, const std::string& png) {
  DIFFEOMAP_ASSERT(run.trace.has_value(), "pictures need a trace");
  Canvas c;
  const Box2 box = world.map->image_box();
  View v(box);
  auto phi = [&](const Point2& p) { return world.map->phi(p); };
  cairo_set_line_width(c.cr, 2.0);
  cairo_set_source_rgb(c.cr, 0, 0, 0);
  cairo_rectangle(c.cr, v.x(box.min), v.y(box.max), v.scale * box.extent().x(), v.scale * box.extent().y());
  cairo_stroke(c.cr);
  // Images of the obstacle boundaries (sampled just outside them): the collapsed slits and points.
  const double off = 1e-3 * world.free.diameter();
  cairo_set_source_rgb(c.cr, 0.35, 0.35, 0.35);
  for (const Ring& o : world.free.obstacles()) {
    for (size_t e = 0; e < o.size(); ++e) {
      const Point2 a = o[e], b = o[(e + 1) % o.size()];
      const Vector2 d = (b - a).normalized();
      const Vector2 n(d.y(), -d.x());  // outward for CCW
      for (int s = 0; s <= 40; ++s) {
        const Point2 p = a + (b - a) * (s / 40.0) + off * n;
        if (auto q = phi(p)) {
          cairo_arc(c.cr, v.x(*q), v.y(*q), 1.6, 0, 2 * diffeomap::kPi);
          cairo_fill(c.cr);
        }
      }
    }
  }
  draw_paths(c.cr, v, *run.trace, t_s, phi);
  draw_targets(c.cr, v, run.truth, run.metrics.found_time_s, t_s, phi);
  text(c.cr, 10, 22, caption(world, run, t_s, "transformed domain"));
  c.finish(png);
}

void draw_probability(const World& world, const RunResult& run, size_t k, const std::string& png) {
  DIFFEOMAP_ASSERT(run.trace.has_value() && k < run.trace->snapshots.size(), "no such snapshot");
  const Trace& tr = *run.trace;
  const auto& tp = tr.snapshots[k];
  Canvas c;
  View v(world.free.bbox());
  const double vmax = draw_probability_cells(c.cr, v, world, tp);
  draw_uav_dots(c.cr, v, tr.poses[step_at(tr, tr.snapshot_t_s[k])]);
  text(
      c.cr, 10, 22,
      caption(world, run, tr.snapshot_t_s[k], "") +
          diffeomap::printf_string("  probability map (max over UAVs), colour scale 0..%.3f", vmax),
      12.5);
  c.finish(png);
}

void draw_found_vs_time(const std::vector<Curve>& curves, int targets, const std::string& title,
                        const std::string& png) {
  Canvas c;
  double tmax = 1.0;
  for (const Curve& cv : curves)
    if (!cv.t_s.empty()) tmax = std::max(tmax, cv.t_s.back());
  const double x0 = 70, x1 = kSize - 30, y0 = kSize - 60, y1 = 40 + 20.0 * std::max<size_t>(1, curves.size());
  auto X = [&](double t) { return x0 + (x1 - x0) * t / tmax; };
  auto Y = [&](double f) { return y0 + (y1 - y0) * f / std::max(1, targets); };
  cairo_set_source_rgb(c.cr, 0, 0, 0);
  cairo_set_line_width(c.cr, 1.5);
  cairo_move_to(c.cr, x0, y1);
  cairo_line_to(c.cr, x0, y0);
  cairo_line_to(c.cr, x1, y0);
  cairo_stroke(c.cr);
  cairo_set_line_width(c.cr, 0.5);
  const int ystep = targets > 10 ? 5 : 1;
  for (int f = 0; f <= targets; f += ystep) {
    cairo_set_source_rgb(c.cr, 0.85, 0.85, 0.85);
    cairo_move_to(c.cr, x0, Y(f));
    cairo_line_to(c.cr, x1, Y(f));
    cairo_stroke(c.cr);
    text(c.cr, x0 - 30, Y(f) + 5, std::to_string(f), 12);
  }
  const double tstep = tmax > 400 ? 100 : tmax > 100 ? 50 : 10;
  for (double t = 0; t <= tmax + 1e-9; t += tstep) text(c.cr, X(t) - 10, y0 + 20, std::to_string(int(t)), 12);
  text(c.cr, (x0 + x1) / 2 - 30, y0 + 45, "time (s)");
  cairo_save(c.cr);
  cairo_move_to(c.cr, 22, (y0 + y1) / 2 + 50);
  cairo_rotate(c.cr, -diffeomap::kPi / 2);
  cairo_set_source_rgb(c.cr, 0, 0, 0);
  cairo_set_font_size(c.cr, 14);
  cairo_show_text(c.cr, "targets found");
  cairo_restore(c.cr);
  text(c.cr, 10, 30, title);
  for (size_t i = 0; i < curves.size(); ++i) {
    const Curve& cv = curves[i];
    color(c.cr, static_cast<int>(i));
    cairo_set_line_width(c.cr, 2.5);
    for (size_t k = 0; k < cv.t_s.size(); ++k) {
      if (k == 0) cairo_move_to(c.cr, X(cv.t_s[k]), Y(cv.found[k]));
      else cairo_line_to(c.cr, X(cv.t_s[k]), Y(cv.found[k]));
    }
    cairo_stroke(c.cr);
    // Legend above the plot area, right-aligned: it never hides a curve.
    color(c.cr, static_cast<int>(i));
    cairo_rectangle(c.cr, x1 - 200, 42 + 20 * i - 6, 16, 4);
    cairo_fill(c.cr);
    text(c.cr, x1 - 178, 42 + 20 * i, cv.label, 13);
  }
  c.finish(png);
}

FrameRenderer::FrameRenderer(const World& world, int side_px) : world_(world), side_px_(side_px) {
  DIFFEOMAP_ASSERT(side_px > 0, "frame side must be positive");
}

const std::vector<std::uint8_t>& FrameRenderer::render(const FrameState& f) {
  Canvas c(side_px_);
  View v(world_.free.bbox());
  draw_probability_cells(c.cr, v, world_, f.probability);
  cairo_set_source_rgb(c.cr, 1, 1, 1);
  cairo_set_line_width(c.cr, 2.0);
  ring_path(c.cr, v, world_.free.region());
  cairo_stroke(c.cr);
  auto id = [](const Point2& p) -> std::optional<Point2> { return p; };
  if (f.trace && !f.trace->t_s.empty()) draw_paths(c.cr, v, *f.trace, f.t_s, id);
  // The fields of view (eq. 1's rectangle at each pose), translucent in the UAV's colour.
  for (size_t i = 0; i < f.poses.size(); ++i) {
    const Ring fov = diffeomap::runtime::fov_polygon(world_.fov, world_.sensor.orientation, f.poses[i].position,
                                                     f.poses[i].heading_rad);
    ring_path(c.cr, v, fov);
    color(c.cr, static_cast<int>(i), 0.35);
    cairo_fill_preserve(c.cr);
    color(c.cr, static_cast<int>(i));
    cairo_set_line_width(c.cr, 2.0);
    cairo_stroke(c.cr);
  }
  draw_uav_dots(c.cr, v, f.poses);
  draw_targets(c.cr, v, f.truth, f.metrics.found_time_s, f.t_s, id);
  // The time in the top-left corner, on a white box so that it reads over any colour.
  const std::string label = diffeomap::printf_string("t = %.0f s   found %d/%zu", f.t_s, f.metrics.found(),
                                                     f.truth.targets.size());
  cairo_set_source_rgba(c.cr, 1, 1, 1, 0.85);
  cairo_rectangle(c.cr, 0, 0, 24 + 17.0 * label.size(), 48);
  cairo_fill(c.cr);
  text(c.cr, 12, 34, label, 30.0);
  c.rgb(rgb_);
  return rgb_;
}

}  // namespace searchsim
