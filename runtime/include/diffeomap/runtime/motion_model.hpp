#pragma once
/// @file motion_model.hpp
/// The prediction step of the probability maps for targets that move (docs/runtime.md,
/// "Targets that move"): before a step's looks, a map's mass is moved by the targets' motion.
///
/// DriftDiffusion moves mass on the probability-map grid by a drift v (unit/s) and an isotropic
/// diffusion D (unit²/s), with no flux through closed cells (obstacles, cleared cells) nor the
/// grid's edge:
///  - drift: whole-cell shifts. After n predictions the mass has moved round(v·t/Δ) cells along
///    each axis (t the time predicted so far, Δ the cell side), so its mean lags the true drift by
///    at most half a cell and the drift adds no numerical diffusion (an upwind scheme would add
///    v·Δ/2, 25 m²/s at 0.5 m/s on 100 m cells: five times a drifting target's D = 5 m²/s).
///    Mass that a shift would push into a closed cell or off the grid stays where it is.
///  - diffusion: the explicit five-point scheme in flux form, in m = ⌈2·D·dt·(1/Δx² + 1/Δy²)⌉
///    sub-steps so that no cell gives away more than it holds: stable and non-negative for any dt.
///    In open space it is a lattice random walk whose variance grows by exactly 2·D·t per axis.
/// Both conserve the mass to rounding (every face flux leaves one cell and enters the other).
/// Cost O(cells · m) per prediction, m = 1 for walking targets on 100 m cells.
/// Lengths in the map's unit (km for planar km maps, m for metre and geographic maps).

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "diffeomap/runtime/grid.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

/// The most diffusion sub-steps one prediction may take (D·dt/Δ² up to 2500 with square cells);
/// Swarm refuses parameters that would need more, DriftDiffusion::predict throws.
inline constexpr int kMaxDiffusionSubsteps = 10000;

/// How the targets the maps look for move (`targets.motion` of a scenario, as the search models
/// it: one drift for the whole map).
struct MotionParams {
  Vector2 drift{0.0, 0.0};  ///< mean target velocity, unit/s
  double diffusion = 0.0;   ///< isotropic diffusion coefficient D, unit²/s (variance 2·D·t per axis)
  /// True when the targets move (a drift or a diffusion); false: static targets, no prediction.
  bool moving() const { return diffusion > 0.0 || drift.x() != 0.0 || drift.y() != 0.0; }
};

/// When the swarm predicts (`coverage.predict`, `coverage.predict_every`).
struct PredictionOptions {
  bool on = true;       ///< predict when the targets move (false: look for moving targets as if static)
  int every_steps = 1;  ///< steps between predictions (≥ 1); each covers the time since the last
};

/// A model of how target mass moves on the grid between looks (one runtime part).
class MotionModel {
 public:
  virtual ~MotionModel() = default;
  /// Moves `mass` (one value per grid cell) from time t0_s to t1_s. Cells with `closed` nonzero
  /// hold what they hold and exchange none; the others conserve their total.
  /// @pre mass.size() == closed.size() == the grid's cells; t1_s ≥ t0_s
  virtual void predict(std::vector<double>& mass, const std::vector<std::uint8_t>& closed, double t0_s,
                       double t1_s) const = 0;
  /// A copy (the swarm's copies own their parts).
  virtual std::unique_ptr<MotionModel> clone() const = 0;
};

/// Drift by whole-cell shifts plus explicit sub-stepped diffusion (see the file comment).
class DriftDiffusion final : public MotionModel {
 public:
  /// @param grid the probability-map grid; @param params drift (unit/s) and diffusion (unit²/s)
  /// @throws diffeomap::Error when the drift is not finite or the diffusion not finite and ≥ 0
  DriftDiffusion(const CellGrid& grid, const MotionParams& params);
  void predict(std::vector<double>& mass, const std::vector<std::uint8_t>& closed, double t0_s,
               double t1_s) const override;
  std::unique_ptr<MotionModel> clone() const override { return std::make_unique<DriftDiffusion>(*this); }
  /// The parameters.
  const MotionParams& params() const { return params_; }
  /// Diffusion sub-steps a prediction over dt_s takes (see the file comment).
  /// @throws diffeomap::Error when it would be more than kMaxDiffusionSubsteps
  int substeps(double dt_s) const;
  /// Whole cells the drift has moved the mass along x and y by time t_s (round(v·t/Δ), held
  /// within ±10¹⁵).
  std::pair<long, long> shift_at(double t_s) const;

 private:
  void shift(std::vector<double>& mass, const std::vector<std::uint8_t>& closed, int di, int dj) const;
  void diffuse(std::vector<double>& mass, const std::vector<std::uint8_t>& closed, double dt_s) const;

  CellGrid grid_;
  MotionParams params_;
};

}  // namespace diffeomap::runtime
