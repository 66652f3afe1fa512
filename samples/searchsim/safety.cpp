// Safety at scale: random environments, every algorithm, the referee's tallies (see safety.hpp).
#include "safety.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>
#include <tuple>
#include <unistd.h>
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/scenario.hpp"
#include "diffeomap/text.hpp"
#include "envgen/shapes.hpp"
#include "geometry.hpp"
#include "mapcache.hpp"
#include "report.hpp"
#include "sim.hpp"

namespace searchsim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kSlots = 3;  // obstacle slots per side

using envgen::box_inside;
using envgen::convex_unit;
using envgen::kSide;
using envgen::mix;
using envgen::notched_square;
using envgen::orthogonal_unit;
using envgen::rounded_ccw;
using envgen::simple;
using envgen::star_region;
using envgen::star_unit;
using envgen::uniform;
using envgen::uniform_int;

void write_if_changed(const std::string& path, const std::string& text) {
  {
    std::ifstream in(path, std::ios::binary);
    if (in) {
      std::ostringstream os;
      os << in.rdbuf();
      if (os.str() == text) return;  // unchanged: keeps the compiled map's cache valid
    }
  }
  write_text_atomically(path, text);
}

std::string scenario_json(const SafetyEnvironment& env, const SafetyOptions& o) {
  json s = {
      {"name", env.name},
      {"comment", "searchsim safety: random environment, every run flies the whole horizon"},
      {"environment", env.name + ".geojson"},
      {"units", "km"},
      {"time", {{"dt_s", 1.0}, {"horizon_s", o.horizon_s}}},
      {"grid", {{"cell_km", 0.1}}},
      {"uavs", {{"count", o.uavs}, {"initial", "random"}, {"speed_km_s", 0.1}, {"max_turn_deg", 60}, {"height_m", 100}}},
      {"sensor", {{"alpha_deg", 45}, {"beta_deg", 30}, {"gamma_deg", 30}, {"p0", 0.9}, {"false_alarm", 0.1},
                  {"lambda", 1.0}, {"p_max", 0.9}}},
      {"comms", {{"range_km", 5.0}}},
      {"targets", {{"truth", "mean"}, {"prior", "paper"}, {"sigma_km", 1.0}, {"means", "random"}, {"count", 6}}},
  };
  return s.dump(2) + "\n";
}

}  // namespace

SafetyEnvironment safety_environment(std::uint64_t seed, int index) {
  std::mt19937_64 rng(mix(mix(seed) ^ static_cast<std::uint64_t>(index)));
  SafetyEnvironment env;
  env.name = envgen::indexed_name("safety", index);
  switch (index % 3) {
    case 0: env.region = Ring{{0, 0}, {kSide, 0}, {kSide, kSide}, {0, kSide}}; break;
    case 1: env.region = rounded_ccw(star_region(rng)); break;
    default: env.region = rounded_ccw(notched_square(rng)); break;
  }
  const double slot = kSide / kSlots;
  for (int attempt = 0; env.obstacles.empty() && attempt < 50; ++attempt)
    for (int sj = 0; sj < kSlots; ++sj)
      for (int si = 0; si < kSlots; ++si) {
        if (uniform01(rng) < 0.35) continue;
        // Half-gaps of 0.15-0.5 km: passages between neighbours from 0.3 km (three steps) up.
        const double g = uniform(rng, 0.15, 0.5);
        const double w = (slot - 2 * g) * uniform(rng, 0.65, 1.0), h = (slot - 2 * g) * uniform(rng, 0.65, 1.0);
        const Point2 lo(si * slot + g + uniform(rng, 0.0, slot - 2 * g - w),
                        sj * slot + g + uniform(rng, 0.0, slot - 2 * g - h));
        const Point2 hi = lo + Vector2(w, h);
        const double kind = uniform01(rng);
        Ring unit = kind < 0.4 ? star_unit(rng, uniform_int(rng, 5, 14), 0.3)
                  : kind < 0.8 ? orthogonal_unit(rng)
                               : convex_unit(rng, uniform_int(rng, 3, 8));
        if (!box_inside(env.region, lo, hi, g)) continue;
        for (Point2& p : unit) p = Point2(lo.x() + p.x() * w, lo.y() + p.y() * h);
        Ring ob = rounded_ccw(unit);
        if (simple(ob)) env.obstacles.push_back(std::move(ob));
      }
  return env;
}

std::string safety_geojson(const SafetyEnvironment& env) {
  return envgen::geojson(env.name, env.region, env.obstacles);
}

SafetyReport run_safety(const SafetyOptions& o, const std::function<void(int, int)>& progress) {
  if (o.environments < 1) throw diffeomap::Error("safety: --environments must be at least 1");
  if (o.seeds < 1) throw diffeomap::Error("safety: --seeds must be at least 1");
  if (o.dir.empty()) throw diffeomap::Error("safety: no output directory");
  std::vector<AlgorithmKind> algs;
  for (const auto& name : o.algorithms) {
    const auto a = parse_algorithm(name);
    if (!a) throw diffeomap::Error("safety: unknown algorithm \"" + name + "\"");
    algs.push_back(*a);
  }
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(o.dir);
  SafetyReport rep;
  for (const auto& name : o.algorithms) rep.per_algorithm.push_back({name});
  const int total = o.environments * static_cast<int>(algs.size()) * o.seeds;
  int done = 0;
  const int threads = std::max(1, o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency()));
  // Environments are drawn in index order until `environments` of them compiled: an environment
  // the compiler refuses is reported and replaced by the next index.
  for (int index = 0; rep.environments < o.environments; ++index) {
    if (index >= 4 * o.environments + 10)
      throw diffeomap::Error("safety: the compiler refused too many environments (" +
                             std::to_string(rep.rejected.size()) + ")");
    const SafetyEnvironment env = safety_environment(o.seed, index);
    const std::string env_path = (fs::path(o.dir) / (env.name + ".geojson")).string();
    const std::string scenario_path = (fs::path(o.dir) / (env.name + ".json")).string();
    write_if_changed(env_path, safety_geojson(env));
    write_if_changed(scenario_path, scenario_json(env, o));
    // A refusal is remembered beside the environment (NAME.rejected, the compiler's message) as
    // long as it is not older than the environment, so that a rerun does not compile it again.
    const std::string rejected_path = (fs::path(o.dir) / (env.name + ".rejected")).string();
    std::error_code ec;
    if (fs::exists(rejected_path, ec) && fs::last_write_time(rejected_path, ec) >= fs::last_write_time(env_path, ec)) {
      std::ifstream in(rejected_path);
      std::string why;
      std::getline(in, why);
      rep.rejected.push_back(why);
      continue;
    }
    std::string map_path;
    try {
      map_path = ensure_map(env_path, true);
    } catch (const diffeomap::Error& e) {
      rep.rejected.push_back(e.what());
      write_text_atomically(rejected_path, std::string(e.what()) + "\n");
      continue;
    }
    fs::remove(rejected_path, ec);
    const auto scenario = diffeomap::formats::read_scenario(scenario_path);
    const auto world = make_world(scenario, load_transform(map_path, env_path), map_path);
    ++rep.environments;
    struct Job {
      size_t alg;
      int seed;
    };
    std::vector<Job> jobs;
    for (size_t a = 0; a < algs.size(); ++a)
      for (int s = 1; s <= o.seeds; ++s) jobs.push_back({a, s});
    std::atomic<size_t> next{0};
    std::mutex m;
    std::string error;
    auto worker = [&]() {
      for (size_t j; (j = next++) < jobs.size();) {
        try {
          RunOptions opt;
          opt.horizon_s = o.horizon_s;
          opt.stop_when_all_found = false;
          const RunResult r = run_once(*world, algs[jobs[j].alg], static_cast<std::uint64_t>(jobs[j].seed), opt);
          const long long steps = static_cast<long long>(r.steps) * static_cast<long long>(r.truth.start.size());
          std::lock_guard<std::mutex> lock(m);
          auto& pa = rep.per_algorithm[jobs[j].alg];
          pa.uav_steps += steps;
          pa.incursions += r.metrics.incursions;
          pa.kinematic_violations += r.metrics.kinematic_violations;
          rep.uav_steps += steps;
          rep.incursions += r.metrics.incursions;
          rep.kinematic_violations += r.metrics.kinematic_violations;
          ++rep.runs;
          if (r.metrics.incursions || r.metrics.kinematic_violations)
            rep.faults.push_back({scenario_path, o.algorithms[jobs[j].alg], r.seed, r.metrics.incursions,
                                  r.metrics.kinematic_violations});
          ++done;
          if (progress) progress(done, total);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(m);
          if (error.empty()) error = scenario_path + ": " + e.what();
        }
      }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < std::min<int>(threads, static_cast<int>(jobs.size())); ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
    if (!error.empty()) throw diffeomap::Error(error);
  }
  std::sort(rep.faults.begin(), rep.faults.end(), [](const SafetyFault& a, const SafetyFault& b) {
    return std::tie(a.scenario, a.algorithm, a.seed) < std::tie(b.scenario, b.algorithm, b.seed);
  });
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

void safety_command(const SafetyOptions& o, bool as_json) {
  const bool tty = ::isatty(2);
  const SafetyReport r = run_safety(o, [&](int done, int total) {
    if (tty) std::fprintf(stderr, "\rsafety: %d/%d runs", done, total), std::fflush(stderr);
  });
  if (tty) std::fprintf(stderr, "\n");
  auto reproducer = [](const SafetyFault& f) {
    return "searchsim run " + f.scenario + " -a " + f.algorithm + " --seed " + std::to_string(f.seed) + " --full";
  };
  if (as_json) {
    json algs = json::object();
    for (const auto& a : r.per_algorithm)
      algs[a.algorithm] = {{"uav_steps", a.uav_steps}, {"incursions", a.incursions},
                           {"kinematic_violations", a.kinematic_violations}};
    json faults = json::array();
    for (const auto& f : r.faults)
      faults.push_back({{"scenario", f.scenario}, {"algorithm", f.algorithm}, {"seed", f.seed},
                        {"incursions", f.incursions}, {"kinematic_violations", f.kinematic_violations},
                        {"reproduce", reproducer(f)}});
    const json j = {{"environments", r.environments}, {"runs", r.runs}, {"uav_steps", r.uav_steps},
                    {"incursions", r.incursions}, {"kinematic_violations", r.kinematic_violations},
                    {"seconds", r.seconds}, {"suite_seed", o.seed}, {"seeds", o.seeds},
                    {"horizon_s", o.horizon_s}, {"uavs", o.uavs}, {"rejected", r.rejected},
                    {"algorithms", algs}, {"faults", faults}};
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "safety: " << r.environments << " random environments (suite seed " << o.seed << ", in "
              << o.dir << "), " << r.runs << " runs of " << o.horizon_s << " s with " << o.uavs << " UAVs, "
              << r.seconds << " s\n";
    std::cout << "algorithm    UAV-steps  incursions  kinematic violations\n";
    const auto row = [](const std::string& name, long long steps, long long incursions,
                        long long violations) {
      return diffeomap::printf_string("%-10s %11lld  %10lld  %20lld\n", name.c_str(), steps,
                                      incursions, violations);
    };
    for (const auto& a : r.per_algorithm)
      std::cout << row(a.algorithm, a.uav_steps, a.incursions, a.kinematic_violations);
    std::cout << row("total", r.uav_steps, r.incursions, r.kinematic_violations);
    for (const auto& why : r.rejected) std::cout << "not compiled (skipped): " << why << "\n";
    for (const auto& f : r.faults)
      std::cout << "fault: " << f.incursions << " incursions, " << f.kinematic_violations
                << " kinematic violations: " << reproducer(f) << "\n";
  }
  if (r.incursions || r.kinematic_violations)
    throw diffeomap::Error("safety: " + std::to_string(r.incursions) + " incursions and " +
                           std::to_string(r.kinematic_violations) + " kinematic violations in " +
                           std::to_string(r.faults.size()) + " of " + std::to_string(r.runs) + " runs");
}

}  // namespace searchsim
