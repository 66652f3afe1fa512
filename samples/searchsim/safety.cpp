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
#include "geometry.hpp"
#include "mapcache.hpp"
#include "report.hpp"
#include "sim.hpp"

namespace searchsim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kSide = 10.0;  // region bounding box, km
constexpr int kSlots = 3;       // obstacle slots per side

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }
int uniform_int(std::mt19937_64& rng, int lo, int hi) {  // [lo, hi]
  return lo + static_cast<int>(uniform01(rng) * (hi - lo + 1));
}

double round_mm(double v) { return std::round(v * 1000.0) / 1000.0; }  // 1 m grid, km

Ring rounded_ccw(Ring r) {
  for (Point2& p : r) p = Point2(round_mm(p.x()), round_mm(p.y()));
  if (ring_area(r) < 0) std::reverse(r.begin(), r.end());
  return r;
}

/// True when the ring is simple: non-adjacent edges keep apart, adjacent ones do not fold back.
bool simple(const Ring& r) {
  const size_t n = r.size();
  if (n < 3 || std::abs(ring_area(r)) < 1e-6) return false;
  for (size_t i = 0; i < n; ++i) {
    const Point2 &a = r[i], &b = r[(i + 1) % n];
    if ((b - a).norm() < 1e-3) return false;
    for (size_t j = i + 1; j < n; ++j) {
      const Point2 &c = r[j], &d = r[(j + 1) % n];
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      if (adjacent) {
        // Folding back: the shared vertex's neighbours on the same line, on the same side.
        const Point2& shared = j == i + 1 ? b : a;
        const Point2& p = j == i + 1 ? a : b;
        const Point2& q = j == i + 1 ? d : c;
        const Vector2 u = p - shared, v = q - shared;
        if (std::abs(u.x() * v.y() - u.y() * v.x()) < 1e-9 * u.norm() * v.norm() && u.dot(v) > 0) return false;
        continue;
      }
      if (segment_segment_distance(a, b, c, d) < 1e-3) return false;
    }
  }
  return true;
}

/// Star-shaped polygon with `n` vertices at jittered angles around the centre of the unit square,
/// radii in [rmin, 1]·0.5 (concave unless rmin = 1).
Ring star_unit(std::mt19937_64& rng, int n, double rmin) {
  Ring r;
  const double step = 2.0 * M_PI / n, phase = uniform(rng, 0.0, step);
  for (int k = 0; k < n; ++k) {
    const double a = phase + step * (k + uniform(rng, -0.35, 0.35));
    const double rho = 0.5 * uniform(rng, rmin, 1.0);
    r.emplace_back(0.5 + rho * std::cos(a), 0.5 + rho * std::sin(a));
  }
  return r;
}

/// Convex polygon: n points on the ellipse inscribed in the unit square, at jittered angles.
Ring convex_unit(std::mt19937_64& rng, int n) {
  Ring r;
  const double step = 2.0 * M_PI / n, phase = uniform(rng, 0.0, step);
  for (int k = 0; k < n; ++k) {
    const double a = phase + step * (k + uniform(rng, -0.3, 0.3));
    r.emplace_back(0.5 + 0.5 * std::cos(a), 0.5 + 0.5 * std::sin(a));
  }
  return r;
}

/// Orthogonal histogram over the unit square: columns of distinct heights on a common base, then
/// turned by a random multiple of 90° (L, U, ⊥/T, E and comb shapes).
Ring orthogonal_unit(std::mt19937_64& rng) {
  const int shape = uniform_int(rng, 0, 3);
  std::vector<double> heights;
  switch (shape) {
    case 0: heights = {1.0, uniform(rng, 0.25, 0.45)}; break;                               // L
    case 1: heights = {1.0, uniform(rng, 0.25, 0.45), uniform(rng, 0.7, 0.95)}; break;       // U
    case 2: heights = {uniform(rng, 0.25, 0.4), 1.0, uniform(rng, 0.45, 0.6)}; break;        // ⊥ / T
    default: {                                                                               // comb
      const int teeth = uniform_int(rng, 3, 5);
      for (int k = 0; k < 2 * teeth - 1; ++k)
        heights.push_back(k % 2 == 0 ? uniform(rng, 0.75, 1.0) : uniform(rng, 0.2, 0.35));
    }
  }
  const int cols = static_cast<int>(heights.size());
  std::vector<double> xs{0.0};
  for (int k = 1; k < cols; ++k) xs.push_back((k + uniform(rng, -0.2, 0.2)) / cols);
  xs.push_back(1.0);
  Ring r{{0.0, 0.0}, {1.0, 0.0}};
  for (int k = cols - 1; k >= 0; --k) {
    r.emplace_back(xs[k + 1], heights[k]);
    r.emplace_back(xs[k], heights[k]);
  }
  // Drop the repeated corner where a column edge meets the base line (x = 1 and x = 0 edges).
  Ring out;
  for (const Point2& p : r)
    if (out.empty() || (p - out.back()).norm() > 1e-12) out.push_back(p);
  if ((out.front() - out.back()).norm() < 1e-12) out.pop_back();
  const int quarter = uniform_int(rng, 0, 3);
  for (Point2& p : out) {
    for (int q = 0; q < quarter; ++q) p = Point2(1.0 - p.y(), p.x());
  }
  return out;
}

/// A square with rectangular notches cut into some of its sides (a concave region with bays).
Ring notched_square(std::mt19937_64& rng) {
  // Sides in CCW order: bottom (left→right), right (bottom→top), top, left. A notch on a side is
  // centred in [3.2, 6.8], 1-2 km wide and 1-2 km deep, so notches of different sides never meet.
  const Point2 corners[4] = {{0, 0}, {kSide, 0}, {kSide, kSide}, {0, kSide}};
  const Vector2 along[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  const Vector2 inward[4] = {{0, 1}, {-1, 0}, {0, -1}, {1, 0}};
  Ring r;
  int notches = 0;
  for (int s = 0; s < 4; ++s) {
    r.push_back(corners[s]);
    const bool cut = uniform01(rng) < 0.6 || (s == 3 && notches == 0);
    if (!cut) continue;
    ++notches;
    const double c = uniform(rng, 3.2, 6.8), w = uniform(rng, 1.0, 2.0), d = uniform(rng, 1.0, 2.0);
    const Point2 a = corners[s] + (c - 0.5 * w) * along[s], b = corners[s] + (c + 0.5 * w) * along[s];
    r.push_back(a);
    r.push_back(a + d * inward[s]);
    r.push_back(b + d * inward[s]);
    r.push_back(b);
  }
  return r;
}

/// Random star-shaped region around the centre of the 10 km box (bays between its spikes).
Ring star_region(std::mt19937_64& rng) {
  const int n = uniform_int(rng, 10, 18);
  Ring r;
  const double step = 2.0 * M_PI / n, phase = uniform(rng, 0.0, step);
  for (int k = 0; k < n; ++k) {
    const double a = phase + step * (k + uniform(rng, -0.25, 0.25));
    const double rho = 0.5 * kSide * uniform(rng, 0.8, 1.0);
    r.emplace_back(0.5 * kSide + rho * std::cos(a), 0.5 * kSide + rho * std::sin(a));
  }
  return r;
}

/// True when the box [lo, hi] lies inside the region with at least `gap` to its boundary.
bool box_inside(const Ring& region, const Point2& lo, const Point2& hi, double gap) {
  const Ring box{lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
  for (const Point2& p : box)
    if (!point_in_ring(p, region)) return false;
  for (size_t i = 0; i < region.size(); ++i)
    for (size_t k = 0; k < 4; ++k)
      if (segment_segment_distance(region[i], region[(i + 1) % region.size()], box[k], box[(k + 1) % 4]) < gap)
        return false;
  return true;
}

std::string three_digits(int v) {
  const std::string s = std::to_string(v);
  return s.size() < 3 ? std::string(3 - s.size(), '0') + s : s;
}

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
  env.name = "safety-" + three_digits(index);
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
  auto coords = [](const Ring& r) {
    json ring = json::array();
    for (const Point2& p : r) ring.push_back({p.x(), p.y()});
    ring.push_back({r.front().x(), r.front().y()});
    return json::array({ring});
  };
  json features = json::array();
  features.push_back({{"type", "Feature"},
                      {"properties", {{"role", "region"}}},
                      {"geometry", {{"type", "Polygon"}, {"coordinates", coords(env.region)}}}});
  for (const Ring& o : env.obstacles)
    features.push_back({{"type", "Feature"},
                        {"properties", {{"role", "obstacle"}}},
                        {"geometry", {{"type", "Polygon"}, {"coordinates", coords(o)}}}});
  json fc = {{"type", "FeatureCollection"}, {"name", env.name}, {"units", "km"}, {"features", features}};
  return fc.dump() + "\n";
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
    for (const auto& a : r.per_algorithm) {
      char line[160];
      std::snprintf(line, sizeof line, "%-10s %11lld  %10lld  %20lld\n", a.algorithm.c_str(), a.uav_steps,
                    a.incursions, a.kinematic_violations);
      std::cout << line;
    }
    char line[160];
    std::snprintf(line, sizeof line, "%-10s %11lld  %10lld  %20lld\n", "total", r.uav_steps, r.incursions,
                  r.kinematic_violations);
    std::cout << line;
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
