// Checkpoints: a restored run continues bit for bit; damage is rejected with diffeomap::Error.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/scenario/scenario_search.hpp"
#include "diffeomap/scenario/target_motion.hpp"
#include "diffeomap/runtime/swarm.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;
using namespace diffeomap::runtime;
using namespace diffeomap::scenario;

namespace {
SwarmParams params() {
  SwarmParams p;
  p.target_means = {{1.5, 1.5}, {8.5, 1.5}, {5, 5.8}, {1.5, 8.5}, {8.5, 8.5}, {5, 9}};
  p.seed = 99;
  p.stage.stop_tolerance = 0.3;  // make stage switches happen within the run
  p.stage.stop_steps = 2;
  return p;
}
std::vector<UavState> uavs() {
  std::vector<UavState> u(4);
  for (int i = 0; i < 4; ++i) u[i].position = {1.0 + 2.0 * i, 1.0 + 1.5 * i};
  return u;
}
template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}
void require_same(const Swarm& a, const Swarm& b) {
  REQUIRE(a.steps() == b.steps());
  REQUIRE(a.peak_plan().tours == b.peak_plan().tours);
  REQUIRE(a.peak_plan().planned_step == b.peak_plan().planned_step);
  REQUIRE(a.peak_plan().peaks == b.peak_plan().peaks);
  REQUIRE(a.pattern_tours() == b.pattern_tours());
  REQUIRE(a.declarations().size() == b.declarations().size());
  for (int i = 0; i < a.size(); ++i) {
    const UavState& x = a.uavs()[i];
    const UavState& y = b.uavs()[i];
    REQUIRE(std::memcmp(x.position.data(), y.position.data(), sizeof(double) * 2) == 0);
    REQUIRE(std::memcmp(x.velocity.data(), y.velocity.data(), sizeof(double) * 2) == 0);
    REQUIRE(std::memcmp(&x.heading_rad, &y.heading_rad, sizeof(double)) == 0);
    REQUIRE(x.stage == y.stage);
    REQUIRE(x.detour == y.detour);
    REQUIRE(x.goal_node == y.goal_node);
    REQUIRE(x.still_steps == y.still_steps);
    REQUIRE(std::memcmp(x.goal.data(), y.goal.data(), sizeof(double) * 2) == 0);
    REQUIRE(std::memcmp(x.approach.data(), y.approach.data(), sizeof(double) * 2) == 0);
    REQUIRE(std::memcmp(&x.cell_mass, &y.cell_mass, sizeof(double)) == 0);
    REQUIRE(same_bits(a.probability_map(i).tp(), b.probability_map(i).tp()));
    REQUIRE(same_bits(a.probability_map(i).density(), b.probability_map(i).density()));
    REQUIRE(same_bits(a.probability_map(i).flags(), b.probability_map(i).flags()));
    REQUIRE(same_bits(a.probability_map(i).touched(), b.probability_map(i).touched()));
  }
}

// Footprint mode: true when some UAV within 2 d̄ of its goal, slower than 0.9 v_max (not in a
// full-speed turn, whose step the turn limit fixes whatever the aim), holds a line of approach
// more than 5° off the direction to its goal (what it would be re-taken as were it lost) and keeps
// it through the next step (its goal stays): then the saved approach decides the continuation.
bool approach_held(const Swarm& s, const std::vector<Point2>& targets) {
  const double d = s.fov_shape().center_offset();
  Swarm next = s;
  next.step(next.cell_centre_sensor(targets));
  for (int i = 0; i < s.size(); ++i) {
    const UavState& u = s.uavs()[i];
    const Vector2 to_goal = u.goal - u.position;
    if (!(u.approach.norm() > 0.0) || to_goal.norm() > 2.0 * d || to_goal.norm() < 1e-9) continue;
    if (u.approach.normalized().dot(to_goal.normalized()) > std::cos(5.0 * 3.14159265358979 / 180.0)) continue;
    if (u.velocity.norm() >= 0.9 * s.params().control.v_max) continue;
    if (next.uavs()[i].approach == u.approach) return true;
  }
  return false;
}
}  // namespace

/// A swarm saved after 40 steps and restored continues exactly as the original for 60 more steps,
/// for both quadratures (the restored swarm rebuilds the table the saved one used; 80 density
/// nodes per side for 100 cells, so that the two differ) and in every goal mode. In footprint mode
/// the save waits (from step 40) for a UAV that holds its line of approach near its goal, off the
/// direction to it (approach_held): the restored UavState::approach equals the saved one, and a
/// restore that lost it would not continue bit for bit.
TEST_CASE("checkpoint round trip continues bit for bit", "[runtime][checkpoint]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p = params();
  p.quadrature = GENERATE(Quadrature::pushforward, Quadrature::pullback);
  p.density_side = 80;
  INFO((p.quadrature == Quadrature::pushforward ? "pushforward" : "pullback"));
  SECTION("consensus fusion") { p.fusion = FusionRule::consensus; }
  SECTION("observation fusion, greedy footprint goal") {
    p.fusion = FusionRule::observations;
    p.goal = GoalMode::footprint;
    p.pick = GoalPick::greedy;
    p.probability_map.found_clear_radius = 0.3;
  }
  SECTION("roadmap detours, footprint yaw, goal hysteresis") {
    p.route = RouteMode::roadmap;
    p.goal = GoalMode::footprint;
    p.pick = GoalPick::greedy;
    p.greedy.commit_ratio = 0.8;
  }
  // The engineered preset's belief-peak plan with its roadmap and footprint goals.
  const auto peak_plan = [&] {
    p.plan = GoalPlan::peaks;
    p.route = RouteMode::roadmap;
    p.goal = GoalMode::footprint;
    p.pick = GoalPick::greedy;
    p.probability_map.found_clear_radius = 1.0;
  };
  SECTION("belief-peak plan") {
    // A replan period that does not divide the save step: the restored plan step decides when
    // the next periodic replan comes.
    peak_plan();
    p.peaks.replan_s = 17.0;
  }
  SECTION("targets that move: the maps' prediction every 3 steps") {
    // 40 is not a multiple of 3: the restored swarm must predict at step 42 over steps 39-42.
    p.motion.drift = Vector2(0.01, -0.005);
    p.motion.diffusion = 5e-4;
    p.prediction.every_steps = 3;
  }
  SECTION("belief-peak plan with the spiral pattern") {
    // Chunks held by UAVs at the save must be held by the same UAVs after the restore.
    peak_plan();
    p.pattern = CoveragePattern::spiral;
    p.spiral.chunk_length = 2.0;
  }
  Swarm a(map, p, uavs());
  for (int k = 0; k < 40; ++k) a.step(a.cell_centre_sensor(p.target_means));
  if (p.goal == GoalMode::footprint) {
    while (!approach_held(a, p.target_means) && a.steps() < 400) a.step(a.cell_centre_sensor(p.target_means));
    REQUIRE(approach_held(a, p.target_means));
  }
  const int saved_at = a.steps();
  const std::vector<UavState> saved_uavs = a.uavs();
  const std::vector<std::vector<int>> saved_chunks = a.pattern_tours();
  std::stringstream saved;
  a.save(saved);
  for (int k = 0; k < 60; ++k) a.step(a.cell_centre_sensor(p.target_means));

  Swarm b = Swarm::restore(map, saved);
  CHECK(b.steps() == saved_at);
  REQUIRE(b.params().quadrature == p.quadrature);
  for (int i = 0; i < b.size(); ++i) {
    const UavState& x = saved_uavs[i];
    const UavState& y = b.uavs()[i];
    REQUIRE(std::memcmp(x.approach.data(), y.approach.data(), sizeof(double) * 2) == 0);
    REQUIRE(std::memcmp(x.goal.data(), y.goal.data(), sizeof(double) * 2) == 0);
    REQUIRE(x.goal_node == y.goal_node);
  }
  if (p.plan == GoalPlan::peaks) {
    CHECK_FALSE(b.peak_plan().peaks.empty());  // the plan was part of what had to survive
    CHECK(b.peak_plan().planned_step >= 0);
  }
  CHECK(b.pattern_tours() == saved_chunks);
  if (p.pattern == CoveragePattern::spiral)
    CHECK(std::any_of(saved_chunks.begin(), saved_chunks.end(), [](const std::vector<int>& t) { return !t.empty(); }));
  CHECK(b.pattern_chunks().size() == a.pattern_chunks().size());
  if (p.quadrature == Quadrature::pushforward)
    CHECK(b.pushforward_table().cell == a.pushforward_table().cell);
  else
    CHECK(same_bits(b.resampling_table().weight, a.resampling_table().weight));
  for (int k = 0; k < 60; ++k) b.step(b.cell_centre_sensor(p.target_means));
  require_same(a, b);
  bool any_t2 = false;
  for (const UavState& u : a.uavs()) any_t2 = any_t2 || u.stage == Stage::T2;
  CHECK(any_t2);  // the stages were part of what had to survive
}

TEST_CASE("checkpoint files: atomic save, damaged and foreign files rejected",
          "[runtime][checkpoint]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  Swarm a(map, params(), uavs());
  for (int k = 0; k < 5; ++k) a.step(a.cell_centre_sensor({}));
  const std::string path = diffeomap::test::output_dir().string() + "/runtime_checkpoint.bin";
  a.save_file(path);
  CHECK(!std::filesystem::exists(path + ".tmp"));
  Swarm b = Swarm::restore_file(map, path);
  require_same(a, b);

  std::stringstream s;
  a.save(s);
  const std::string bytes = s.str();
  SECTION("bit flip in the payload") {
    std::string bad = bytes;
    bad[bad.size() / 2] ^= 0x10;
    std::stringstream in(bad);
    CHECK_THROWS_AS(Swarm::restore(map, in), Error);
  }
  SECTION("truncated") {
    std::stringstream in(bytes.substr(0, bytes.size() - 7));
    CHECK_THROWS_AS(Swarm::restore(map, in), Error);
  }
  SECTION("not a checkpoint") {
    std::stringstream in(std::string("hello world, this is not a checkpoint at all"));
    CHECK_THROWS_WITH(Swarm::restore(map, in), Catch::Contains("bad magic"));
  }
  SECTION("saved on another map") {
    auto other = std::make_shared<IdentityTransform>(IdentityTransform::square(9.0));
    std::stringstream in(bytes);
    CHECK_THROWS_WITH(Swarm::restore(other, in), Catch::Contains("saved on map"));
  }
  SECTION("missing file") {
    CHECK_THROWS_AS(Swarm::restore_file(map, path + ".missing"), Error);
  }
}

/// A crafted checkpoint (any byte of the map fingerprint, the parameters and the four UAV states
/// set to one of three values, with the checksum recomputed) is either restored into
/// a swarm whose parameters are all in range, or refused with diffeomap::Error: never an assertion,
/// never an enumerator that does not exist. Under the sanitizers this also covers memory errors.
TEST_CASE("checkpoint: crafted payloads with a valid checksum are restored in range or refused",
          "[runtime][checkpoint]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p = params();
  p.cell_size = 0.5;  // 400 cells: a restore is cheap, so every byte can be tried
  p.route = RouteMode::roadmap;
  p.goal = GoalMode::footprint;
  p.pick = GoalPick::greedy;
  Swarm a(map, p, uavs());
  for (int k = 0; k < 5; ++k) a.step(a.cell_centre_sensor({}));
  std::stringstream s;
  a.save(s);
  const std::string bytes = s.str();
  constexpr std::size_t kHeader = 28;  // magic, version, size, checksum
  // The payload: fingerprint, parameters, step, the generator's state (≈ 6 kB of text), the UAV
  // states, the maps. Mutate the bytes before the generator's state and those of the UAV states,
  // which start with UAV 0's position.
  const double x0 = a.uavs()[0].position.x();
  const std::size_t uav0 = bytes.find(std::string(reinterpret_cast<const char*>(&x0), sizeof x0));
  REQUIRE(uav0 != std::string::npos);
  REQUIRE(uav0 > kHeader + 400);
  std::vector<std::size_t> offsets;
  for (std::size_t k = kHeader; k < kHeader + 400; ++k) offsets.push_back(k);
  for (std::size_t k = uav0; k < uav0 + 4 * 130 && k < bytes.size(); ++k) offsets.push_back(k);
  int restored = 0, refused = 0;
  for (std::size_t k : offsets) {
    for (unsigned char v : {0x00, 0x07, 0xff}) {
      std::string bad = bytes;
      if (static_cast<unsigned char>(bad[k]) == v) continue;
      bad[k] = static_cast<char>(v);
      const std::uint64_t sum = Swarm::checkpoint_checksum(bad.substr(kHeader));
      std::memcpy(&bad[20], &sum, sizeof sum);
      std::stringstream in(bad);
      INFO("byte " << k << " set to " << int(v));
      try {
        const Swarm b = Swarm::restore(map, in);
        const SwarmParams& q = b.params();
        REQUIRE(static_cast<int>(q.quadrature) <= static_cast<int>(Quadrature::pullback));
        REQUIRE(static_cast<int>(q.route) <= static_cast<int>(RouteMode::roadmap));
        REQUIRE(static_cast<int>(q.fusion) <= static_cast<int>(FusionRule::observations));
        REQUIRE(static_cast<int>(q.goal) <= static_cast<int>(GoalMode::footprint));
        REQUIRE(static_cast<int>(q.pick) <= static_cast<int>(GoalPick::greedy));
        REQUIRE(static_cast<int>(q.stage_switch) <= static_cast<int>(StageSwitch::information));
        REQUIRE(q.cell_size > 0.0);
        REQUIRE(q.control.v_max > 0.0);
        for (const UavState& u : b.uavs()) REQUIRE(map->free_space().contains(u.position));
        ++restored;
      } catch (const Error&) {
        ++refused;
      }
    }
  }
  // Both outcomes occur: many bytes are doubles whose change is harmless, many are refused.
  CHECK(restored > 0);
  CHECK(refused > 0);
}

/// Unusual but legal parameters that the constructor accepts are restored too (found in review:
/// restore refused them): a negative density side (means "as many as the cells"), a turn limit
/// past 180°, a look-speed fraction above 1, no stop steps.
TEST_CASE("checkpoint: unusual legal parameters round-trip", "[runtime][checkpoint]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  SwarmParams p = params();
  p.density_side = GENERATE(-1, 0, 1024);
  p.control.max_turn_rad = 1.5 * kPi;  // 270°
  p.footprint.look_speed_fraction = 1.5;
  p.stage.stop_steps = 0;
  Swarm a(map, p, uavs());
  for (int k = 0; k < 3; ++k) a.step(a.cell_centre_sensor({}));
  std::stringstream s;
  a.save(s);
  Swarm b = Swarm::restore(map, s);
  require_same(a, b);
  CHECK(b.params().density_side == p.density_side);
  CHECK(b.params().control.max_turn_rad == 1.5 * kPi);
}

/// The fuzzer's seed corpus (tests/fuzz/corpus/checkpoint: payloads that fuzz_checkpoint wraps in
/// an envelope of the current version) must restore: seeds of an older format stop at the first
/// field that changed, and the fuzzer would then explore only the decoder's error paths.
TEST_CASE("checkpoint: the fuzz corpus seeds restore at the current version", "[runtime][checkpoint]") {
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  const std::filesystem::path corpus = std::filesystem::path(DIFFEOMAP_TESTS_DIR) / "fuzz/corpus/checkpoint";
  int seeds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(corpus)) {
    std::ifstream file(entry.path(), std::ios::binary);
    const std::string payload((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    std::string envelope("DMCKPT01", 8);
    const std::uint32_t version = Swarm::kCheckpointVersion;
    const std::uint64_t n = payload.size(), sum = Swarm::checkpoint_checksum(payload);
    envelope.append(reinterpret_cast<const char*>(&version), sizeof version);
    envelope.append(reinterpret_cast<const char*>(&n), sizeof n);
    envelope.append(reinterpret_cast<const char*>(&sum), sizeof sum);
    std::istringstream in(envelope + payload);
    INFO(entry.path().string());
    const Swarm s = Swarm::restore(map, in);
    CHECK(s.steps() >= 20);
    ++seeds;
  }
  CHECK(seeds >= 3);
}

TEST_CASE("checkpoint: a run's extras travel in the one format (RunExtras, version 7; 8: moving truth)", "[runtime][checkpoint]") {
  // Issue 32, item 6: Python kept a scenario run's truth and sensing stream in a container of its
  // own (host-endian, headings as points); they are the runtime checkpoint's now.
  auto map = std::make_shared<IdentityTransform>(IdentityTransform::square(10.0));
  const formats::Scenario scenario = formats::read_scenario(std::string(DIFFEOMAP_SAMPLES_DIR) + "/scenario1.json");
  ScenarioSearch run(scenario, map, 7);
  for (int k = 0; k < 10; ++k) run.step();
  std::stringstream saved;
  run.save(saved);
  const std::string bytes = saved.str();
  std::vector<Point2> ahead;
  for (int k = 0; k < 15; ++k) {
    run.step();
    for (const UavState& u : run.swarm().uavs()) ahead.push_back(u.position);
  }
  std::istringstream in(bytes);
  ScenarioSearch again = ScenarioSearch::restore(map, in);
  REQUIRE(again.swarm().steps() == 10);
  CHECK(same_bits(again.truth().targets, run.truth().targets));
  CHECK(same_bits(again.truth().means, run.truth().means));
  REQUIRE(again.truth().start.size() == run.truth().start.size());
  for (std::size_t i = 0; i < run.truth().start.size(); ++i)
    CHECK(again.truth().start[i].heading_rad == run.truth().start[i].heading_rad);
  std::vector<Point2> replay;
  for (int k = 0; k < 15; ++k) {
    again.step();
    for (const UavState& u : again.swarm().uavs()) replay.push_back(u.position);
  }
  CHECK(same_bits(replay, ahead));  // the sensing stream resumed where it was

  // Targets that move: the truth and its motion stream resume too, and the targets' positions
  // are target_paths' (what searchsim's oracle and bound know) at every step.
  formats::Scenario moving = scenario;
  moving.motion = formats::TargetMotion{{Vector2(0.01, -0.004)}, 2e-4};
  ScenarioSearch walk(moving, map, 7);
  const auto paths = target_paths(*moving.motion, map->free_space(), moving.dt_s, 40, walk.truth().targets,
                                            RunStreams(7).motion);
  for (int k = 0; k < 10; ++k) walk.step();
  CHECK(same_bits(walk.truth().targets, paths[10]));
  std::stringstream walk_saved;
  walk.save(walk_saved);
  for (int k = 0; k < 15; ++k) walk.step();
  ScenarioSearch walk_again = ScenarioSearch::restore(map, walk_saved);
  for (int k = 0; k < 15; ++k) walk_again.step();
  CHECK(same_bits(walk_again.truth().targets, walk.truth().targets));
  CHECK(same_bits(walk_again.truth().targets, paths[25]));
  CHECK(walk_again.swarm().params().motion.drift == Vector2(0.01, -0.004));
  CHECK(walk_again.swarm().probability_map(0).tp() == walk.swarm().probability_map(0).tp());

  // a swarm with simulated targets keeps them; it is not a scenario run
  Swarm swarm(map, params(), uavs());
  RunExtras extras;
  extras.kind = RunExtras::Kind::simulated;
  extras.targets = {{2.5, 3.5}, {7.25, 8.0}};
  std::stringstream plain;
  swarm.save(plain, extras);
  RunExtras back;
  std::istringstream plain_in(plain.str());
  (void)Swarm::restore(map, plain_in, &back);
  CHECK(back.kind == RunExtras::Kind::simulated);
  CHECK(same_bits(back.targets, extras.targets));
  std::istringstream not_a_run(plain.str());
  CHECK_THROWS_WITH(ScenarioSearch::restore(map, not_a_run), Catch::Contains("not a scenario run"));
}
