#include "diffeomap/runtime/sensor.hpp"

#include <algorithm>
#include <cmath>

#include "diffeomap/geometry.hpp"

namespace diffeomap::runtime {

FovShape FovShape::from(const SensorParams& s) {
  const double a = s.alpha_rad, b = s.beta_rad, g = s.gamma_rad;
  FovShape f;
  f.dx1 = s.height * (std::tan(a) - std::tan(a - b));
  f.dx2 = s.height * (std::tan(a + b) - std::tan(a));
  f.dy = s.height * std::tan(g) / std::cos(a);
  return f;
}

double detection_probability(const SensorParams& s, const Point2& uav, const Point2& cell_center) {
  return s.p0 * std::exp(-s.lambda * (uav - cell_center).squaredNorm());
}

bool in_fov(const FovShape& fov, FovOrientation orientation, const Point2& uav, double heading_rad,
            const Point2& o) {
  const Vector2 d = o - uav;
  double xi = d.x(), eta = d.y();
  if (orientation == FovOrientation::rotated) {
    const double c = std::cos(heading_rad), s = std::sin(heading_rad);
    xi = c * d.x() + s * d.y();
    eta = -s * d.x() + c * d.y();
  }
  return xi >= fov.dx1 && xi <= fov.dx2 && eta >= -fov.dy && eta <= fov.dy;
}

Ring fov_polygon(const FovShape& fov, FovOrientation orientation, const Point2& uav,
                 double heading_rad) {
  const double h = orientation == FovOrientation::rotated ? heading_rad : 0.0;
  const Vector2 ahead(std::cos(h), std::sin(h)), left(-std::sin(h), std::cos(h));
  return {uav + fov.dx1 * ahead - fov.dy * left, uav + fov.dx2 * ahead - fov.dy * left,
          uav + fov.dx2 * ahead + fov.dy * left, uav + fov.dx1 * ahead + fov.dy * left};
}

void fov_cells(const CellGrid& grid, const std::vector<std::uint8_t>& blocked,
               const SensorParams& s, const FovShape& fov, const Point2& uav, double heading_rad,
               std::vector<FovCell>& out) {
  const Ring poly = fov_polygon(fov, s.orientation, uav, heading_rad);
  const Box2 box = bounding_box(poly);
  const Point2& lo = box.min;
  const Point2& hi = box.max;
  const int i0 = std::max(0, static_cast<int>(std::floor((lo.x() - grid.origin.x()) / grid.dx - 0.5)));
  const int i1 = std::min(grid.nx - 1, static_cast<int>(std::ceil((hi.x() - grid.origin.x()) / grid.dx - 0.5)));
  const int j0 = std::max(0, static_cast<int>(std::floor((lo.y() - grid.origin.y()) / grid.dy - 0.5)));
  const int j1 = std::min(grid.ny - 1, static_cast<int>(std::ceil((hi.y() - grid.origin.y()) / grid.dy - 0.5)));
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      const Point2 c = grid.center(i, j);
      if (!in_fov(fov, s.orientation, uav, heading_rad, c)) continue;
      const int k = grid.index(i, j);
      if (!blocked.empty() && blocked[k]) continue;
      out.push_back({k, detection_probability(s, uav, c)});
    }
}

CellCentreModel::CellCentreModel(const SensorParams& params, const CellGrid& grid, const std::vector<Point2>& targets)
    : false_alarm_(params.false_alarm) {
  for (const Point2& t : targets)
    if (auto c = grid.cell_of(t)) target_cells_.push_back(*c);
  std::sort(target_cells_.begin(), target_cells_.end());
}

bool CellCentreModel::detect(const Point2&, Span<const FovCell> cells, Span<std::uint8_t> outcomes,
                             std::mt19937_64& rng) const {
  bool any = false;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const bool target = std::binary_search(target_cells_.begin(), target_cells_.end(), cells[k].cell);
    const double p = target ? cells[k].p_detect : false_alarm_;
    outcomes[k] = uniform01(rng) < p ? 1 : 0;
    any = any || outcomes[k] != 0;
  }
  return any;
}

TrueTargetModel::TrueTargetModel(const SensorParams& params, const CellGrid& grid, std::vector<Point2> targets)
    : params_(params), targets_(std::move(targets)) {
  for (const Point2& t : targets_) {
    const auto c = grid.cell_of(t);
    target_cells_.push_back(c ? *c : -1);
  }
}

bool TrueTargetModel::detect(const Point2& uav, Span<const FovCell> cells, Span<std::uint8_t> outcomes,
                             std::mt19937_64& rng) const {
  bool any = false;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const int c = cells[i].cell;
    double p_miss_all = 1.0;  // probability that no target in this cell is detected
    bool has_target = false;
    for (std::size_t k = 0; k < targets_.size(); ++k) {
      if (target_cells_[k] != c) continue;
      has_target = true;
      const double d = (uav - targets_[k]).norm();  // map unit; λ is per unit²
      p_miss_all *= 1.0 - params_.p0 * std::exp(-params_.lambda * d * d);
    }
    const double p_fire = has_target ? 1.0 - p_miss_all : params_.false_alarm;
    outcomes[i] = uniform01(rng) < p_fire ? 1 : 0;
    any = any || outcomes[i];
  }
  return any;
}

}  // namespace diffeomap::runtime
