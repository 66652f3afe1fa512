#pragma once
/// @file probability_map.hpp
/// Target probability maps (paper Sec. 3.2): priors (eq. 38), the two Bayesian update rules,
/// target declaration, the uncertainty of eq. 7 and the adaptive density of eq. 8.
///
/// Update rules (search.md):
///  - `cell` (default): every cell c in the field of view gets its own detection outcome
///    z_c ∈ {0, 1} with P(z_c = 1 | target in c) = P0·exp(−λd²) (eq. 2) and
///    P(z_c = 1 | no target in c) = p_a; TP(c) is updated by Bayes on odds:
///    TP ← P(z|T)·TP / (P(z|T)·TP + P(z|¬T)·(1 − TP)). Cells are independent Bernoulli
///    occupancy variables, which is what a map with several targets (the paper's six) needs.
///  - `fov` (eq. 9-18, slips corrected): one measurement s ∈ {0, 1} per field of view (s = 1 when
///    any cell reports a detection) and a single-target posterior normalised over all cells.
///    With M cells in the view and p̄a = 1 − p_a:
///      P(s = 0 | target in c ∈ S) = (1 − P(D|c))·p̄a^{M−1},  P(s = 0 | target ∉ S) = p̄a^M
///    (eq. 12's second case corrected to p̄a^M), P(s = 1 | ·) the complements, and
///    TP'(c) = P(s | c)·TP(c) / Σ_c' P(s | c')·TP(c') (eq. 18 with P(B) in the first two
///    denominators). The map sums to one (the prior is normalised); it costs O(grid) per update.
///
/// Declaration: a cell whose TP exceeds P_max becomes a candidate; it is declared a target after
/// `confirm_looks` further positive looks by the same UAV (0 = the paper's rule: declared as soon
/// as TP > P_max). A negative look drops TP below P_max again (for Table 1's numbers), which is
/// how confirmation looks filter false alarms. A declared cell is marked found and, with every
/// cell within `found_clear_radius` of it, "cleared": its TP is set to 0, it is marked
/// observed, it takes no further updates and contributes nothing to the density (so a found
/// target stops attracting). Found/cleared marks spread to neighbours with fusion.
/// Lengths in the map's unit (km for planar km maps, m for metre and geographic maps).

#include <cmath>
#include <cstdint>
#include <vector>

#include "diffeomap/runtime/grid.hpp"
#include "diffeomap/runtime/motion_model.hpp"
#include "diffeomap/runtime/sensor.hpp"
#include "diffeomap/runtime/span.hpp"

namespace diffeomap::runtime {

/// Probability-map update rule (see the file comment).
enum class UpdateRule : std::uint8_t {
  cell,  ///< default: per-cell Bernoulli on odds
  fov,   ///< eq. 18: single-target posterior over the whole map
};

/// Prior reading of eq. 38 (`targets.prior` in the scenario files).
enum class PriorKind : std::uint8_t {
  paper,  ///< TP0(c) = max_k φ(‖c − μ_k‖), φ the N(0, σ²) density (peak 1/(σ√2π) ≈ 0.4 at σ = 1 km)
  mass,   ///< TP0(c) = 1 − Π_k (1 − w_k(c)), w_k(c) the mass of N(μ_k, σ²I) over cell c
};

/// Search stage of one UAV (eq. 8).
enum class Stage : std::uint8_t {
  T1 = 1,  ///< density γ = TP
  T2 = 2,  ///< density γ = I (eq. 7), after the UAV has reached its centroid and stopped
};

/// Bits of ProbabilityMap::flags.
namespace cell_flags {
inline constexpr std::uint8_t kObserved = 1;  ///< the cell has been in some field of view
inline constexpr std::uint8_t kFound = 2;     ///< a target was declared in this cell
inline constexpr std::uint8_t kCleared = 4;   ///< removed from the density (found or near found)
inline constexpr std::uint8_t kTouched = 8;   ///< differs from the prior (listed in `touched`)
}  // namespace cell_flags

/// Parameters of the probability map.
struct MapParams {
  UpdateRule rule = UpdateRule::cell;  ///< update rule
  int confirm_looks = 1;               ///< positive looks needed after TP > P_max (0 = paper)
  double found_clear_radius = 0.0;  ///< cells within this distance of a found cell are cleared
  double candidate_tp = 0.0;           ///< engineering option (0 = off, the paper): in stage T2 a
                                       ///< cell with TP ≥ this keeps γ = TP instead of eq. 7's
                                       ///< −TP ln TP, so a likely target awaiting its confirmation
                                       ///< looks keeps attracting (−TP ln TP → 0 as TP → 1)
};

/// The searchable cells shared by every UAV: the grid, the obstacle mask and the prior.
struct SearchGrid {
  CellGrid grid;                       ///< probability-map grid over bbox(Q), unit
  std::vector<std::uint8_t> blocked;   ///< per cell: 1 when the centre is not in F
  std::vector<double> prior;           ///< TP0 per cell (0 on blocked cells)
  /// Optional caches (fill with prepare()): γ of the untouched prior in stage T1 and T2, so that
  /// a new map or a stage switch costs a copy plus the touched cells instead of O(grid) logs.
  std::vector<float> prior_density_t1, prior_density_t2;
  /// Fills the caches from `prior` and `blocked`.
  void prepare();
};

/// The prior of eq. 38 on a grid.
/// @param grid    probability-map grid, unit
/// @param blocked per cell, nonzero for obstacle cells (their prior is 0); may be empty
/// @param kind    paper or mass reading
/// @param means   expected target positions μ_k, unit
/// @param sigma σ (eq. 38; 1 km in the paper). The paper reading's density exceeds 1 near a
///        mean when σ < 1/√(2π) ≈ 0.4 km; it is then capped at 1 − 10⁻⁶.
std::vector<double> make_prior(const CellGrid& grid, const std::vector<std::uint8_t>& blocked,
                               PriorKind kind, const std::vector<Point2>& means, double sigma);

/// The uncertainty of eq. 7: −TP·ln TP when TP ≠ 0; 0 when TP = 0 and the cell was observed;
/// 0.5 when TP = 0 and the cell was never observed.
double uncertainty(double tp, bool observed);

/// The adaptive density of eq. 8 for one cell: 0 for cleared cells, TP in stage T1, the
/// uncertainty of eq. 7 in stage T2.
double density_value(double tp, std::uint8_t flags, Stage stage);

/// density_value in single precision (what γ stores): the T2 logarithm is taken in float, which
/// is all the Lloyd gather needs and about twice as fast.
inline float density_float(double tp, std::uint8_t flags, Stage stage) {
  if (flags & cell_flags::kCleared) return 0.0f;
  const float t = static_cast<float>(tp);
  if (stage == Stage::T1) return t;
  if (t > 0.0f) return -t * std::log(t);
  return (flags & cell_flags::kObserved) ? 0.0f : 0.5f;
}

/// The outcome of one map update.
struct UpdateResult {
  std::vector<std::int32_t> declared;  ///< cells declared targets by this update
  double change = 0.0;                 ///< Σ |ΔTP| over the sensed cells (information gain proxy)
};

/// One UAV's probability map TP over the search grid, with the flags, the declaration counters,
/// the density γ it feeds to the Lloyd step, and the list of cells that differ from the prior
/// (which makes fusion cost proportional to the cells touched so far, not to the grid).
class ProbabilityMap {
 public:
  /// An empty map (for containers and deserialisation).
  ProbabilityMap() = default;
  /// A map equal to the prior (normalised to sum 1 for the `fov` rule).
  /// @param shared search grid and prior; must outlive the map
  ProbabilityMap(const SearchGrid& shared, const MapParams& params);

  /// Per-cell update (`cell` rule) or FoV-level update (`fov` rule, s = any outcome), then
  /// declarations. Requires outcomes.size() == cells.size().
  /// @param cells    the cells in view with their P(D|Z) (from fov_cells)
  /// @param outcomes per cell, 1 when the sensor reported a detection in it
  /// @param sensor   p_a and P_max
  UpdateResult update(Span<const FovCell> cells, Span<const std::uint8_t> outcomes,
                      const SensorParams& sensor);

  /// Applies a neighbour's looks of this step (FusionRule::observations): the same Bayes update
  /// as update(), but no confirmation counting and no declaration.
  void absorb(Span<const FovCell> cells, Span<const std::uint8_t> outcomes, const SensorParams& sensor);

  /// The prediction step (motion_model.hpp): moves TP as mass from t0_s to t1_s, with no flux
  /// through blocked cells; cleared cells absorb what flows into them (they stay at 0, so a found
  /// target's disc takes mass out instead of piling it at its rim). Under the `cell` rule the
  /// mass moved is a cell's expected number of targets n = −ln(1 − TP), so TP = 1 − e^−n stays
  /// below 1 where flows meet (mass driven against a wall); the `fov` rule's distribution moves
  /// as it is. Every changed cell is touched and its γ recomputed.
  void predict(const MotionModel& motion, double t0_s, double t1_s);
  /// Switches the density to `stage` (recomputes γ on every cell; O(grid), once per switch).
  void set_stage(Stage stage);
  /// Current stage.
  Stage stage() const { return stage_; }

  /// Marks a cell as found and clears it and its surroundings (see the file comment).
  void declare(std::int32_t cell);
  /// Sets TP and flags of a cell (fusion, checkpoints), keeping γ and the touched list right.
  void assign(std::int32_t cell, double tp, std::uint8_t flags);

  /// TP per cell.
  const std::vector<double>& tp() const { return tp_; }
  /// γ per cell (eq. 8), as fed to the Lloyd gather.
  const std::vector<float>& density() const { return gamma_; }
  /// cell_flags bits per cell.
  const std::vector<std::uint8_t>& flags() const { return flags_; }
  /// Positive looks counted per candidate cell.
  const std::vector<std::uint8_t>& confirmations() const { return confirm_; }
  /// Cells that differ from the prior, in the order they were first touched.
  const std::vector<std::int32_t>& touched() const { return touched_; }
  /// The shared grid and prior.
  const SearchGrid& shared() const { return *shared_; }
  /// The parameters.
  const MapParams& params() const { return params_; }
  /// The uncertainty map of eq. 7, one value per cell (O(grid); for output and tests).
  std::vector<double> uncertainty_map() const;

 private:
  friend struct CheckpointAccess;
  /// One looked-at cell's TP before and after a look, and whether the look was positive.
  struct CellChange {
    std::int32_t cell = 0;
    double before = 0.0;
    double after = 0.0;
    bool positive = false;
  };
  /// The Bayes update of the map's rule for one UAV's looks (its own or a neighbour's); the
  /// looked-at cells' changes go into changes_. Returns Σ|ΔTP| over them.
  double look(Span<const FovCell> cells, Span<const std::uint8_t> outcomes, const SensorParams& sensor);
  double look_cells(Span<const FovCell> cells, Span<const std::uint8_t> outcomes, const SensorParams& sensor);
  double look_fov(Span<const FovCell> cells, Span<const std::uint8_t> outcomes, const SensorParams& sensor);
  /// The cells an own look declares: past P_max after `confirm_looks` positive looks past it.
  std::vector<std::int32_t> confirmations(double p_max);
  void touch(std::int32_t c);
  void refresh(std::int32_t c) {
    gamma_[c] = shared_->blocked[c] ? 0.0f : density_float(tp_[c], flags_[c], stage_);
    if (stage_ == Stage::T2 && params_.candidate_tp > 0.0 && tp_[c] >= params_.candidate_tp &&
        !(flags_[c] & cell_flags::kCleared))
      gamma_[c] = static_cast<float>(tp_[c]);
  }
  void clear_cell(std::int32_t c);
  void renormalise();

  const SearchGrid* shared_ = nullptr;
  MapParams params_;
  Stage stage_ = Stage::T1;
  std::vector<double> tp_;
  std::vector<float> gamma_;
  std::vector<std::uint8_t> flags_;
  std::vector<std::uint8_t> confirm_;
  std::vector<std::int32_t> touched_;
  std::vector<CellChange> changes_;  // scratch of look(), not state
};

}  // namespace diffeomap::runtime
