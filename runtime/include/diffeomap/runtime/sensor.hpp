#pragma once
/// @file sensor.hpp
/// The downward-looking sensor of the paper (Sec. 2.2): the field of view of eq. 1 and the
/// detection model of eq. 2. Units: lengths in the map's unit ("unit" below), angles in radians unless the name says _deg.

#include <cstdint>
#include <random>
#include <vector>

#include "diffeomap/geometry.hpp"
#include "diffeomap/runtime/grid.hpp"
#include "diffeomap/runtime/span.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

/// How the field-of-view rectangle of eq. 1 is oriented.
enum class FovOrientation : std::uint8_t {
  rotated,  ///< default: the rectangle turns with the heading (the physical reading)
  axis,     ///< as printed in eq. 1: axis aligned, "ahead" meaning +x whatever the heading
};

/// Sensor and detection parameters (Table 1 of the paper), lengths in the map's unit.
struct SensorParams {
  double height = 0.1;          ///< flight height h (Table 1: 100 m; 0.1 on km maps), unit
  double alpha_rad = kPi / 4.0;    ///< α_s: tilt of the optical axis from the vertical, radians (45°)
  double beta_rad = kPi / 6.0;     ///< β_s: along-track half-angle around the optical axis, radians (30°)
  double gamma_rad = kPi / 6.0;    ///< γ_s: cross-track half-angle, radians (30°)
  double p0 = 0.9;                 ///< P0 of eq. 2: detection probability at zero range
  double false_alarm = 0.1;        ///< p_a: P(detect | no target in the cell)
  double lambda = 1.0;             ///< λ of eq. 2, in 1/unit²
  double p_max = 0.9;              ///< P_max: a cell whose probability exceeds it is declared
  FovOrientation orientation = FovOrientation::rotated;  ///< see FovOrientation
};

/// The field of view of eq. 1 in the UAV frame: the rectangle
/// d_x1 ≤ ξ ≤ d_x2 (ahead along the heading), |η| ≤ d_y (across), with
///   d_x1 = h·(tan α − tan(α − β)),  d_x2 = h·(tan(α + β) − tan α),  d_y = h·tan γ / cos α.
/// Table 1 gives d_x1 ≈ 0.073 km, d_x2 ≈ 0.273 km, d_y ≈ 0.082 km (search.md).
struct FovShape {
  double dx1 = 0.0;  ///< near edge, unit ahead of the UAV
  double dx2 = 0.0;  ///< far edge, unit ahead of the UAV
  double dy = 0.0;   ///< half width, unit
  /// Evaluates eq. 1 for the given parameters.
  static FovShape from(const SensorParams& s);
  /// Distance from the UAV to the footprint's centre along the heading, (dx1 + dx2)/2, unit.
  double center_offset() const { return 0.5 * (dx1 + dx2); }
};

/// One cell seen by a UAV at one step.
struct FovCell {
  std::int32_t cell = 0;   ///< storage index in the probability-map grid
  double p_detect = 0.0;   ///< P(D | Z) of eq. 2 for a target in this cell: P0·exp(−λ·d²)
};

/// The detection probability of eq. 2, P0·exp(−λ‖p − o‖²), distances in the map's unit. (Eq. 11 prints the
/// exponent without the square; eq. 2 is used, as search.md says.)
/// @param s  sensor parameters
/// @param uav UAV position p, unit
/// @param cell_center o, the cell centre, unit
double detection_probability(const SensorParams& s, const Point2& uav, const Point2& cell_center);

/// True when point o lies in the field of view of a UAV at `uav` with heading `heading_rad`
/// (closed rectangle; for FovOrientation::axis the heading is ignored).
bool in_fov(const FovShape& fov, FovOrientation orientation, const Point2& uav, double heading_rad,
            const Point2& o);

/// The four corners of the field-of-view rectangle (counter-clockwise), unit.
Ring fov_polygon(const FovShape& fov, FovOrientation orientation, const Point2& uav,
                 double heading_rad);

/// Appends to `out` the probability-map cells whose centre lies in the field of view and that are
/// not blocked, with their detection probability (eq. 2), in increasing cell index order.
/// @param grid    probability-map grid
/// @param blocked per cell, nonzero for obstacle cells (may be empty)
/// @param s       sensor parameters (orientation, P0, λ)
/// @param fov     rectangle of eq. 1
/// @param uav     UAV position, unit
/// @param heading_rad UAV heading, radians from +x
void fov_cells(const CellGrid& grid, const std::vector<std::uint8_t>& blocked,
               const SensorParams& s, const FovShape& fov, const Point2& uav, double heading_rad,
               std::vector<FovCell>& out);

/// A uniform double in [0, 1) from the top 53 bits of one draw (identical on every platform).
inline double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// How a simulated sensor's outcomes are drawn for the cells a UAV sees: the interface of the
/// two built-in models (sensor_from() in swarm.hpp turns one into a step's Sensor). Immutable:
/// a model may be shared by swarms and threads, each drawing from its own generator.
class DetectionModel {
 public:
  virtual ~DetectionModel() = default;
  /// Draws outcomes[k] ∈ {0, 1} for cells[k] seen from `uav` (unit) with `rng`, one uniform01
  /// draw per cell in the order given. Requires outcomes.size() == cells.size().
  /// @return true when any cell fired
  virtual bool detect(const Point2& uav, Span<const FovCell> cells, Span<std::uint8_t> outcomes,
                      std::mt19937_64& rng) const = 0;
};

/// The cell-centre model: a cell holding one of the true targets fires with P(D|Z) of eq. 2 at
/// the cell's centre (FovCell::p_detect), any other cell with p_a.
class CellCentreModel final : public DetectionModel {
 public:
  /// @param params  sensor parameters (p_a)
  /// @param grid    probability-map grid
  /// @param targets true target positions, unit (those outside the grid never fire)
  CellCentreModel(const SensorParams& params, const CellGrid& grid, const std::vector<Point2>& targets);
  bool detect(const Point2& uav, Span<const FovCell> cells, Span<std::uint8_t> outcomes,
              std::mt19937_64& rng) const override;

 private:
  double false_alarm_ = 0.0;
  std::vector<std::int32_t> target_cells_;  // sorted
};

/// The true-target model: a cell holding targets fires with probability
/// 1 − Π_k (1 − P0·exp(−λ‖p − t_k‖²)) (eq. 2 for each target t_k in it, p the UAV position), any
/// other cell with p_a. searchsim's referee and ScenarioSearch sense with it.
class TrueTargetModel final : public DetectionModel {
 public:
  /// @param params sensor parameters (P0, λ per unit², p_a); @param grid probability-map grid;
  /// @param targets true target positions, unit
  TrueTargetModel(const SensorParams& params, const CellGrid& grid, std::vector<Point2> targets);
  bool detect(const Point2& uav, Span<const FovCell> cells, Span<std::uint8_t> outcomes,
              std::mt19937_64& rng) const override;
  /// The true target positions, unit.
  const std::vector<Point2>& targets() const { return targets_; }
  /// Cell of each target (−1 when outside the grid).
  const std::vector<int>& target_cells() const { return target_cells_; }
  /// The parameters.
  const SensorParams& params() const { return params_; }

 private:
  SensorParams params_;
  std::vector<Point2> targets_;
  std::vector<int> target_cells_;
};

}  // namespace diffeomap::runtime
