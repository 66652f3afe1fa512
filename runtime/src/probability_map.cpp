#include "diffeomap/runtime/probability_map.hpp"

#include <algorithm>
#include <cmath>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "memory.hpp"

namespace diffeomap::runtime {

namespace {
constexpr double kMaxPaperPrior = 1.0 - 1e-6;
double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }
}  // namespace

std::vector<double> make_prior(const CellGrid& grid, const std::vector<std::uint8_t>& blocked,
                               PriorKind kind, const std::vector<Point2>& means, double sigma) {
  DIFFEOMAP_ASSERT(sigma > 0, "sigma must be positive");
  DIFFEOMAP_ASSERT(blocked.empty() || blocked.size() == static_cast<std::size_t>(grid.cells()),
                   "blocked mask must match the grid");
  std::vector<double> prior(static_cast<std::size_t>(grid.cells()), 0.0);
  const double peak = 1.0 / (sigma * std::sqrt(2.0 * kPi));
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const int k = grid.index(i, j);
      if (!blocked.empty() && blocked[k]) continue;
      const Point2 c = grid.center(i, j);
      double v = 0.0;
      if (kind == PriorKind::paper) {
        for (const Point2& m : means)
          v = std::max(v, peak * std::exp(-(c - m).squaredNorm() / (2.0 * sigma * sigma)));
        // Eq. 38's density exceeds 1 near a mean when σ < 1/√(2π) ≈ 0.4 km; as a probability it is
        // capped below 1, so that a look that sees nothing still lowers it.
        v = std::min(v, kMaxPaperPrior);
      } else {
        const double x0 = grid.origin.x() + i * grid.dx, x1 = x0 + grid.dx;
        const double y0 = grid.origin.y() + j * grid.dy, y1 = y0 + grid.dy;
        double none = 1.0;
        for (const Point2& m : means) {
          const double wx = normal_cdf((x1 - m.x()) / sigma) - normal_cdf((x0 - m.x()) / sigma);
          const double wy = normal_cdf((y1 - m.y()) / sigma) - normal_cdf((y0 - m.y()) / sigma);
          none *= 1.0 - std::clamp(wx * wy, 0.0, 1.0);
        }
        v = 1.0 - none;
      }
      prior[k] = v;
    }
  return prior;
}

double uncertainty(double tp, bool observed) {
  if (tp > 0.0) return -tp * std::log(tp);
  return observed ? 0.0 : 0.5;
}

double density_value(double tp, std::uint8_t flags, Stage stage) {
  if (flags & cell_flags::kCleared) return 0.0;
  if (stage == Stage::T1) return tp;
  return uncertainty(tp, (flags & cell_flags::kObserved) != 0);
}

void SearchGrid::prepare() {
  const std::size_t n = prior.size();
  prior_density_t1.assign(n, 0.0f);
  prior_density_t2.assign(n, 0.0f);
  for (std::size_t c = 0; c < n; ++c) {
    if (!blocked.empty() && blocked[c]) continue;
    prior_density_t1[c] = density_float(prior[c], 0, Stage::T1);
    prior_density_t2[c] = density_float(prior[c], 0, Stage::T2);
  }
}

ProbabilityMap::ProbabilityMap(const SearchGrid& shared, const MapParams& params)
    : shared_(&shared), params_(params) {
  const std::size_t n = static_cast<std::size_t>(shared.grid.cells());
  DIFFEOMAP_ASSERT(shared.prior.size() == n && shared.blocked.size() == n,
                   "search grid prior and mask must match the grid");
  DIFFEOMAP_ASSERT(params.confirm_looks >= 0 && params.confirm_looks <= 250, "confirm_looks in [0, 250]");
  // The maps are read at scattered rows (fields of view, fusion): back them with huge pages.
  reserve_huge(tp_, n);
  reserve_huge(gamma_, n);
  reserve_huge(flags_, n);
  tp_.assign(shared.prior.begin(), shared.prior.end());
  if (params_.rule == UpdateRule::fov) {
    double s = 0.0;
    for (double v : tp_) s += v;
    if (s > 0.0)
      for (double& v : tp_) v /= s;
  }
  flags_.assign(n, 0);
  confirm_.assign(n, 0);
  if (params_.rule == UpdateRule::cell && shared.prior_density_t1.size() == n) {
    // Same values as refresh() on every cell, by a copy.
    gamma_.assign(shared.prior_density_t1.begin(), shared.prior_density_t1.end());
  } else {
    gamma_.assign(n, 0.0f);
    for (std::size_t c = 0; c < n; ++c) refresh(static_cast<std::int32_t>(c));
  }
}

void ProbabilityMap::touch(std::int32_t c) {
  if (!(flags_[c] & cell_flags::kTouched)) {
    flags_[c] |= cell_flags::kTouched;
    touched_.push_back(c);
  }
}

void ProbabilityMap::assign(std::int32_t c, double tp, std::uint8_t flags) {
  tp_[c] = tp;
  flags_[c] = static_cast<std::uint8_t>((flags_[c] & cell_flags::kTouched) | (flags & ~cell_flags::kTouched));
  touch(c);
  refresh(c);
}

namespace {
/// A TP of 1 would be an infinite expected count: the prediction moves at most this much.
constexpr double kMaxMovedTp = 1.0 - 1e-12;
}  // namespace

void ProbabilityMap::predict(const MotionModel& motion, double t0_s, double t1_s) {
  // Cleared cells are open to the flow but absorb what enters them: a wall there would pile the
  // neighbours' mass against the cleared disc of every found target.
  // Under the cell rule the mass is the expected number of targets in a cell, n = −ln(1 − TP)
  // (TP = 1 − e^−n: a Poisson count), which adds up where flows meet and keeps TP below 1; the fov
  // rule's map is a distribution and moves as it is.
  const bool cell_rule = params_.rule == UpdateRule::cell;
  std::vector<double> mass(tp_.size());
  for (std::size_t c = 0; c < tp_.size(); ++c) mass[c] = cell_rule ? -std::log1p(-std::min(tp_[c], kMaxMovedTp)) : tp_[c];
  motion.predict(mass, shared_->blocked, t0_s, t1_s);
  for (std::size_t c = 0; c < tp_.size(); ++c) {
    if (flags_[c] & cell_flags::kCleared) mass[c] = 0.0;
    const double tp = cell_rule ? -std::expm1(-mass[c]) : mass[c];
    if (tp == tp_[c]) continue;
    tp_[c] = tp;
    touch(static_cast<std::int32_t>(c));
    refresh(static_cast<std::int32_t>(c));
  }
}

void ProbabilityMap::set_stage(Stage stage) {
  stage_ = stage;
  const std::vector<float>& cache =
      stage == Stage::T1 ? shared_->prior_density_t1 : shared_->prior_density_t2;
  // The cache holds eq. 8 on the prior; candidate_tp could lift an untouched prior cell.
  if (params_.rule == UpdateRule::cell && cache.size() == tp_.size() && params_.candidate_tp == 0.0) {
    // Untouched cells still hold the prior (flags 0): copy their γ, recompute the touched ones.
    gamma_.assign(cache.begin(), cache.end());
    for (std::int32_t c : touched_) refresh(c);
  } else {
    for (std::size_t c = 0; c < tp_.size(); ++c) refresh(static_cast<std::int32_t>(c));
  }
}

void ProbabilityMap::clear_cell(std::int32_t c) {
  tp_[c] = 0.0;
  flags_[c] |= cell_flags::kCleared | cell_flags::kObserved;
  confirm_[c] = 0;
  touch(c);
  refresh(c);
}

void ProbabilityMap::renormalise() {
  double s = 0.0;
  for (double v : tp_) s += v;
  if (!(s > 0.0)) return;
  for (std::size_t c = 0; c < tp_.size(); ++c) {
    if (tp_[c] == 0.0) continue;  // exact zero stays zero: cleared or blocked, nothing to scale
    tp_[c] /= s;
    touch(static_cast<std::int32_t>(c));
    refresh(static_cast<std::int32_t>(c));
  }
}

void ProbabilityMap::declare(std::int32_t cell) {
  const CellGrid& g = shared_->grid;
  flags_[cell] |= cell_flags::kFound;
  const double r = params_.found_clear_radius;
  const Point2 c0 = g.center(cell);
  const int ci = g.col(cell), cj = g.row(cell);
  const int ri = static_cast<int>(std::ceil(r / g.dx)), rj = static_cast<int>(std::ceil(r / g.dy));
  for (int j = std::max(0, cj - rj); j <= std::min(g.ny - 1, cj + rj); ++j)
    for (int i = std::max(0, ci - ri); i <= std::min(g.nx - 1, ci + ri); ++i) {
      const int k = g.index(i, j);
      if (k == cell || (g.center(i, j) - c0).norm() <= r) clear_cell(k);
    }
  if (params_.rule == UpdateRule::fov) renormalise();
}

UpdateResult ProbabilityMap::update(Span<const FovCell> cells, Span<const std::uint8_t> outcomes,
                                    const SensorParams& sensor) {
  UpdateResult r;
  r.change = look(cells, outcomes, sensor);
  r.declared = confirmations(sensor.p_max);
  for (std::int32_t c : r.declared)
    if (!(flags_[c] & cell_flags::kFound)) declare(c);
  return r;
}

void ProbabilityMap::absorb(Span<const FovCell> cells, Span<const std::uint8_t> outcomes,
                            const SensorParams& sensor) {
  // A neighbour's looks move TP but never count as this UAV's confirmations.
  look(cells, outcomes, sensor);
}

double ProbabilityMap::look(Span<const FovCell> cells, Span<const std::uint8_t> outcomes, const SensorParams& sensor) {
  DIFFEOMAP_ASSERT(cells.size() == outcomes.size(), "one outcome per cell in view");
  changes_.clear();
  if (cells.empty()) return 0.0;
  return params_.rule == UpdateRule::cell ? look_cells(cells, outcomes, sensor) : look_fov(cells, outcomes, sensor);
}

std::vector<std::int32_t> ProbabilityMap::confirmations(double p_max) {
  const std::uint8_t need = static_cast<std::uint8_t>(params_.confirm_looks);
  std::vector<std::int32_t> declared;
  for (const CellChange& d : changes_) {
    if (d.after > p_max) {
      if (d.before > p_max && d.positive && confirm_[d.cell] < 255) ++confirm_[d.cell];
      if (confirm_[d.cell] >= need) declared.push_back(d.cell);
    } else {
      confirm_[d.cell] = 0;
    }
  }
  std::sort(declared.begin(), declared.end());
  declared.erase(std::unique(declared.begin(), declared.end()), declared.end());
  return declared;
}

double ProbabilityMap::look_cells(Span<const FovCell> cells, Span<const std::uint8_t> outcomes,
                                  const SensorParams& sensor) {
  const double pa = sensor.false_alarm;
  double change = 0.0;
  // The loop is bound by memory latency (N maps of grid size; a field of view is rows of a few
  // dozen cells, one page apart): fetch the cells a few rows ahead.
  constexpr std::size_t kAhead = 24;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    if (k + kAhead < cells.size()) {
      const std::int32_t a = cells[k + kAhead].cell;
      __builtin_prefetch(&tp_[a], 1);
      __builtin_prefetch(&flags_[a], 1);
      __builtin_prefetch(&gamma_[a], 1);
    }
    const std::int32_t c = cells[k].cell;
    if (flags_[c] & cell_flags::kCleared) continue;
    const bool z = outcomes[k] != 0;
    const double pd = cells[k].p_detect;
    const double l1 = z ? pd : 1.0 - pd;  // P(z | target in c)
    const double l0 = z ? pa : 1.0 - pa;  // P(z | no target in c)
    const double t = tp_[c];
    const double den = l1 * t + l0 * (1.0 - t);
    const double t2 = den > 0.0 ? l1 * t / den : t;
    change += std::abs(t2 - t);
    tp_[c] = t2;
    flags_[c] |= cell_flags::kObserved;
    touch(c);
    changes_.push_back({c, t, t2, z});
    refresh(c);
  }
  return change;
}

double ProbabilityMap::look_fov(Span<const FovCell> cells, Span<const std::uint8_t> outcomes,
                                const SensorParams& sensor) {
  const double pa = sensor.false_alarm;
  bool s = false;
  for (std::size_t k = 0; k < outcomes.size(); ++k) s = s || outcomes[k] != 0;
  const int m = static_cast<int>(cells.size());
  const double qa = 1.0 - pa;
  const double none_other = std::pow(qa, m - 1);  // no false alarm in the other M−1 cells
  const double out0 = qa * none_other;             // P(s = 0 | target not in view) = p̄a^M
  const double l_out = s ? 1.0 - out0 : out0;
  double total = 0.0;
  for (double v : tp_) total += v;
  double in_mass = 0.0, in_weighted = 0.0;
  std::vector<double> l_in(cells.size());
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const double miss = (1.0 - cells[k].p_detect) * none_other;  // P(s = 0 | target in c)
    l_in[k] = s ? 1.0 - miss : miss;
    in_mass += tp_[cells[k].cell];
    in_weighted += l_in[k] * tp_[cells[k].cell];
  }
  const double z = l_out * (total - in_mass) + in_weighted;
  double change = 0.0;
  if (z > 0.0) {
    std::vector<double> before(cells.size());
    for (std::size_t k = 0; k < cells.size(); ++k) before[k] = tp_[cells[k].cell];
    for (std::size_t c = 0; c < tp_.size(); ++c) {
      if (tp_[c] == 0.0) continue;
      tp_[c] = tp_[c] * l_out / z;
      touch(static_cast<std::int32_t>(c));
    }
    for (std::size_t k = 0; k < cells.size(); ++k)
      if (before[k] != 0.0) tp_[cells[k].cell] = l_in[k] * before[k] / z;
    for (std::size_t c = 0; c < tp_.size(); ++c)
      if (flags_[c] & cell_flags::kTouched) refresh(static_cast<std::int32_t>(c));
    for (std::size_t k = 0; k < cells.size(); ++k) {
      const std::int32_t c = cells[k].cell;
      change += std::abs(tp_[c] - before[k]);
      changes_.push_back({c, before[k], tp_[c], s});
    }
  }
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const std::int32_t c = cells[k].cell;
    if (!(flags_[c] & cell_flags::kObserved)) {
      flags_[c] |= cell_flags::kObserved;
      touch(c);
      refresh(c);
    }
  }
  return change;
}

std::vector<double> ProbabilityMap::uncertainty_map() const {
  std::vector<double> u(tp_.size());
  for (std::size_t c = 0; c < tp_.size(); ++c)
    u[c] = uncertainty(tp_[c], (flags_[c] & cell_flags::kObserved) != 0);
  return u;
}

}  // namespace diffeomap::runtime
