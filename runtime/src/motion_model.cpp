// The prediction step of the probability maps (see motion_model.hpp).
#include "diffeomap/runtime/motion_model.hpp"

#include <algorithm>
#include <cmath>

#include "diffeomap/error.hpp"
#include "diffeomap/text.hpp"

namespace diffeomap::runtime {

DriftDiffusion::DriftDiffusion(const CellGrid& grid, const MotionParams& params) : grid_(grid), params_(params) {
  if (!params.drift.allFinite()) throw Error("DriftDiffusion: the drift is not finite");
  if (!(params.diffusion >= 0.0) || !std::isfinite(params.diffusion))
    throw Error("DriftDiffusion: the diffusion is not a finite number >= 0");
}

std::pair<long, long> DriftDiffusion::shift_at(double t_s) const {
  const auto cells = [](double v) { return std::lround(std::clamp(v, -1e15, 1e15)); };
  return {cells(params_.drift.x() * t_s / grid_.dx), cells(params_.drift.y() * t_s / grid_.dy)};
}

int DriftDiffusion::substeps(double dt_s) const {
  const double r = params_.diffusion * dt_s * (1.0 / (grid_.dx * grid_.dx) + 1.0 / (grid_.dy * grid_.dy));
  // A cell gives away at most 2·(rx + ry) of its mass per sub-step: keep that at most 1.
  const double m = std::ceil(2.0 * r);
  if (!(m <= kMaxDiffusionSubsteps))
    throw Error(printf_string("DriftDiffusion: D = %g over %g s needs %g diffusion sub-steps (at most %d)",
                              params_.diffusion, dt_s, m, kMaxDiffusionSubsteps));
  return std::max(1, static_cast<int>(m));
}

void DriftDiffusion::predict(std::vector<double>& mass, const std::vector<std::uint8_t>& closed, double t0_s,
                             double t1_s) const {
  DIFFEOMAP_ASSERT(mass.size() == static_cast<size_t>(grid_.cells()) && closed.size() == mass.size(),
                   "one mass and one closed flag per grid cell");
  DIFFEOMAP_ASSERT(t1_s >= t0_s, "the prediction runs forward in time");
  // The shifts owed since t0: differences of the rounded total, so no step loses a fraction.
  // More shifts than the grid is wide change nothing: the mass is against the walls by then.
  const auto [i0, j0] = shift_at(t0_s);
  const auto [i1, j1] = shift_at(t1_s);
  for (long k = 0; k < std::min<long>(std::abs(i1 - i0), grid_.nx); ++k) shift(mass, closed, i1 > i0 ? 1 : -1, 0);
  for (long k = 0; k < std::min<long>(std::abs(j1 - j0), grid_.ny); ++k) shift(mass, closed, 0, j1 > j0 ? 1 : -1);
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
  const int substeps = this->substeps(dt_s);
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
