// One property suite that every goal source runs (as Sophus's tests.hpp runs one suite per
// group): on the compiled fixture map (a square with a collapsed block), with fixed seeds,
//  - every goal a source gives lies in Q̂ (steered goals) or in F (flown goals);
//  - no UAV ever leaves F;
//  - a run is deterministic for a seed, and a copied swarm continues as the original does;
// and a source of the embedder's own, put in front of compose()'s parts by a Composer, is asked
// first.
#include <catch2/catch.hpp>

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "diffeomap/runtime/centroid_goal.hpp"
#include "diffeomap/runtime/composition.hpp"
#include "diffeomap/runtime/map.hpp"
#include "diffeomap/runtime/swarm.hpp"
#include "map_fixture.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;

namespace {

/// Forwards to a source and keeps every goal it gave, to check them after the step.
class RecordingGoal final : public GoalSource {
 public:
  explicit RecordingGoal(std::shared_ptr<GoalSource> inner, std::shared_ptr<std::vector<Goal>> log)
      : inner_(std::move(inner)), log_(std::move(log)) {}
  void update(const SearchContext& context) override { inner_->update(context); }
  std::optional<Goal> goal(const SearchContext& context, int uav, const CellMoments& cell) const override {
    std::optional<Goal> g = inner_->goal(context, uav, cell);
    if (g) log_->push_back(*g);
    return g;
  }
  std::shared_ptr<GoalSource> clone() const override {
    return std::make_shared<RecordingGoal>(inner_->clone(), std::make_shared<std::vector<Goal>>());
  }

 private:
  std::shared_ptr<GoalSource> inner_;
  std::shared_ptr<std::vector<Goal>> log_;
};

/// A goal source of an embedder's own: every UAV heads for one fixed point of F.
class FixedPointGoal final : public GoalSource {
 public:
  explicit FixedPointGoal(Point2 point) : point_(point) {}
  std::optional<Goal> goal(const SearchContext& context, int, const CellMoments&) const override {
    return steer_to(context.transform, point_);  // nullopt leaves the UAV to the next source
  }
  std::shared_ptr<GoalSource> clone() const override { return std::make_shared<FixedPointGoal>(*this); }

 private:
  Point2 point_;
};

struct SourceCase {
  std::string name;
  SwarmParams params;
};

std::vector<SourceCase> source_cases() {
  SwarmParams base;
  base.cell_size = 0.25;
  base.target_means = {{2.0, 2.0}, {8.0, 7.5}};
  base.sigma = 1.0;
  base.control.v_max = 0.02;
  std::vector<SourceCase> cases;
  SourceCase centroid{"centroid (paper)", base};
  cases.push_back(centroid);
  SourceCase greedy{"greedy peak", base};
  greedy.params.pick = GoalPick::greedy;
  cases.push_back(greedy);
  SourceCase peaks{"belief-peak plan", base};
  peaks.params.plan = GoalPlan::peaks;
  peaks.params.pick = GoalPick::greedy;
  cases.push_back(peaks);
  SourceCase spiral{"belief-peak plan with the spiral, on the roadmap", base};
  spiral.params.plan = GoalPlan::peaks;
  spiral.params.pattern = CoveragePattern::spiral;
  spiral.params.pick = GoalPick::greedy;
  spiral.params.route = RouteMode::roadmap;
  spiral.params.roadmap.margin = 0.2;
  spiral.params.control.clearance = 0.05;
  spiral.params.sensor.false_alarm = 0.0;  // peaks erode, so the pattern gets UAVs
  cases.push_back(spiral);
  return cases;
}

std::vector<UavState> starts(std::uint64_t seed, const Transform& map) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> coordinate(0.2, 9.8), angle(-3.0, 3.0);
  std::vector<UavState> uavs;
  while (uavs.size() < 4) {
    UavState u;
    u.position = Point2(coordinate(rng), coordinate(rng));
    u.heading_rad = angle(rng);
    if (map.free_space().contains(u.position)) uavs.push_back(u);
  }
  return uavs;
}

/// compose()'s parts with every goal source recorded into `log`.
Composer recording(std::shared_ptr<std::vector<Goal>> log) {
  return [log](const SwarmParams& p, const SearchContext& context, std::shared_ptr<const FreeSpace> free) {
    Composition c = compose(p, context, std::move(free));
    for (auto& source : c.goals) source = std::make_shared<RecordingGoal>(source, log);
    c.peak_plan.reset();  // the recorder stands in its place (its state is not checkpointed here)
    return c;
  };
}

bool same_run(const Swarm& a, const Swarm& b) {
  if (a.steps() != b.steps()) return false;
  for (int i = 0; i < a.size(); ++i) {
    const UavState& u = a.uavs()[static_cast<std::size_t>(i)];
    const UavState& v = b.uavs()[static_cast<std::size_t>(i)];
    if (u.position != v.position || u.heading_rad != v.heading_rad || u.goal != v.goal) return false;
    if (a.probability_map(i).tp() != b.probability_map(i).tp()) return false;
  }
  return a.declarations().size() == b.declarations().size();
}

}  // namespace

TEST_CASE("goal sources: goals in Q-hat or F, UAVs in F, deterministic for a seed", "[runtime][goals][property]") {
  const auto map = std::make_shared<Map>(fixture::square_with_block());
  const Box2 image = map->image_box();
  const std::vector<Point2> targets{{2.3, 1.8}, {7.6, 7.9}};
  for (const SourceCase& c : source_cases()) {
    for (std::uint64_t seed : {3u, 11u}) {
      INFO(c.name << ", seed " << seed);
      SwarmParams p = c.params;
      p.seed = seed;
      auto log = std::make_shared<std::vector<Goal>>();
      Swarm swarm(map, p, starts(seed, *map), recording(log));
      Swarm twin(map, p, starts(seed, *map));
      int flown = 0;
      for (int k = 0; k < 150; ++k) {
        swarm.step(swarm.cell_centre_sensor(targets));
        twin.step(twin.cell_centre_sensor(targets));
        for (const Goal& g : *log) {
          if (g.approach == Goal::Approach::fly) {
            ++flown;
            REQUIRE(g.p);
            CHECK(map->free_space().contains(*g.p));
          } else {
            CHECK(image.contains(g.q));
            if (g.p) CHECK(map->free_space().contains(*g.p));
          }
        }
        log->clear();
        for (const UavState& u : swarm.uavs()) REQUIRE(map->free_space().contains(u.position));
        // The recorder changes nothing: the same run as compose()'s own parts.
        REQUIRE(same_run(swarm, twin));
      }
      if (c.params.pattern == CoveragePattern::spiral) CHECK(flown > 0);
      // A copy continues on its own, exactly as the original.
      Swarm copy = twin;
      for (int k = 0; k < 50; ++k) {
        twin.step(twin.cell_centre_sensor(targets));
        copy.step(copy.cell_centre_sensor(targets));
      }
      CHECK(same_run(twin, copy));
    }
  }
}

TEST_CASE("goal sources: an embedder's own source in front of compose()'s is asked first", "[runtime][goals]") {
  const auto map = std::make_shared<Map>(fixture::square_with_block());
  const Point2 rendezvous(8.5, 1.5);
  const Composer with_rendezvous = [rendezvous](const SwarmParams& p, const SearchContext& context,
                                                std::shared_ptr<const FreeSpace> free) {
    Composition c = compose(p, context, std::move(free));
    c.goals.insert(c.goals.begin(), std::make_shared<FixedPointGoal>(rendezvous));
    return c;
  };
  SwarmParams p;
  p.cell_size = 0.25;
  p.target_means = {{2.0, 8.0}};
  Swarm swarm(map, p, starts(5, *map), with_rendezvous);
  for (int k = 0; k < 600; ++k) swarm.step(swarm.cell_centre_sensor({}));
  for (const UavState& u : swarm.uavs()) {
    CHECK(u.goal == rendezvous);
    CHECK((u.position - rendezvous).norm() < 0.5);
  }
}

TEST_CASE("goal sources: the paper's, paper-min and the engineered search are named compositions", "[runtime][goals]") {
  const auto map = std::make_shared<Map>(fixture::square_with_block());
  SwarmParams p;
  p.cell_size = 0.25;
  p.target_means = {{2.0, 2.0}};
  p.control.clearance = 0.05;
  p.roadmap.margin = 0.2;
  use_paper_search(p);
  const Swarm paper(map, p, starts(2, *map));
  const Composition& a = paper.composition();
  REQUIRE(a.goals.size() == 1);
  CHECK(dynamic_cast<const CentroidGoal*>(a.goals[0].get()));
  CHECK(dynamic_cast<const StraightRouting*>(a.routing.get()));
  CHECK(dynamic_cast<const ConsensusFusion*>(a.fusion.get()));
  CHECK_FALSE(a.peak_plan);
  // paper-min: the paper's parts but the cell's greedy peak, the footprint on the goal and the
  // information stage switch (the forward ablation's three changes).
  SwarmParams q = p;
  use_paper_min_search(q);
  CHECK(q.goal == GoalMode::footprint);
  CHECK(q.stage_switch == StageSwitch::information);
  CHECK(q.fusion == p.fusion);
  CHECK(q.route == p.route);
  CHECK(q.plan == p.plan);
  CHECK(q.pattern == p.pattern);
  const Swarm paper_min(map, q, starts(2, *map));
  const Composition& m = paper_min.composition();
  REQUIRE(m.goals.size() == 1);
  CHECK(dynamic_cast<const GreedyPeakGoal*>(m.goals[0].get()));
  CHECK(dynamic_cast<const StraightRouting*>(m.routing.get()));
  CHECK(dynamic_cast<const ConsensusFusion*>(m.fusion.get()));
  CHECK_FALSE(m.peak_plan);
  use_engineered_search(p);
  const Swarm engineered(map, p, starts(2, *map));
  const Composition& b = engineered.composition();
  REQUIRE(b.goals.size() == 2);
  REQUIRE(b.peak_plan);
  CHECK(b.goals[0] == b.peak_plan);
  CHECK(b.peak_plan->pattern() != nullptr);  // the spiral, for UAVs without a peak
  CHECK(dynamic_cast<const GreedyPeakGoal*>(b.goals[1].get()));
  CHECK(dynamic_cast<const RoadmapRouting*>(b.routing.get()));
  CHECK(dynamic_cast<const ObservationFusion*>(b.fusion.get()));
  CHECK(p.peaks.share == 0.95);
}
