// The three algorithms behind searchsim::Algorithm: the cooperative search (runtime::Swarm,
// Algorithm 1) and the two baselines (a shared runtime::ProbabilityMap and a Mover).
#include <algorithm>
#include <cmath>

#include "diffeomap/error.hpp"

#include "diffeomap/runtime/swarm.hpp"
#include "sim.hpp"

namespace searchsim {

namespace rt = diffeomap::runtime;

namespace {

rt::MapParams map_params(const Scenario& s) {
  const auto& o = s.coverage;
  const bool paper = o.preset == "paper";
  rt::MapParams m;
  m.rule = s.update == diffeomap::formats::MapUpdate::fov ? rt::UpdateRule::fov : rt::UpdateRule::cell;
  // Engineered defaults (docs/results.md, ablation): five confirmation looks make a false
  // declaration rare (most failed runs with two had declared a cell next to a target and cleared
  // the target with it), and clearing 1 km (= σ) around a declared target stops its prior from
  // attracting.
  m.confirm_looks = o.confirm_looks.value_or(paper ? 0 : 5);
  m.found_clear_radius_km = o.found_clear_radius.value_or(paper ? 0.0 : 1.0);
  // In stage T2 a cell past P_max that still awaits its confirmation looks keeps γ = TP (eq. 7's
  // −TP ln TP would make it the least attractive cell of all).
  m.candidate_tp = o.candidate_tp.value_or(paper ? 0.0 : s.p_max);
  return m;
}

rt::PriorKind prior_kind(const Scenario& s) {
  return s.prior == diffeomap::formats::TargetPrior::mass ? rt::PriorKind::mass : rt::PriorKind::paper;
}

class Coverage final : public Algorithm {
 public:
  Coverage(const World& w, const GroundTruth& truth, std::uint64_t seed) : swarm_(make(w, truth, seed)) {
    // The referee's sensor and the swarm must index the same probability-map cells.
    const rt::CellGrid& g = swarm_.search_grid().grid;
    DIFFEOMAP_ASSERT(g.nx == w.grid.nx && g.ny == w.grid.ny && (g.origin - w.grid.origin).norm() < 1e-12 &&
                         std::abs(g.dx - w.grid.dx) < 1e-12 && std::abs(g.dy - w.grid.dy) < 1e-12,
                     "the swarm's probability grid differs from the simulator's");
  }

  StepOutput step(const std::vector<Pose2>& /*poses*/, const Sensor& sensor, std::mt19937_64& rng) override {
    StepOutput out;
    out.readings.resize(swarm_.size());
    auto cb = [&](int uav, rt::Span<const rt::FovCell> cells, rt::Span<std::uint8_t> outcomes) {
      const rt::UavState& u = swarm_.uavs()[uav];
      Pose2 p;
      p.position = u.position;
      p.heading_rad = u.heading_rad;
      Reading& r = out.readings[uav];
      r.cells.assign(cells.data(), cells.data() + cells.size());
      r.detected.assign(cells.size(), 0);
      r.any = sensor.fire(p, r.cells.data(), r.cells.size(), r.detected.data(), rng);
      std::copy(r.detected.begin(), r.detected.end(), outcomes.data());
    };
    const rt::StepReport rep = swarm_.step(rt::Sensor(cb));
    for (const rt::Declaration& d : rep.declared) out.declared.push_back(d.cell);
    out.next.resize(swarm_.size());
    for (int i = 0; i < swarm_.size(); ++i) {
      out.next[i].position = swarm_.uavs()[i].position;
      out.next[i].heading_rad = swarm_.uavs()[i].heading_rad;
    }
    return out;
  }

  std::vector<double> snapshot() const override {
    std::vector<double> tp = swarm_.map(0).tp();
    for (int i = 1; i < swarm_.size(); ++i) {
      const auto& t = swarm_.map(i).tp();
      for (size_t c = 0; c < tp.size(); ++c) tp[c] = std::max(tp[c], t[c]);
    }
    return tp;
  }

 private:
  static rt::Swarm make(const World& w, const GroundTruth& truth, std::uint64_t seed) {
    const Scenario& s = w.scenario;
    const auto& o = s.coverage;
    const bool paper = o.preset == "paper";
    rt::SwarmParams p;
    p.sensor = w.sensor;
    p.map = map_params(s);
    p.control.dt_s = s.dt_s;
    p.control.v_max_km_s = s.speed;
    p.control.max_turn_deg = s.max_turn_rad * 180.0 / M_PI;
    // Engineered gain k = 0.3/s: the speed −k·J⁻¹(φ(f) − C̄) then falls off within 330 m of the
    // goal and the footprint settles on it; with k·Δt = 1 a UAV flies turn-limited hexagons around
    // its goal at full speed and its footprint, 73-273 m ahead, never covers the goal
    // (docs/results.md, ablation).
    p.control.gain = o.gain.value_or(paper ? p.control.gain : 0.3);
    if (o.clearance) p.control.clearance_km = *o.clearance;
    p.cell_km = s.cell;
    if (o.density_side) p.density_side = *o.density_side;
    p.comm_range_km = s.comms_range;
    p.prior = prior_kind(s);
    p.target_means = truth.means;
    p.sigma_km = s.sigma;
    const std::string sw = o.stage_switch.value_or(paper ? "position" : "information");
    p.stage_switch = sw == "information" ? rt::StageSwitch::information : rt::StageSwitch::position;
    // The footprint goal (search.md's suggestion): stand off d̄ short of the goal and yaw onto it
    // when slow, so the sensor, not the airframe, is on the goal.
    const std::string goal = o.goal.value_or(paper ? "airframe" : "footprint");
    p.goal = goal == "footprint" ? rt::GoalMode::footprint : rt::GoalMode::airframe;
    const std::string fusion = o.fusion.value_or(paper ? "consensus" : "observations");
    p.fusion = fusion == "observations" ? rt::FusionRule::observations : rt::FusionRule::consensus;
    const std::string pick = o.pick.value_or(paper ? "centroid" : "greedy");
    p.pick = pick == "greedy" ? rt::GoalPick::greedy : rt::GoalPick::centroid;
    // Detour around obstacles on a visibility roadmap when the goal is hidden or a wall holds the
    // UAV (most failed runs ended with a UAV pressed against a wall before it).
    const std::string route = o.route.value_or(paper ? "direct" : "roadmap");
    p.route = route == "roadmap" ? rt::RouteMode::roadmap : rt::RouteMode::direct;
    // Both presets: every probability cell counts once in the Lloyd sums (swarm.hpp, Quadrature).
    const std::string quadrature = o.quadrature.value_or("pushforward");
    p.quadrature = quadrature == "pullback" ? rt::Quadrature::pullback : rt::Quadrature::pushforward;
    p.look_speed_fraction = o.look_speed.value_or(0.5);
    p.commit_ratio = o.commit_ratio.value_or(1.0);
    if (o.stop_tolerance) p.stop_tolerance_km = *o.stop_tolerance;
    if (o.stop_steps) p.stop_steps = *o.stop_steps;
    if (o.stagnation_change) p.stagnation_change = *o.stagnation_change;
    if (o.stagnation_steps) p.stagnation_steps = *o.stagnation_steps;
    p.seed = seed;
    std::vector<rt::UavState> uavs;
    for (const Pose2& q : truth.start) {
      rt::UavState u;
      u.position = q.position;
      u.heading_rad = q.heading_rad;
      uavs.push_back(u);
    }
    return rt::Swarm(w.map, p, std::move(uavs));
  }

  rt::Swarm swarm_;
};

class Baseline final : public Algorithm {
 public:
  Baseline(const World& w, const GroundTruth& truth, std::unique_ptr<Mover> mover)
      : world_(w), mover_(std::move(mover)) {
    grid_.grid = w.grid;
    grid_.blocked = w.blocked;
    grid_.prior = rt::make_prior(w.grid, w.blocked, prior_kind(w.scenario), truth.means, w.scenario.sigma);
    // The baselines fly a fixed plan and never come back for a confirmation look, so they declare
    // by the paper's rule: a cell is a target as soon as TP > P_max (confirm_looks = 0).
    // They have no density, so nothing around a declared cell needs clearing (clearing would only
    // blind them to a true target next to a false declaration).
    rt::MapParams mp = map_params(w.scenario);
    mp.confirm_looks = 0;
    mp.found_clear_radius_km = 0.0;
    map_ = rt::ProbabilityMap(grid_, mp);
  }

  StepOutput step(const std::vector<Pose2>& poses, const Sensor& sensor, std::mt19937_64& rng) override {
    StepOutput out;
    out.readings.reserve(poses.size());
    for (const Pose2& p : poses) {
      out.readings.push_back(sensor.read(p, rng));
      const Reading& r = out.readings.back();
      const rt::UpdateResult u = map_.update(r.cells, r.detected, world_.sensor);
      out.declared.insert(out.declared.end(), u.declared.begin(), u.declared.end());
    }
    out.next = mover_->step(poses);
    return out;
  }

  std::vector<double> snapshot() const override { return map_.tp(); }

 private:
  const World& world_;
  std::unique_ptr<Mover> mover_;
  rt::SearchGrid grid_;
  rt::ProbabilityMap map_;
};

}  // namespace

std::unique_ptr<Algorithm> make_coverage(const World& world, const GroundTruth& truth, RunStreams& streams) {
  return std::make_unique<Coverage>(world, truth, streams.planner());
}

std::unique_ptr<Algorithm> make_baseline(const World& world, const GroundTruth& truth, std::unique_ptr<Mover> mover) {
  return std::make_unique<Baseline>(world, truth, std::move(mover));
}

}  // namespace searchsim
