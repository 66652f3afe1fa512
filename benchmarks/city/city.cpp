#include "city/city.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace city {
namespace {

using diffeomap::Point2;
using diffeomap::Ring;

/// Uniform in [lo, hi) from raw bits (std::uniform_real_distribution differs between libraries).
double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

/// Rounds to 1 m, so that every platform writes the same coordinates.
double round_to_metre(double km) { return std::round(km * 1000.0) / 1000.0; }

/// A w × h rectangle centred at the origin, or an L: the same rectangle with its upper right
/// corner cut (0.35-0.65 of each side), counter-clockwise.
Ring footprint(std::mt19937_64& rng, double w, double h, bool l_shape) {
  const double x = w / 2, y = h / 2;
  if (!l_shape) return {{-x, -y}, {x, -y}, {x, y}, {-x, y}};
  const double cx = x - w * uniform(rng, 0.35, 0.65), cy = y - h * uniform(rng, 0.35, 0.65);
  return {{-x, -y}, {x, -y}, {x, cy}, {cx, cy}, {cx, y}, {-x, y}};
}

/// A rotated rectangle or L that fits, with its margin, in the lattice cell [x0, x0+pitch] ×
/// [y0, y0+pitch].
Ring building_in_cell(std::mt19937_64& rng, double x0, double y0, double pitch) {
  const double gap = uniform(rng, kMinGapKm, std::min(kMaxGapKm, pitch / 2));
  const double box = pitch - gap;  // the side available to the building's bounding box
  const double aspect = uniform(rng, 1.0, 3.0);
  const double angle = uniform(rng, 0.0, M_PI);
  const bool l_shape = uniform(rng, 0.0, 1.0) < 0.4;
  const double c = std::abs(std::cos(angle)), s = std::abs(std::sin(angle));
  // w = aspect·h; the rotated bounding box is (w c + h s) × (w s + h c).
  const double extent = std::max(aspect * c + s, aspect * s + c);
  const double h = box * uniform(rng, 0.75, 1.0) / extent, w = aspect * h;
  const double half_x = (w * c + h * s) / 2, half_y = (w * s + h * c) / 2;
  const double slack_x = box / 2 - half_x, slack_y = box / 2 - half_y;
  const double cx = x0 + pitch / 2 + uniform(rng, -slack_x, slack_x);
  const double cy = y0 + pitch / 2 + uniform(rng, -slack_y, slack_y);
  Ring ring = footprint(rng, w, h, l_shape);
  const double ca = std::cos(angle), sa = std::sin(angle);
  for (Point2& p : ring)
    p = {round_to_metre(cx + ca * p.x() - sa * p.y()), round_to_metre(cy + sa * p.x() + ca * p.y())};
  return ring;
}

/// An axis-aligned block of the outer lattice ring that reaches beyond the region's edge on the
/// side(s) of the cell that lie on it.
Ring block_across_edge(std::mt19937_64& rng, double x0, double y0, double pitch) {
  const double gap = uniform(rng, kMinGapKm, std::min(kMaxGapKm, pitch / 2));
  double lo_x = x0 + gap / 2, hi_x = x0 + pitch - gap / 2;
  double lo_y = y0 + gap / 2, hi_y = y0 + pitch - gap / 2;
  const double beyond = pitch / 4;
  const double edge = 1e-9;  // a cell side within rounding of the region's edge lies on it
  if (x0 < edge) lo_x = -beyond;
  if (y0 < edge) lo_y = -beyond;
  if (x0 + pitch > kSideKm - edge) hi_x = kSideKm + beyond;
  if (y0 + pitch > kSideKm - edge) hi_y = kSideKm + beyond;
  const auto r = [](double v) { return round_to_metre(v); };
  return {{r(lo_x), r(lo_y)}, {r(hi_x), r(lo_y)}, {r(hi_x), r(hi_y)}, {r(lo_x), r(hi_y)}};
}

}  // namespace

std::string district_geojson(int buildings, std::uint64_t seed) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(buildings));
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(buildings))));
  const int rows = (buildings + columns - 1) / columns;
  const double pitch = kSideKm / std::max(columns, rows);
  diffeomap::formats::Environment env;
  env.units = diffeomap::formats::Units::km;
  env.region = {{0, 0}, {kSideKm, 0}, {kSideKm, kSideKm}, {0, kSideKm}};
  for (int b = 0; b < buildings; ++b) {
    const int i = b % columns, j = b / columns;
    const double x0 = i * pitch, y0 = j * pitch;
    const bool outer = i == 0 || j == 0 || i == columns - 1 || j == std::max(columns, rows) - 1;
    const bool across = outer && uniform(rng, 0.0, 1.0) < kTouchProbability;
    env.obstacles.push_back({across ? block_across_edge(rng, x0, y0, pitch) : building_in_cell(rng, x0, y0, pitch),
                             {}, "building " + std::to_string(b)});
  }
  return diffeomap::formats::to_geojson(env);
}

diffeomap::formats::RawEnvironment district(int buildings, std::uint64_t seed) {
  return diffeomap::formats::parse_environment(
      district_geojson(buildings, seed),
      "city-" + std::to_string(buildings) + "-seed" + std::to_string(seed) + ".geojson");
}

}  // namespace city
