// searchsim: same seed → same trajectory; the incursion counter catches injected incursions;
// metrics on tiny hand-built cases; a bad scenario gets its one clear line.
#include <catch2/catch.hpp>

#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>

#include "../common/cli_run.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/scenario.hpp"
#include "diffeomap/runtime/transform.hpp"
#include "geometry.hpp"
#include "mapcache.hpp"
#include "motion.hpp"
#include "report.hpp"
#include "sim.hpp"
#include "world.hpp"

using namespace searchsim;
namespace rt = diffeomap::runtime;
using diffeomap::test::quoted;

namespace {

const std::string kTiny = std::string(DIFFEOMAP_TEST_DATA) + "/scenarios/tiny.json";

/// The tiny world: 2 km square, one 0.4 km block in the middle, φ = identity (the block is seen by
/// the safety step only), so these tests need no compiled map.
std::unique_ptr<World> tiny_world(diffeomap::formats::Scenario s = diffeomap::formats::read_scenario(kTiny)) {
  auto map = load_transform("identity", s.environment_path);
  return make_world(s, map, "");
}

FreeSpace tiny_free() {
  return FreeSpace({{0, 0}, {2, 0}, {2, 2}, {0, 2}}, {{{0.8, 0.8}, {1.2, 0.8}, {1.2, 1.2}, {0.8, 1.2}}});
}

Pose2 pose(double x, double y, double h = 0.0) {
  Pose2 p;
  p.position = Point2(x, y);
  p.heading_rad = h;
  return p;
}

std::string run_capture(const std::string& args, int& status) {
  const std::string cmd = quoted(SEARCHSIM_EXE) + " " + args + " 2>&1";
  FILE* f = popen(cmd.c_str(), "r");
  REQUIRE(f != nullptr);
  std::string out;
  std::array<char, 512> buf{};
  while (fgets(buf.data(), buf.size(), f)) out += buf.data();
  status = pclose(f);
  return out;
}

}  // namespace

namespace {
// FreeSpace::contains as the referee first wrote it, a scan of every ring (no index, no raster).
bool contains_by_scan(const FreeSpace& f, const Point2& p, double clearance) {
  const double dr = distance_to_ring(p, f.region());
  if (!point_in_ring(p, f.region()) && dr > f.eps()) return false;
  if (clearance > 0.0 && dr < clearance) return false;
  for (const Ring& o : f.obstacles()) {
    const double d = distance_to_ring(p, o);
    if (point_in_ring(p, o) && d > f.eps()) return false;
    if (clearance > 0.0 && d < clearance) return false;
  }
  return true;
}
}  // namespace

TEST_CASE("referee geometry over many obstacles: each answer is that of every obstacle on its own",
          "[searchsim][incursion]") {
  // F = Q minus the union of the obstacles, so a point or segment is free in F exactly when it is
  // free beside each obstacle alone: this checks the obstacle index (which only narrows the
  // candidates) against one-obstacle free spaces, where it has nothing to leave out; and the
  // clearance against the distance to every ring.
  const Ring region{{0, 0}, {6, 0}, {6, 6}, {0, 6}};
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(0.0, 6.0), size(0.15, 0.5);
  std::vector<Ring> blocks;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const Point2 c(0.5 + i + 0.2 * (u(rng) / 6.0 - 0.5), 0.5 + j + 0.2 * (u(rng) / 6.0 - 0.5));
      const double w = size(rng), h = size(rng);
      blocks.push_back({c + Vector2(-w, -h), c + Vector2(w, -h), c + Vector2(w, h), c + Vector2(-w, h)});
    }
  const FreeSpace all(region, blocks);
  std::vector<FreeSpace> each;
  for (const Ring& b : blocks) each.emplace_back(region, std::vector<Ring>{b});
  const auto every = [&](auto&& query) {
    for (const FreeSpace& f : each)
      if (!query(f)) return false;
    return true;
  };
  int blocked = 0, free_points = 0;
  for (int k = 0; k < 400; ++k) {
    const Point2 a(u(rng), u(rng));
    // Short and long segments, some axis-aligned along a block's side.
    const Point2 b = k % 4 == 0 ? Point2(a.x(), u(rng)) : k % 4 == 1 ? Point2(a + 0.3 * Vector2(u(rng) - 3, u(rng) - 3)) : Point2(u(rng), u(rng));
    const double clearance = 0.05;
    INFO("k = " << k);
    const bool free_ab = all.segment_free(a, b);
    CHECK(free_ab == every([&](const FreeSpace& f) { return f.segment_free(a, b); }));
    CHECK(all.segment_clear(a, b, clearance) == every([&](const FreeSpace& f) { return f.segment_clear(a, b, clearance); }));
    CHECK(all.contains(a) == every([&](const FreeSpace& f) { return f.contains(a); }));
    CHECK(all.contains(a, clearance) == every([&](const FreeSpace& f) { return f.contains(a, clearance); }));
    CHECK(all.contains(a, clearance) == contains_by_scan(all, a, clearance));
    if (all.contains(a)) {
      double nearest = distance_to_ring(a, all.region());  // the rings as stored (CCW)
      for (const Ring& o : all.obstacles()) nearest = std::min(nearest, distance_to_ring(a, o));
      CHECK(all.clearance(a) == nearest);
      // Clearances a hair either side of the point's room, where the bound raster cannot decide.
      for (const double c : {nearest * (1 - 1e-9), nearest * (1 + 1e-9)})
        CHECK(all.contains(a, c) == contains_by_scan(all, a, c));
      ++free_points;
    }
    blocked += !free_ab;
  }
  CHECK(blocked > 100);  // most long segments cross a block
  CHECK(free_points > 100);
  // No obstacle at all: only the region decides.
  const FreeSpace open(region, {});
  CHECK(open.segment_free({0.5, 0.5}, {5.5, 5.5}));
  CHECK(open.segment_clear({0.5, 0.5}, {5.5, 5.5}, 0.1));
  CHECK_FALSE(open.segment_free({0.5, 0.5}, {6.5, 5.5}));
  CHECK(open.clearance({1.0, 3.0}) == distance_to_ring({1.0, 3.0}, open.region()));
  CHECK(open.contains({1.0, 3.0}, 0.99));
  CHECK_FALSE(open.contains({1.0, 3.0}, 1.01));
}

TEST_CASE("segment_free: crossings, corner cuts, touching edges and corners", "[searchsim][incursion]") {
  const FreeSpace f = tiny_free();
  CHECK_FALSE(f.segment_free({0.5, 1.0}, {1.5, 1.0}));   // straight through the block
  CHECK_FALSE(f.segment_free({0.7, 0.7}, {1.3, 1.3}));   // through two corners (diagonal)
  CHECK_FALSE(f.segment_free({0.6, 1.4}, {1.0, 1.0}));   // in through a corner, ends inside
  CHECK_FALSE(f.segment_free({0.75, 0.9}, {0.85, 0.9})); // a 50 m nick into the block
  CHECK_FALSE(f.segment_free({1.9, 1.0}, {2.1, 1.0}));   // leaves the region
  // Regression (scenario2, sweep, seed 46): a 24 µm step ending 23 nm inside an obstacle. The
  // midpoint of the inner piece is only half as deep, below the tolerance; the end is not.
  {
    const FreeSpace tri({{0, 0}, {10, 0}, {10, 10}, {0, 10}}, {{{1.5, 6.5}, {3, 6}, {3.5, 7.5}, {2.5, 8.5}, {1.2, 8}}});
    const Point2 outside(2.5109697526411074, 8.4890545149011096);
    const Point2 inside_by_23nm(2.5109453388409642, 8.4890546280837906);
    CHECK_FALSE(tri.segment_free(outside, inside_by_23nm));
    CHECK_FALSE(tri.segment_free(inside_by_23nm, inside_by_23nm));
  }
  CHECK(f.segment_free({0.6, 1.2}, {1.0, 1.2}));          // along the top edge
  CHECK(f.segment_free({0.6, 1.0}, {1.0, 1.4}));          // touches the corner (0.8, 1.2) only
  CHECK(f.segment_free({0.0, 0.0}, {2.0, 0.0}));          // along the region boundary
  CHECK(f.segment_free({0.1, 0.1}, {0.1, 0.1}));          // standing still
  CHECK(f.contains({0.8, 1.0}));                          // on the obstacle boundary: free
  CHECK_FALSE(f.contains({1.0, 1.0}));
  CHECK(f.free_area() == Approx(4.0 - 0.16));

  // Property: random segments; a segment is free exactly when 400 samples along it are free.
  std::mt19937_64 rng(7);
  int disagreements = 0;
  for (int n = 0; n < 2000; ++n) {
    const Point2 a(2 * uniform01(rng), 2 * uniform01(rng)), b(2 * uniform01(rng), 2 * uniform01(rng));
    bool sampled = true;
    for (int k = 0; k <= 400; ++k) sampled = sampled && f.contains(a + (b - a) * (k / 400.0));
    if (sampled != f.segment_free(a, b)) ++disagreements;
  }
  CHECK(disagreements <= 2);  // only segments grazing the block by < 1/400 of their length may differ
}

TEST_CASE("the referee counts an injected incursion and a kinematic violation", "[searchsim][incursion]") {
  auto w = tiny_world();
  Referee ref(w->scenario, w->free, w->grid, {});
  ref.move({pose(0.5, 0.5), pose(0.75, 1.0)}, {pose(0.6, 0.5), pose(0.85, 1.0)});  // UAV 1 nicks the block
  CHECK(ref.metrics().incursions == 1);
  CHECK(ref.metrics().kinematic_violations == 0);
  ref.move({pose(0.5, 0.5)}, {pose(0.5, 0.62)});  // 120 m in one 1 s step at 100 m/s
  CHECK(ref.metrics().kinematic_violations == 1);
  ref.move({pose(0.5, 0.5, 0.0)}, {pose(0.55, 0.5, 1.5)});  // turns 86° > 60°
  CHECK(ref.metrics().kinematic_violations == 2);
  ref.move({pose(0.5, 0.5, 0.0)}, {pose(0.6, 0.5, 0.5)});  // legal
  CHECK(ref.metrics().incursions == 1);
  CHECK(ref.metrics().kinematic_violations == 2);
}

TEST_CASE("metrics on a tiny hand-built case", "[searchsim][metrics]") {
  auto w = tiny_world();
  const int t0 = *w->grid.cell_of({0.55, 1.55}), t1 = *w->grid.cell_of({1.55, 0.55});
  Referee ref(w->scenario, w->free, w->grid, {t0, t1});
  auto reading = [](std::vector<int> cells) {
    Reading r;
    for (int c : cells) r.cells.push_back({c, 0.9});
    r.detected.assign(cells.size(), 0);
    return r;
  };
  ref.observe({reading({1, 2}), reading({2, 3})});  // cell 2 seen twice in one step: 1 repeat
  ref.observe({reading({3, 4})});                   // cell 3 again: 1 repeat
  CHECK(ref.metrics().observations == 6);
  CHECK(ref.metrics().repeated == 2);
  CHECK(ref.metrics().repeat_rate() == Approx(2.0 / 6.0));
  // Cell 2: UAV 1 re-saw UAV 0's look of the same step (a revisit); cell 3: UAV 0 re-saw UAV 1's
  // look of the previous step (a revisit: another UAV).
  CHECK(ref.metrics().revisited == 2);
  ref.observe({reading({4})});  // UAV 0 sees cell 4 again one step later: the FoV's own overlap
  CHECK(ref.metrics().repeated == 3);
  CHECK(ref.metrics().revisited == 2);
  ref.declare({t0, 5}, 12.0);  // one hit, one false target
  ref.declare({t0, 5}, 13.0);  // judged once
  CHECK(ref.metrics().found() == 1);
  CHECK(ref.metrics().found_time_s[0] == Approx(12.0));
  CHECK(std::isnan(ref.metrics().found_time_s[1]));
  CHECK(ref.metrics().false_targets == 1);
  CHECK_FALSE(ref.metrics().time_all_s);
  ref.declare({t1}, 40.0);
  REQUIRE(ref.metrics().time_all_s);
  CHECK(*ref.metrics().time_all_s == Approx(40.0));

  // Aggregation: two runs, one success at 40 s, one with a target missing.
  RunRecord a, b;
  a.seed = 1;
  a.found_time_s = {12.0, 40.0};
  a.observations = 100;
  a.repeated = 10;
  a.false_targets = 1;
  a.held_s = 3.0;
  b.held_s = 1.0;
  b.seed = 2;
  b.found_time_s = {30.0, std::nan("")};
  b.observations = 100;
  b.repeated = 30;
  const auto j = summarize({a, b}, 2, 100.0, 10.0);
  CHECK(j["success_rate"].get<double>() == Approx(0.5));
  CHECK(j["mean_time_all_s"].get<double>() == Approx(40.0));
  CHECK(j["repeat_rate"].get<double>() == Approx(0.2));
  CHECK(j["false_targets"].get<double>() == Approx(0.5));
  CHECK(j["incursions"].get<int>() == 0);
  CHECK(j["mean_held_s"].get<double>() == Approx(2.0));
  const auto f = j["found_vs_time"]["mean_found"];
  CHECK(f[0].get<double>() == Approx(0.0));   // t = 0
  CHECK(f[2].get<double>() == Approx(0.5));   // t = 20: run a has one
  CHECK(f[4].get<double>() == Approx(1.5));   // t = 40: a has two, b one
  // A run that finished after the horizon does not count as a success.
  const auto late = summarize({a}, 2, 30.0, 10.0);
  CHECK(late["success_rate"].get<double>() == Approx(0.0));
  CHECK(late["mean_time_all_s"].is_null());
  // Records survive the JSON round trip that merge relies on.
  const RunRecord back = record_from_json(to_json(b), "test");
  CHECK(back.seed == 2);
  CHECK(std::isnan(back.found_time_s[1]));
  CHECK(back.repeated == 30);
  CHECK(back.held_s == Approx(1.0));
}

TEST_CASE("the same seed gives the same trajectory, another seed another one", "[searchsim][determinism]") {
  auto w = tiny_world();
  RunOptions opt;
  opt.trace = true;
  opt.horizon_s = 60;
  opt.stop_when_all_found = false;
  for (auto alg : {AlgorithmKind::coverage, AlgorithmKind::sweep, AlgorithmKind::random}) {
    INFO(to_string(alg));
    const RunResult a = run_once(*w, alg, 42, opt);
    const RunResult b = run_once(*w, alg, 42, opt);
    const RunResult c = run_once(*w, alg, 43, opt);
    REQUIRE(a.trace->poses.size() == b.trace->poses.size());
    bool same = true, differs = false;
    for (size_t k = 0; k < a.trace->poses.size(); ++k)
      for (size_t i = 0; i < a.trace->poses[k].size(); ++i) {
        same = same && a.trace->poses[k][i].position == b.trace->poses[k][i].position &&
               a.trace->poses[k][i].heading_rad == b.trace->poses[k][i].heading_rad;
        if (k < c.trace->poses.size())
          differs = differs || a.trace->poses[k][i].position != c.trace->poses[k][i].position;
      }
    CHECK(same);
    CHECK(a.metrics.observations == b.metrics.observations);
    CHECK(a.metrics.declared_cells == b.metrics.declared_cells);
    // tiny.json gives the start poses, so a new seed changes only the sensing (and random's goals).
    if (alg == AlgorithmKind::random) CHECK(differs);
    CHECK(a.metrics.incursions == 0);
    CHECK(a.metrics.kinematic_violations == 0);
  }
}

TEST_CASE("random starts and sampled targets are free and replayable", "[searchsim][truth]") {
  auto s = diffeomap::formats::read_scenario(kTiny);
  s.initial_poses.clear();
  s.uav_count = 4;
  s.truth = diffeomap::formats::TargetTruth::sampled;
  auto w = tiny_world(s);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    RunStreams a(seed), b(seed);
    const GroundTruth ta = draw_truth(s, w->map->free_space(), a.truth), tb = draw_truth(s, w->map->free_space(), b.truth);
    REQUIRE(ta.targets.size() == 2);
    REQUIRE(ta.start.size() == 4);
    for (size_t k = 0; k < 2; ++k) {
      CHECK(w->free.contains(ta.targets[k]));
      CHECK(ta.targets[k] == tb.targets[k]);
    }
    for (const Pose2& p : ta.start) CHECK(w->free.contains(p.position, 0.1));
  }
}

TEST_CASE("baseline paths and sweep lanes stay obstacle-free", "[searchsim][baselines]") {
  const FreeSpace f = tiny_free();
  const PathPlanner planner(f, 0.15);
  std::mt19937_64 rng(3);
  for (int n = 0; n < 200; ++n) {
    const Point2 a = *random_free_point(f, rng, 0.05), b = *random_free_point(f, rng, 0.05);
    const auto path = planner.path(a, b);
    REQUIRE(path);
    Point2 prev = a;
    for (const Point2& q : *path) {
      CHECK(f.segment_free(prev, q));
      prev = q;
    }
    CHECK((path->back() - b).norm() == Approx(0.0).margin(1e-12));
  }
  const auto runs = lane_runs(f, 1.0, 0.15);  // the line y = 1 is cut by the block
  REQUIRE(runs.size() == 2);
  CHECK(runs[0].b.x() == Approx(0.65));
  CHECK(runs[1].a.x() == Approx(1.35));
}

TEST_CASE("a bad scenario file gets its one clear line and exit code 1", "[searchsim][errors]") {
  int status = 0;
  const std::string dir = std::string(DIFFEOMAP_TEST_DATA) + "/scenarios/";
  const std::string out =
      run_capture("run " + quoted(dir + "bad_p0.json") + " --map identity", status);
  CHECK(out == "searchsim: bad_p0.json: sensor.p0: must be in (0,1]\n");
  CHECK(WEXITSTATUS(status) == 1);
  auto s = diffeomap::formats::read_scenario(kTiny);
  s.means[0] = Point2(1.0, 1.0);  // inside the block
  auto w = tiny_world(s);
  RunStreams st(1);
  CHECK_THROWS_WITH(draw_truth(s, w->map->free_space(), st.truth),
                    "tiny.json: targets.means[0]: (1, 1) is not in the free space");
}

#ifdef DIFFEOMAP_MAPCOMPILER
#include <chrono>
#include <filesystem>
#include "../common/test_output.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/formats/io.hpp"
#include "diffeomap/version.hpp"
/// A copy of tests/data/scenarios/tiny.geojson alone in a new folder `name` of the test's own.
std::filesystem::path fresh_environment(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = diffeomap::test::output_dir() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path env = dir / "tiny.geojson";
  fs::copy_file(fs::path(DIFFEOMAP_TEST_DATA) / "scenarios" / "tiny.geojson", env);
  return env;
}

TEST_CASE("the compiled map is cached beside the environment and rebuilt when its content is not the "
          "environment's", "[searchsim][cache]") {
  namespace fs = std::filesystem;
  const fs::path env = fresh_environment("searchsim_cache");
  const std::string map = ensure_map(env.string(), true);
  CHECK(map == (env.parent_path() / "tiny.dmap").string());
  REQUIRE(fs::exists(map));
  const auto provenance = diffeomap::formats::read_dmap_provenance(map);
  CHECK(provenance.source_hash == diffeomap::formats::content_hash(diffeomap::formats::read_file(env.string())));
  CHECK(provenance.generator == diffeomap::kCompilerGenerator);
  const auto t1 = fs::last_write_time(map);
  CHECK(ensure_map(env.string(), true) == map);  // fresh: not rebuilt
  CHECK(fs::last_write_time(map) == t1);
  // Modification times no longer decide (issue 32, item 8): a map older than the environment
  // and the compiler, whose content matches, is used as it is.
  const fs::path compiler = mapcompiler_path();
  REQUIRE(fs::is_regular_file(compiler));
  fs::last_write_time(map, fs::last_write_time(compiler) - std::chrono::hours(24));
  const auto old = fs::last_write_time(map);
  CHECK(ensure_map(env.string(), true) == map);
  CHECK(fs::last_write_time(map) == old);
  // The environment's bytes changed though its time says it is older than the map: rebuilt.
  {
    std::string text = diffeomap::formats::read_file(env.string());
    text += "\n";  // the same environment, other bytes
    diffeomap::formats::write_file_atomically(env.string(), text);
  }
  fs::last_write_time(env, old - std::chrono::hours(1));
  ensure_map(env.string(), true);
  CHECK(fs::last_write_time(map) > old);
  CHECK(diffeomap::formats::read_dmap_provenance(map).source_hash ==
        diffeomap::formats::content_hash(diffeomap::formats::read_file(env.string())));
  // Another compiler's map (its generator differs): rebuilt, whatever the times.
  {
    auto m = diffeomap::formats::read_dmap(map);
    m.generator = "diffeomap mapcompiler 0.0.9";
    diffeomap::formats::write_dmap(map, m);
  }
  ensure_map(env.string(), true);
  CHECK(diffeomap::formats::read_dmap_provenance(map).generator == diffeomap::kCompilerGenerator);
  const auto t = load_transform(map, env.string());
  const auto q = t->phi({0.3, 0.3});
  REQUIRE(q);
  CHECK(!t->phi({1.0, 1.0}));  // inside the block: not in F
}

TEST_CASE("a shipped map in a read-only folder, older than the compiler, is used when it matches",
          "[searchsim][cache]") {
  namespace fs = std::filesystem;
  const fs::path env = fresh_environment("shipped"), dir = env.parent_path();
  const std::string map = ensure_map(env.string(), true);
  const std::string bytes = diffeomap::formats::read_file(map);
  fs::last_write_time(map, fs::last_write_time(mapcompiler_path()) - std::chrono::hours(24 * 30));
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                           fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  // No compiler at all (root ignores the folder's permissions, so this proves nothing is
  // compiled): the shipped map is still the one used.
  ::setenv("DIFFEOMAP_MAPCOMPILER", (dir / "no-such-mapcompiler").c_str(), 1);
  std::string used;
  CHECK_NOTHROW(used = ensure_map(env.string(), true));
  ::unsetenv("DIFFEOMAP_MAPCOMPILER");
  fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add);
  CHECK(used == map);
  CHECK(diffeomap::formats::read_file(map) == bytes);
}
#endif

TEST_CASE("bench shards merge to the unsharded result", "[searchsim][bench]") {
  namespace fs = std::filesystem;
  const fs::path dir = diffeomap::test::output_dir() / "searchsim_shards";
  fs::create_directories(dir);
  const std::string common =
      "bench " + quoted(kTiny) + " --runs 4 --threads 1 --map identity --horizon 40 --json";
  int status = 0;
  auto run_to = [&](const std::string& args, const fs::path& out) {
    const std::string cmd =
        quoted(SEARCHSIM_EXE) + " " + args + " > " + quoted(out) + " 2>/dev/null";
    REQUIRE(std::system(cmd.c_str()) == 0);
  };
  run_to(common, dir / "all.json");
  run_to(common + " --shard 0/2", dir / "s0.json");
  run_to(common + " --shard 1/2", dir / "s1.json");
  run_to("merge --json " + quoted(dir / "s0.json") + " " + quoted(dir / "s1.json"),
         dir / "merged.json");
  auto load = [](const fs::path& p) {
    std::ifstream in(p);
    nlohmann::json j;
    in >> j;
    return j;
  };
  const auto all = load(dir / "all.json"), merged = load(dir / "merged.json");
  CHECK(merged["runs"] == 4);
  for (const char* alg : {"coverage", "sweep", "random"}) {
    INFO(alg);
    for (const char* key : {"success_rate", "repeat_rate", "revisit_rate", "incursions", "false_targets"})
      CHECK(merged["algorithms"][alg][key].get<double>() == Approx(all["algorithms"][alg][key].get<double>()));
    CHECK(merged["algorithms"][alg]["found_vs_time"]["mean_found"] == all["algorithms"][alg]["found_vs_time"]["mean_found"]);
  }
  // The same shard twice is refused.
  const std::string out =
      run_capture("merge " + quoted(dir / "s0.json") + " " + quoted(dir / "s0.json"), status);
  CHECK(out.find("appears in two shards") != std::string::npos);
  CHECK(WEXITSTATUS(status) == 1);
}

TEST_CASE("presets: paper-min is the paper's preset with the forward ablation's three changes", "[searchsim][presets]") {
  namespace f = diffeomap::formats;
  namespace rt = diffeomap::runtime;
  auto s = f::read_scenario(std::string(DIFFEOMAP_SAMPLES_DIR) + "/scenario1.json");
  s.coverage.preset = f::CoveragePreset::paper;
  const auto paper = diffeomap::scenario::swarm_params(s, s.means, 1);
  s.coverage.preset = f::CoveragePreset::paper_min;
  const auto min = diffeomap::scenario::swarm_params(s, s.means, 1);
  s.coverage.preset = f::CoveragePreset::engineered;
  const auto engineered = diffeomap::scenario::swarm_params(s, s.means, 1);
  // The three changes, as the engineered preset has them.
  CHECK(paper.pick == rt::GoalPick::centroid);
  CHECK(paper.goal == rt::GoalMode::airframe);
  CHECK(paper.stage_switch == rt::StageSwitch::position);
  CHECK(min.pick == engineered.pick);
  CHECK(min.goal == engineered.goal);
  CHECK(min.stage_switch == engineered.stage_switch);
  // Everything else is the paper's: parts, declaration rule, eq. 7 and the gain.
  CHECK(min.fusion == paper.fusion);
  CHECK(min.route == paper.route);
  CHECK(min.plan == paper.plan);
  CHECK(min.pattern == paper.pattern);
  CHECK(min.probability_map.confirm_looks == paper.probability_map.confirm_looks);
  CHECK(min.probability_map.found_clear_radius == paper.probability_map.found_clear_radius);
  CHECK(min.probability_map.candidate_tp == paper.probability_map.candidate_tp);
  CHECK(min.control.gain == paper.control.gain);
  CHECK(engineered.probability_map.confirm_looks != paper.probability_map.confirm_looks);
  CHECK(engineered.control.gain != paper.control.gain);
  // A scenario override still wins over the preset.
  s.coverage.preset = f::CoveragePreset::paper_min;
  s.coverage.pick = "centroid";
  CHECK(diffeomap::scenario::swarm_params(s, s.means, 1).pick == rt::GoalPick::centroid);
  CHECK(std::string(f::to_string(f::CoveragePreset::paper_min)) == "paper-min");
}

// ---- geographic scenarios (issue 16): samples/bled.json on the golden version-2 map ----------

TEST_CASE("a geographic scenario runs in its map's frame with a 20 m margin, baselines too", "[searchsim][geo]") {
  const auto s = diffeomap::formats::read_scenario(std::string(DIFFEOMAP_SAMPLES_DIR) + "/bled.json");
  const std::string golden = std::string(DIFFEOMAP_TESTS_DIR) + "/golden/bled-v2.dmap";
  const auto map = load_transform(golden, s.environment_path);
  check_same_frame(s, *map, "bled.json");  // compiled from the same lon/lat environment
  const auto world = make_world(s, map, golden);
  CHECK(world->margin >= diffeomap::formats::kGeoClearanceM);  // baselines: at least δ
  const auto params = diffeomap::scenario::swarm_params(s, s.means, 1);
  CHECK(params.control.clearance == diffeomap::formats::kGeoClearanceM);  // metres here
  CHECK(params.roadmap.margin == Approx(100.0));                            // 0.1 km in metres
  CHECK(params.plan == diffeomap::runtime::GoalPlan::peaks);                 // engineered default
  CHECK(params.pattern == diffeomap::runtime::CoveragePattern::spiral);      // engineered too
  CHECK(params.peaks.reference == diffeomap::runtime::PeakReference::prior);  // with the pattern
  CHECK(params.spiral.chunk_length == Approx(5000.0));                          // 5 km in metres
  auto none = s;
  none.coverage.pattern = "none";
  const auto without = diffeomap::scenario::swarm_params(none, none.means, 1);
  CHECK(without.pattern == diffeomap::runtime::CoveragePattern::none);
  CHECK(without.peaks.reference == diffeomap::runtime::PeakReference::exhausted);  // as before the pattern
  CHECK(params.peaks.separation == Approx(s.sigma));                       // σ, in metres too
  RunOptions opt;
  opt.horizon_s = 60.0;
  for (const auto alg : {AlgorithmKind::coverage, AlgorithmKind::sweep}) {
    const RunResult r = run_once(*world, alg, 1, opt);
    CHECK(r.metrics.incursions == 0);
    CHECK(r.metrics.kinematic_violations == 0);
  }
  // A planar map under a geographic scenario would put every target elsewhere: refused.
  const auto planar = load_transform(std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-v1.dmap", s.environment_path);
  CHECK_THROWS_WITH(check_same_frame(s, *planar, "bled.json"),
                    Catch::Matchers::StartsWith("bled.json: the map's frame (planar) is not the environment's (lon/lat"));
}
