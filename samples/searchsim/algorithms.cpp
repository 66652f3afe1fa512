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

using diffeomap::scenario::map_params;  // the scenario's parameters: the library's (scenario_search.hpp)
using diffeomap::scenario::prior_kind;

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
    out.notes.resize(swarm_.size());
    for (int i = 0; i < swarm_.size(); ++i) {
      const rt::UavState& u = swarm_.uavs()[i];
      out.next[i].position = u.position;
      out.next[i].heading_rad = u.heading_rad;
      out.notes[i] = {u.goal, rep.safety[i] == rt::SafetyAction::blocked, rep.safety[i] == rt::SafetyAction::shortened ||
                      rep.safety[i] == rt::SafetyAction::escaped, u.detour};
    }
    return out;
  }

  std::vector<double> snapshot() const override {
    std::vector<double> tp = swarm_.probability_map(0).tp();
    for (int i = 1; i < swarm_.size(); ++i) {
      const auto& t = swarm_.probability_map(i).tp();
      for (size_t c = 0; c < tp.size(); ++c) tp[c] = std::max(tp[c], t[c]);
    }
    return tp;
  }

 private:
  static rt::Swarm make(const World& w, const GroundTruth& truth, std::uint64_t seed) {
    return rt::Swarm(w.map, diffeomap::scenario::swarm_params(w.scenario, truth.means, seed), diffeomap::scenario::initial_states(truth.start));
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
    mp.found_clear_radius = 0.0;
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
    mover_->declared(out.declared);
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
