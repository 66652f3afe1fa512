// The prediction step of the probability maps (see motion_model.hpp).
#include "diffeomap/runtime/motion_model.hpp"

#include <algorithm>
#include <cmath>

#include "diffeomap/error.hpp"

namespace diffeomap::runtime {

DriftDiffusion::DriftDiffusion(const CellGrid& grid, const MotionParams& params) : grid_(grid), params_(params) {
  DIFFEOMAP_ASSERT(std::isfinite(params.drift.x()) && std::isfinite(params.drift.y()), "drift must be finite");
  DIFFEOMAP_ASSERT(std::isfinite(params.diffusion) && params.diffusion >= 0.0, "diffusion must be finite and >= 0");
}

std::pair<long, long> DriftDiffusion::shift_at(double t_s) const {
  return {std::lround(params_.drift.x() * t_s / grid_.dx), std::lround(params_.drift.y() * t_s / grid_.dy)};
}

void DriftDiffusion::predict(std::vector<double>& mass, const std::vector<std::uint8_t>& closed, double t0_s,
                             double t1_s) const {
  DIFFEOMAP_ASSERT(mass.size() == static_cast<size_t>(grid_.cells()) && closed.size() == mass.size(),
                   "one mass and one closed flag per grid cell");
  DIFFEOMAP_ASSERT(t1_s >= t0_s, "the prediction runs forward in time");
  // The shifts owed since t0: differences of the rounded total, so no step loses a fraction.
  const auto [i0, j0] = shift_at(t0_s);
  const auto [i1, j1] = shift_at(t1_s);
  for (long k = i0; k != i1; k += (i1 > i0 ? 1 : -1)) shift(mass, closed, i1 > i0 ? 1 : -1, 0);
  for (long k = j0; k != j1; k += (j1 > j0 ? 1 : -1)) shift(mass, closed, 0, j1 > j0 ? 1 : -1);
  if (params_.diffusion > 0.0) diffuse(mass, closed, t1_s - t0_s);
}

void DriftDiffusion::shift(std::vector<double>& mass, const std::vector<std::uint8_t>& closed, int di, int dj) const {
  std::vector<double> out(mass.size(), 0.0);
  for (int j = 0; j < grid_.ny; ++j)
    for (int i = 0; i < grid_.nx; ++i) {
      const int c = grid_.index(i, j);
      if (closed[c]) {
        out[c] += mass[c];
        continue;
      }
      const int ti = i + di, tj = j + dj;
      const bool open = ti >= 0 && ti < grid_.nx && tj >= 0 && tj < grid_.ny && !closed[grid_.index(ti, tj)];
      out[open ? grid_.index(ti, tj) : c] += mass[c];
    }
  mass.swap(out);
}

void DriftDiffusion::diffuse(std::vector<double>& mass, const std::vector<std::uint8_t>& closed, double dt_s) const {
  const double rx = params_.diffusion * dt_s / (grid_.dx * grid_.dx);
  const double ry = params_.diffusion * dt_s / (grid_.dy * grid_.dy);
  // A cell gives away at most 2·(rx + ry) of its mass per sub-step: keep that at most 1.
  const int substeps = std::max(1, static_cast<int>(std::ceil(2.0 * (rx + ry))));
  const double ax = rx / substeps, ay = ry / substeps;
  std::vector<double> out(mass.size());
  auto open = [&](int i, int j) { return i >= 0 && i < grid_.nx && j >= 0 && j < grid_.ny && !closed[grid_.index(i, j)]; };
  for (int s = 0; s < substeps; ++s) {
    out = mass;
    // Each open face once, from its left or lower cell: what leaves one cell enters the other.
    for (int j = 0; j < grid_.ny; ++j)
      for (int i = 0; i < grid_.nx; ++i) {
        if (!open(i, j)) continue;
        const int c = grid_.index(i, j);
        if (open(i + 1, j)) {
          const int n = grid_.index(i + 1, j);
          const double flux = ax * (mass[c] - mass[n]);
          out[c] -= flux;
          out[n] += flux;
        }
        if (open(i, j + 1)) {
          const int n = grid_.index(i, j + 1);
          const double flux = ay * (mass[c] - mass[n]);
          out[c] -= flux;
          out[n] += flux;
        }
      }
    mass.swap(out);
  }
}

}  // namespace diffeomap::runtime
