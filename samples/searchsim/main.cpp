// searchsim: the paper's Section 5 experiments (Table 2, Figs 7-11) on the Diffeomap runtime.
//   searchsim run SCENARIO [--algorithm coverage|sweep|random] [--seed S] [--json] [--out DIR [--video]]
//   searchsim bench SCENARIO --runs R [--json] [--threads T] [--shard i/n]
//   searchsim merge SHARD.json|MANIFEST.json... [--json] [--partial]
//   searchsim study SPEC.json --dir DIR;  searchsim job MANIFEST.json INDEX
//   searchsim safety --dir DIR [--environments N] [--seeds S] [--horizon H] [--json]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <map>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <unistd.h>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/scenario.hpp"
#include "diffeomap/text.hpp"
#include "commands.hpp"
#include "load.hpp"
#include "mapcache.hpp"
#include "outputs.hpp"
#include "render.hpp"
#include "report.hpp"
#include "safety.hpp"
#include "scenario_sets.hpp"
#include "sim.hpp"
#include "video.hpp"

namespace fs = std::filesystem;
using diffeomap::printf_string;
using nlohmann::json;
using namespace searchsim;

namespace {

std::string dump(const json& j) { return j.dump(2) + "\n"; }

/// Creates the output folder `dir` (and its parents).
/// @throws diffeomap::Error "DIR: cannot create the output folder (why)"
void make_output_folder(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw diffeomap::Error(dir + ": cannot create the output folder (" + ec.message() + ")");
}

// ---- run ----

struct RunArgs {
  std::string scenario;
  std::string algorithm = "coverage";
  std::uint64_t seed = 1;
  bool json = false;
  std::string out;
  bool video = false;
  std::string map = "auto";
  double horizon = -1.0;
  bool full = false;
  bool explain = false;
  std::vector<std::string> sets;
};

/// The coordinates of the files other tools open (GeoJSON, KML, .plan).
OutputCoordinates output_coordinates(const World& world) {
  // A geographic scenario's frame is its environment's, which load_world checked is the map's
  // (check_same_frame): every writer then produces lon/lat, and `run --out` also writes one .plan
  // mission per UAV.
  if (!world.scenario.geo) return OutputCoordinates::planar();
  return {[frame = *world.scenario.geo](const Point2& p) {
            const auto ll = frame.to_lonlat(p);
            return Point2(ll.lon_deg, ll.lat_deg);
          },
          true};
}

/// Writes the files other tools open: trajectories as GeoJSON and KML, and for geographic maps one
/// QGroundControl plan per UAV. Lists them in `m["exports"]`.
void write_exports(const World& world, const RunResult& r, const std::string& base, json& m) {
  const OutputCoordinates coords = output_coordinates(world);
  json files = json::array();
  write_text_atomically(base + "_trajectories.geojson", trajectories_geojson(world, r, coords).dump() + "\n");
  files.push_back(base + "_trajectories.geojson");
  write_text_atomically(base + "_trajectories.kml", trajectories_kml(world, r, coords));
  files.push_back(base + "_trajectories.kml");
  if (coords.geographic)
    for (size_t i = 0; i < r.trace->poses.front().size(); ++i) {
      const std::string plan = base + "_uav" + std::to_string(i) + ".plan";
      write_text_atomically(plan, uav_plan(world, r, i, coords).dump(2) + "\n");
      files.push_back(plan);
    }
  m["exports"] = files;
}

void cmd_run(const RunArgs& a) {
  const auto alg = parse_algorithm(a.algorithm);
  auto world = load_world(a.scenario, a.map, a.json, a.sets);
  const double horizon = a.horizon >= 0 ? a.horizon : world->scenario.horizon_s;
  RunOptions opt;
  opt.trace = !a.out.empty();
  opt.horizon_s = horizon;
  opt.stop_when_all_found = !a.full;
  opt.explain = a.explain;
  // Pictures at a quarter, half, three quarters and the end of the run. The end is known only
  // after the run, so a traced run is replayed (same seed, same run) with those times.
  double end = horizon;
  if (opt.trace && opt.stop_when_all_found) {
    RunOptions probe = opt;
    probe.trace = false;
    const RunResult first = run_once(*world, *alg, a.seed, probe);
    if (first.metrics.time_all_s) end = *first.metrics.time_all_s;
  }
  for (double f : {0.25, 0.5, 0.75, 1.0}) opt.snapshot_times.push_back(std::round(f * end / world->scenario.dt_s) * world->scenario.dt_s);
  // The animation is drawn while the run flies (a frame every 5 steps and the last step), so that
  // no per-step probability map is kept.
  const std::string base =
      a.out.empty() ? "" : (fs::path(a.out) / (world->scenario.name + "_" + to_string(*alg))).string();
  std::unique_ptr<FrameRenderer> renderer;
  std::unique_ptr<VideoWriter> video;
  std::optional<std::string> ffmpeg;
  if (a.video) {
    make_output_folder(a.out);
    ffmpeg = find_program("ffmpeg");
    renderer = std::make_unique<FrameRenderer>(*world, kVideoSidePx);
    video = std::make_unique<VideoWriter>(base + "_video.gif", ffmpeg.value_or(""), base + "_video.mp4", kVideoSidePx);
    opt.frame_every_steps = kVideoStepsPerFrame;
    opt.on_frame = [&](const FrameState& f) { video->add(renderer->render(f)); };
  }
  RunResult r = run_once(*world, *alg, a.seed, opt);
  json m = run_metrics_json(r);
  m["scenario"] = world->scenario.name;
  m["algorithm"] = to_string(r.algorithm);
  m["seed"] = r.seed;
  m["map"] = world->map_path;
  if (r.explanation) m["explanation"] = explanation_json(*r.explanation);
  if (!a.out.empty()) {
    make_output_folder(a.out);
    write_text_atomically(base + "_log.json", run_log_json(*world, r).dump() + "\n");
    write_text_atomically(base + "_log.csv", run_log_csv(*world, r));
    if (r.explanation) write_text_atomically(base + "_explain.json", dump(explanation_json(*r.explanation)));
    // Trajectories at several times (Fig. 7/9): the snapshot times, the last one being the end.
    json pictures = json::array();
    for (size_t k = 0; k < r.trace->snapshot_t_s.size(); ++k) {
      const double t = r.trace->snapshot_t_s[k];
      const std::string tag = "_t" + std::to_string(static_cast<int>(std::lround(t)));
      draw_trajectories(*world, r, t, base + "_traj" + tag + ".png");
      draw_transformed(*world, r, t, base + "_transformed" + tag + ".png");
      draw_probability(*world, r, k, base + "_prob" + tag + ".png");
      pictures.push_back(base + "_traj" + tag + ".png");
      pictures.push_back(base + "_transformed" + tag + ".png");
      pictures.push_back(base + "_prob" + tag + ".png");
    }
    Curve c;
    c.label = to_string(r.algorithm);
    for (size_t k = 0; k < r.trace->t_s.size(); ++k) {
      c.t_s.push_back(r.trace->t_s[k]);
      c.found.push_back(r.trace->found[k]);
    }
    draw_found_vs_time({c}, static_cast<int>(r.truth.targets.size()),
                       world->scenario.name + ": targets found vs time, seed " + std::to_string(r.seed),
                       base + "_found.png");
    pictures.push_back(base + "_found.png");
    m["pictures"] = pictures;
    write_exports(*world, r, base, m);
    if (video) {
      const VideoWriter::Written w = video->finish();
      m["video"] = {{"gif", base + "_video.gif"},
                    {"mp4", w.mp4 ? json(base + "_video.mp4") : json(nullptr)},
                    {"frames", w.frames}};
      if (!ffmpeg) std::cerr << "searchsim: note: ffmpeg is not on the PATH: wrote the GIF only\n";
      else if (!w.note.empty()) std::cerr << "searchsim: note: " << w.note << "\n";
    }
    // Last, so that it lists every file written above, as the printed JSON does.
    write_text_atomically(base + "_metrics.json", dump(m));
  }
  if (a.json) {
    std::cout << dump(m);
  } else {
    std::cout << world->scenario.name << " " << to_string(r.algorithm) << " seed " << r.seed << ": found "
              << r.metrics.found() << "/" << r.truth.targets.size();
    if (r.metrics.time_all_s) std::cout << ", all in " << *r.metrics.time_all_s << " s";
    else std::cout << ", not all within " << horizon << " s";
    std::cout << ", repeat rate " << printf_string("%.2f", 100 * r.metrics.repeat_rate())
              << " %, incursions " << r.metrics.incursions << ", false targets "
              << r.metrics.false_targets << ", kinematic violations "
              << r.metrics.kinematic_violations << "\n";
    if (r.explanation) std::cout << explanation_table(*r.explanation);
    if (!a.out.empty())
      std::cout << "wrote log, metrics, pictures, GeoJSON and KML" << (a.video ? ", video" : "") << " under "
                << a.out << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"searchsim — multi-UAV cooperative search in a nonconvex environment (the paper's Section 5)\n"
               "on the Diffeomap runtime, with the sweep-line and random baselines. See docs/cli.md."};
  app.require_subcommand(1);

  RunArgs ra;
  auto* run = app.add_subcommand("run", "Simulate one run: metrics, per-step log and pictures");
  run->add_option("scenario", ra.scenario, "Scenario JSON (docs/scenarios.md)")->required()->check(CLI::ExistingFile);
  run->add_option("--algorithm,-a", ra.algorithm,
                  "coverage (the paper's Algorithm 1), sweep, random, or oracle (knows the targets)")
      ->check(CLI::IsMember({"coverage", "sweep", "random", "oracle"}));
  run->add_option("--seed,-s", ra.seed, "Seed of the run (bench run r uses seed 1 + r)");
  run->add_flag("--json", ra.json, "Print the metrics as JSON");
  auto* run_out = run->add_option("--out,-o", ra.out,
                                  "Directory for the log (JSON, CSV), metrics, PNG pictures, GeoJSON and KML "
                                  "trajectories (and QGroundControl plans for geographic maps)");
  run->add_flag("--video", ra.video,
                "Also write an animation (a frame every 5 steps): GIF, and MP4 when ffmpeg is on the PATH")
      ->needs(run_out);
  run->add_option("--map", ra.map, "auto (cached .dmap beside the environment), identity, or a .dmap path");
  run->add_option("--horizon", ra.horizon, "Override the scenario's horizon, seconds");
  run->add_flag("--full", ra.full, "Keep flying after every target is found, up to the horizon");
  run->add_flag("--explain", ra.explain,
                "Per UAV: goal switches, steps held by the safety step, detours, time near an undeclared "
                "target (a table; in the --out folder as _explain.json; in --json as \"explanation\")");
  run->add_option("--set", ra.sets, "Override a scenario field before validation, e.g. coverage.gain=1 (repeatable)");
  run->callback([&] { cmd_run(ra); });

  add_bench_commands(app);

  SafetyOptions sa;
  bool safety_json = false;
  auto* safety = app.add_subcommand(
      "safety", "Safety at scale: every algorithm over random environments, incursions counted by the referee");
  safety->add_option("--dir,-d", sa.dir, "Directory for the environments, scenarios and compiled maps")->required();
  safety->add_option("--environments,-e", sa.environments, "Random environments (default 30)")
      ->check(CLI::Range(1, 100000));
  safety->add_option("--seeds", sa.seeds, "Runs per algorithm and environment, seeds 1..S (default 5)")
      ->check(CLI::Range(1, 100000));
  safety->add_option("--suite-seed", sa.seed, "Seed of the environment generator (default 1)");
  safety->add_option("--horizon", sa.horizon_s, "Seconds every run flies (default 500)")->check(CLI::Range(1.0, 1.0e6));
  safety->add_option("--uavs", sa.uavs, "UAVs per run (default 5)")->check(CLI::Range(1, 1000));
  safety->add_option("--algorithms", sa.algorithms, "Subset of coverage, sweep, random")->delimiter(',');
  safety->add_option("--threads,-t", sa.threads, "Worker threads (default: hardware threads)")->check(CLI::Range(0, 256));
  safety->add_flag("--json", safety_json, "Print the totals as JSON");
  safety->callback([&] { safety_command(sa, safety_json); });

  SetOptions so;
  auto* scenarios = app.add_subcommand("scenarios", "Scenario sets for measuring robustness (docs/scenarios.md)");
  scenarios->require_subcommand(1);
  auto* generate = scenarios->add_subcommand(
      "generate", "Write a frozen set of random scenarios: envgen environments, targets in bays, corners and "
                  "behind obstacles, random starts");
  generate->add_option("--dir,-d", so.dir, "Directory for the environments, scenarios and cached maps")->required();
  generate->add_option("--name", so.name, "Set name: scenarios are NAME-NNN (default measuring)");
  generate->add_option("--seed", so.seed, "Seed of the environments and targets (default 1)");
  generate->add_option("--count,-n", so.count, "Scenarios (default 30)")->check(CLI::Range(1, 100000));
  generate->add_option("--targets", so.targets, "Targets per scenario (default 6)")->check(CLI::Range(1, 1000));
  generate->add_flag("--quiet,-q", so.quiet, "No progress on stderr");
  generate->callback([&] {
    for (const std::string& f : generate_set(so)) std::cout << f << "\n";
  });

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const diffeomap::Error& e) {
    std::cerr << "searchsim: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "searchsim: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
