// searchsim: the paper's Section 5 experiments (Table 2, Figs 7-11) on the Diffeomap runtime.
//   searchsim run SCENARIO [--algorithm coverage|sweep|random] [--seed S] [--json] [--out DIR [--video]]
//   searchsim bench SCENARIO --runs R [--json] [--threads T] [--shard i/n]
//   searchsim merge SHARD.json... [--json]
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
#include "mapcache.hpp"
#include "outputs.hpp"
#include "render.hpp"
#include "report.hpp"
#include "safety.hpp"
#include "sim.hpp"
#include "video.hpp"

namespace fs = std::filesystem;
using diffeomap::printf_string;
using nlohmann::json;
using namespace searchsim;

namespace {

/// Loads scenario, map and world. `map_opt`: "auto" (cached .dmap, compiled when stale),
/// "identity", or a .dmap path.
/// Reads a scenario, applying `--set PATH=VALUE` overrides (VALUE is JSON, or a bare string) to
/// the JSON before validation, so that an override is checked like the file itself.
diffeomap::formats::Scenario read_with_overrides(const std::string& path, const std::vector<std::string>& sets) {
  if (sets.empty()) return diffeomap::formats::read_scenario(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw diffeomap::Error(fs::path(path).filename().string() + ": cannot open (" + path + ")");
  std::ostringstream os;
  os << in.rdbuf();
  json j;
  try {
    j = json::parse(os.str());
  } catch (const json::exception&) {
    return diffeomap::formats::parse_scenario(os.str(), path);  // reports the syntax error
  }
  for (const std::string& set : sets) {
    const auto eq = set.find('=');
    if (eq == std::string::npos || eq == 0) throw diffeomap::Error("--set " + set + ": must be PATH=VALUE");
    const std::string key = set.substr(0, eq), text = set.substr(eq + 1);
    json value;
    try {
      value = json::parse(text);
    } catch (const json::exception&) {
      value = text;
    }
    json* node = &j;
    std::istringstream ks(key);
    std::string part;
    std::vector<std::string> parts;
    while (std::getline(ks, part, '.')) parts.push_back(part);
    for (size_t i = 0; i + 1 < parts.size(); ++i) {
      if (!node->is_object()) throw diffeomap::Error("--set " + set + ": " + parts[i] + " is not an object");
      node = &(*node)[parts[i]];
      if (node->is_null()) *node = json::object();
    }
    if (!node->is_object()) throw diffeomap::Error("--set " + set + ": parent is not an object");
    (*node)[parts.back()] = value;
  }
  return diffeomap::formats::parse_scenario(j.dump(), path);
}

std::unique_ptr<World> load_world(const std::string& scenario_path, const std::string& map_opt, bool quiet,
                                  const std::vector<std::string>& sets = {}) {
  const auto scenario = read_with_overrides(scenario_path, sets);
  {
    // Named here, with the scenario file and its field, before any map is looked for.
    std::error_code ec;
    const std::string file = fs::path(scenario_path).filename().string();
    if (!fs::exists(scenario.environment_path, ec))
      throw diffeomap::Error(file + ": environment: file not found (" + scenario.environment_path + ")");
    if (!fs::is_regular_file(scenario.environment_path, ec))
      throw diffeomap::Error(file + ": environment: not a regular file (" + scenario.environment_path + ")");
  }
  std::string map_path = map_opt;
  std::shared_ptr<const diffeomap::runtime::Transform> transform;
  try {
    if (map_opt == "auto") map_path = ensure_map(scenario.environment_path, quiet);
    if (map_path == "identity") transform = load_transform(map_path, scenario.environment_path);
  } catch (const diffeomap::Error& e) {
    // The environment's own message (file, place, problem), said to belong to this scenario.
    throw diffeomap::Error(fs::path(scenario_path).filename().string() + ": environment: " + e.what());
  }
  if (!transform) transform = load_transform(map_path, scenario.environment_path);
  check_same_frame(scenario, *transform, scenario_path);
  return make_world(scenario, transform, map_path == "identity" ? "" : map_path);
}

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
  if (!a.out.empty()) {
    make_output_folder(a.out);
    write_text_atomically(base + "_log.json", run_log_json(*world, r).dump() + "\n");
    write_text_atomically(base + "_log.csv", run_log_csv(*world, r));
    write_text_atomically(base + "_metrics.json", dump(m));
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
    if (!a.out.empty())
      std::cout << "wrote log, metrics, pictures, GeoJSON and KML" << (a.video ? ", video" : "") << " under "
                << a.out << "\n";
  }
}

// ---- bench ----

struct BenchArgs {
  std::string scenario;
  int runs = 50;
  bool json = false;
  int threads = 0;
  std::string shard;
  std::uint64_t seed = 1;
  std::string map = "auto";
  std::vector<std::string> algorithms{"coverage", "sweep", "random"};
  std::string out;
  double horizon = -1.0;
  bool markdown = false;
  std::vector<std::string> sets;
};

/// Progress bar on stderr, redrawn at most 10 times a second.
class Progress {
 public:
  explicit Progress(int total) : total_(total), start_(std::chrono::steady_clock::now()) {}
  void tick(const std::string& what) {
    std::lock_guard<std::mutex> lock(m_);
    ++done_;
    const auto now = std::chrono::steady_clock::now();
    if (done_ < total_ && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const int width = 30;
    const int fill = total_ ? done_ * width / total_ : width;
    const double s = std::chrono::duration<double>(now - start_).count();
    std::fprintf(stderr, "\r[%s%s] %d/%d runs  %.1f s  %-10s", std::string(fill, '#').c_str(),
                 std::string(width - fill, '.').c_str(), done_, total_, s, what.c_str());
    if (done_ == total_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  std::mutex m_;
  int total_, done_ = 0;
  std::chrono::steady_clock::time_point start_, last_{};
};

json bench_json(const std::string& name, int runs, double horizon, double dt, int targets,
                const std::vector<std::string>& algorithms,
                const std::map<std::string, std::vector<RunRecord>>& records) {
  json algs = json::object();
  const double sample = std::max(dt, std::round(horizon / 100.0));
  for (const auto& a : algorithms) algs[a] = summarize(records.at(a), targets, horizon, sample);
  return {{"scenario", name}, {"runs", runs}, {"algorithms", algs}};
}

void print_markdown(const json& b) {
  std::cout << "| " << b["scenario"].get<std::string>() << " (" << b["runs"].get<int>()
            << " runs) | success | mean time to find all (s) | repeated detection | revisits | incursions | false targets / run | kinematic violations |\n";
  std::cout << "|---|---|---|---|---|---|---|---|\n";
  for (auto it = b["algorithms"].begin(); it != b["algorithms"].end(); ++it) {
    const json& a = it.value();
    const std::string t = a["mean_time_all_s"].is_null()
                              ? "N/A"
                              : printf_string("%.1f", a["mean_time_all_s"].get<double>());
    std::cout << printf_string(
        "| %s | %.0f %% | %s | %.2f %% | %.2f %% | %d | %.2f | %d |\n", it.key().c_str(),
        100 * a["success_rate"].get<double>(), t.c_str(), 100 * a["repeat_rate"].get<double>(),
        100 * a["revisit_rate"].get<double>(), a["incursions"].get<int>(),
        a["false_targets"].get<double>(), a["kinematic_violations"].get<int>());
  }
}

void print_table(const json& b) {
  std::cout << b["scenario"].get<std::string>() << ", " << b["runs"].get<int>() << " runs\n";
  std::cout << "algorithm   success  mean time all (s)  repeat rate  revisits  incursions  false targets/run\n";
  for (auto it = b["algorithms"].begin(); it != b["algorithms"].end(); ++it) {
    const json& a = it.value();
    const std::string t = a["mean_time_all_s"].is_null()
                              ? "N/A"
                              : printf_string("%.1f", a["mean_time_all_s"].get<double>());
    std::cout << printf_string("%-10s  %6.1f%%  %17s  %10.2f%%  %7.2f%%  %10d  %17.2f\n",
                               it.key().c_str(), 100 * a["success_rate"].get<double>(), t.c_str(),
                               100 * a["repeat_rate"].get<double>(),
                               100 * a["revisit_rate"].get<double>(), a["incursions"].get<int>(),
                               a["false_targets"].get<double>());
  }
}

void draw_bench(const json& b, const std::string& out) {
  std::vector<Curve> curves;
  int targets = 0;
  for (auto it = b["algorithms"].begin(); it != b["algorithms"].end(); ++it) {
    const json& f = it.value()["found_vs_time"];
    Curve c;
    c.label = it.key();
    c.t_s = f["t_s"].get<std::vector<double>>();
    c.found = f["mean_found"].get<std::vector<double>>();
    targets = f["targets"].get<int>();
    curves.push_back(c);
  }
  draw_found_vs_time(curves, targets,
                     b["scenario"].get<std::string>() + ": mean targets found vs time, " +
                         std::to_string(b["runs"].get<int>()) + " runs",
                     out);
}

void cmd_bench(const BenchArgs& a) {
  int shard_i = 0, shard_n = 1;
  if (!a.shard.empty()) {
    char slash = 0;
    std::istringstream is(a.shard);
    if (!(is >> shard_i >> slash >> shard_n) || slash != '/' || shard_n < 1 || shard_i < 0 || shard_i >= shard_n)
      throw diffeomap::Error("--shard " + a.shard + ": must be i/n with 0 <= i < n");
  }
  for (const auto& name : a.algorithms)
    if (!parse_algorithm(name)) throw diffeomap::Error("--algorithms: unknown algorithm \"" + name + "\"");
  auto world = load_world(a.scenario, a.map, false, a.sets);
  const double horizon = a.horizon >= 0 ? a.horizon : world->scenario.horizon_s;
  std::vector<int> runs;
  for (int r = 0; r < a.runs; ++r)
    if (r % shard_n == shard_i) runs.push_back(r);
  struct Job {
    std::string alg;
    int run;
  };
  std::vector<Job> jobs;
  for (const auto& alg : a.algorithms)
    for (int r : runs) jobs.push_back({alg, r});
  std::map<std::string, std::vector<RunRecord>> records;
  for (const auto& alg : a.algorithms) records[alg].resize(runs.size());
  int threads = a.threads > 0 ? a.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min<int>(threads, static_cast<int>(std::max<size_t>(1, jobs.size())));
  Progress progress(static_cast<int>(jobs.size()));
  std::atomic<size_t> next{0};
  std::mutex err_m;
  std::string error;
  auto worker = [&]() {
    for (;;) {
      const size_t j = next++;
      if (j >= jobs.size()) return;
      try {
        const auto t0 = std::chrono::steady_clock::now();
        RunOptions opt;
        opt.horizon_s = horizon;
        const auto res = run_once(*world, *parse_algorithm(jobs[j].alg), a.seed + jobs[j].run, opt);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const size_t slot = std::find(runs.begin(), runs.end(), jobs[j].run) - runs.begin();
        records[jobs[j].alg][slot] = record_of(res, s);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(err_m);
        if (error.empty()) error = e.what();
      }
      progress.tick(jobs[j].alg);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (!error.empty()) throw diffeomap::Error(error);
  const int targets = world->scenario.random_means > 0 ? world->scenario.random_means
                                                       : static_cast<int>(world->scenario.means.size());
  json b = bench_json(world->scenario.name, static_cast<int>(runs.size()), horizon, world->scenario.dt_s, targets,
                      a.algorithms, records);
  if (!a.sets.empty()) b["overrides"] = a.sets;
  if (!a.shard.empty()) {
    b["shard"] = a.shard;
    b["total_runs"] = a.runs;
  }
  b["horizon_s"] = horizon;
  b["dt_s"] = world->scenario.dt_s;
  b["targets"] = targets;
  b["elapsed_s"] = progress.seconds();
  b["threads"] = threads;
  if (!a.out.empty()) {
    make_output_folder(a.out);
    const std::string base = (fs::path(a.out) / (world->scenario.name + "_bench")).string();
    write_text_atomically(base + ".json", dump(b));
    draw_bench(b, base + "_found.png");
  }
  std::fprintf(stderr, "searchsim: %zu runs in %.1f s on %d threads\n", jobs.size(), progress.seconds(), threads);
  if (a.json) std::cout << dump(b);
  else if (a.markdown) print_markdown(b);
  else print_table(b);
}

// ---- merge ----

void cmd_merge(const std::vector<std::string>& files, bool as_json, bool markdown, const std::string& out) {
  std::map<std::string, std::vector<RunRecord>> records;
  std::vector<std::string> order;
  std::string name;
  double horizon = 0, dt = 1;
  int targets = 0;
  std::set<std::pair<std::string, std::uint64_t>> seen;
  for (const auto& f : files) {
    std::ifstream in(f);
    if (!in) throw diffeomap::Error(f + ": cannot open");
    json j;
    try {
      in >> j;
    } catch (const json::exception&) {
      throw diffeomap::Error(f + ": not valid JSON");
    }
    const std::string where = fs::path(f).filename().string();
    if (!j.is_object() || !j.contains("algorithms") || !j.contains("scenario") || !j.contains("horizon_s"))
      throw diffeomap::Error(where + ": not a searchsim bench result (missing scenario/algorithms/horizon_s)");
    if (name.empty()) {
      name = j["scenario"].get<std::string>();
      horizon = j["horizon_s"].get<double>();
      dt = j.value("dt_s", 1.0);
      targets = j.value("targets", 0);
    } else if (j["scenario"].get<std::string>() != name || std::abs(j["horizon_s"].get<double>() - horizon) > 1e-9) {
      throw diffeomap::Error(where + ": scenario or horizon differs from the first shard");
    }
    for (auto it = j["algorithms"].begin(); it != j["algorithms"].end(); ++it) {
      if (!records.count(it.key())) order.push_back(it.key());
      if (!it.value().contains("per_run")) throw diffeomap::Error(where + ": algorithms." + it.key() + ": no per_run records");
      size_t k = 0;
      for (const json& r : it.value()["per_run"]) {
        RunRecord rec = record_from_json(r, where + ": algorithms." + it.key() + ".per_run[" + std::to_string(k++) + "]");
        if (!seen.insert({it.key(), rec.seed}).second)
          throw diffeomap::Error(where + ": algorithms." + it.key() + ": seed " + std::to_string(rec.seed) +
                                 " appears in two shards");
        if (targets == 0) targets = static_cast<int>(rec.found_time_s.size());
        records[it.key()].push_back(rec);
      }
    }
  }
  if (order.empty()) throw diffeomap::Error("merge: no results");
  int runs = static_cast<int>(records[order.front()].size());
  for (const auto& a : order)
    if (static_cast<int>(records[a].size()) != runs) throw diffeomap::Error("merge: algorithms have different run counts");
  json b = bench_json(name, runs, horizon, dt, targets, order, records);
  b["horizon_s"] = horizon;
  b["dt_s"] = dt;
  b["targets"] = targets;
  if (!out.empty()) {
    make_output_folder(out);
    const std::string base = (fs::path(out) / (name + "_bench")).string();
    write_text_atomically(base + ".json", dump(b));
    draw_bench(b, base + "_found.png");
  }
  if (as_json) std::cout << dump(b);
  else if (markdown) print_markdown(b);
  else print_table(b);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"searchsim — multi-UAV cooperative search in a nonconvex environment (the paper's Section 5)\n"
               "on the Diffeomap runtime, with the sweep-line and random baselines. See docs/cli.md."};
  app.require_subcommand(1);

  RunArgs ra;
  auto* run = app.add_subcommand("run", "Simulate one run: metrics, per-step log and pictures");
  run->add_option("scenario", ra.scenario, "Scenario JSON (docs/scenarios.md)")->required()->check(CLI::ExistingFile);
  run->add_option("--algorithm,-a", ra.algorithm, "coverage (the paper's Algorithm 1), sweep or random")
      ->check(CLI::IsMember({"coverage", "sweep", "random"}));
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
  run->add_option("--set", ra.sets, "Override a scenario field before validation, e.g. coverage.gain=1 (repeatable)");
  run->callback([&] { cmd_run(ra); });

  BenchArgs ba;
  auto* bench = app.add_subcommand("bench", "Table 2: every algorithm R times (seeds 1..R)");
  bench->add_option("scenario", ba.scenario, "Scenario JSON")->required()->check(CLI::ExistingFile);
  bench->add_option("--runs,-r", ba.runs, "Runs per algorithm")->check(CLI::Range(1, 1000000));
  bench->add_flag("--json", ba.json, "Print the results as JSON");
  bench->add_option("--threads,-t", ba.threads, "Worker threads (default: hardware threads)")->check(CLI::Range(0, 256));
  bench->add_option("--shard", ba.shard, "Only runs r with r mod n = i (i/n); join with `searchsim merge`");
  bench->add_option("--seed", ba.seed, "Seed of run 0 (run r uses seed + r)");
  bench->add_option("--map", ba.map, "auto, identity, or a .dmap path");
  bench->add_option("--algorithms", ba.algorithms, "Subset of coverage, sweep, random")->delimiter(',');
  bench->add_option("--out,-o", ba.out, "Directory for the JSON result and the found-vs-time picture");
  bench->add_option("--horizon", ba.horizon, "Override the scenario's horizon, seconds");
  bench->add_option("--set", ba.sets, "Override a scenario field before validation, e.g. coverage.preset=paper");
  bench->add_flag("--markdown", ba.markdown, "Print the results as a Markdown table (docs/results.md)");
  bench->callback([&] { cmd_bench(ba); });

  std::vector<std::string> merge_files;
  bool merge_json = false;
  std::string merge_out;
  auto* merge = app.add_subcommand("merge", "Join the JSON results of `bench --shard` runs");
  merge->add_option("results", merge_files, "bench --json outputs of the shards")->required()->check(CLI::ExistingFile);
  merge->add_flag("--json", merge_json, "Print the merged results as JSON");
  merge->add_option("--out,-o", merge_out, "Directory for the merged JSON and picture");
  bool merge_md = false;
  merge->add_flag("--markdown", merge_md, "Print the merged results as a Markdown table");
  merge->callback([&] { cmd_merge(merge_files, merge_json, merge_md, merge_out); });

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
