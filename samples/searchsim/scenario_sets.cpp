// Frozen random scenario sets (see scenario_sets.hpp).
#include "scenario_sets.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"
#include "envgen/envgen.hpp"
#include "envgen/shapes.hpp"
#include "mapcache.hpp"
#include "report.hpp"

namespace searchsim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// Salt of the target stream, so that it never repeats the environment's draws.
constexpr std::uint64_t kTargetSalt = 0x7a72676574733134ULL;
/// Separation halvings tried when the means do not fit kTargetSeparationKm apart.
constexpr int kSeparationHalvings = 4;
/// Environments tried per scenario wanted before the generator gives up.
constexpr int kTriesPerScenario = 4;

double enclosure(const FreeSpace& free, const Point2& p) {
  int blocked = 0;
  for (int k = 0; k < kEnclosureRays; ++k) {
    const double a = 2.0 * diffeomap::kPi * k / kEnclosureRays;
    if (!free.segment_free(p, p + kEnclosureRayKm * Vector2(std::cos(a), std::sin(a)))) ++blocked;
  }
  return double(blocked) / kEnclosureRays;
}

double occlusion(const FreeSpace& free, const Point2& p) {
  const Box2& box = free.bbox();
  int views = 0, hidden = 0;
  for (int i = 0; i < kViewGrid; ++i)
    for (int j = 0; j < kViewGrid; ++j) {
      const Point2 v(box.min.x() + (i + 0.5) / kViewGrid * (box.max.x() - box.min.x()),
                     box.min.y() + (j + 0.5) / kViewGrid * (box.max.y() - box.min.y()));
      if (!free.contains(v)) continue;
      ++views;
      if (!free.segment_free(v, p)) ++hidden;
    }
  return views ? double(hidden) / views : 0.0;
}

/// The set's scenario file for one environment (the samples' sensor, speed, grid and horizon).
std::string scenario_text(const std::string& name, const std::vector<Point2>& means) {
  json m = json::array();
  for (const Point2& p : means) m.push_back({envgen::round_mm(p.x()), envgen::round_mm(p.y())});
  const json s = {
      {"name", name},
      {"comment", "searchsim scenarios generate: a frozen scenario of a robustness set (docs/scenarios.md)"},
      {"environment", name + ".geojson"},
      {"units", "km"},
      {"time", {{"dt_s", 1.0}, {"horizon_s", 500}}},
      {"grid", {{"cell_km", 0.1}}},
      {"uavs", {{"count", 5}, {"initial", "random"}, {"speed_km_s", 0.1}, {"max_turn_deg", 60}, {"height_m", 100}}},
      {"sensor", {{"alpha_deg", 45}, {"beta_deg", 30}, {"gamma_deg", 30}, {"p0", 0.9}, {"false_alarm", 0.1},
                  {"lambda", 1.0}, {"p_max", 0.9}}},
      {"comms", {{"range_km", 5.0}}},
      {"targets", {{"truth", "mean"}, {"prior", "paper"}, {"sigma_km", 1.0}, {"means", m}}},
  };
  return s.dump(2) + "\n";
}

}  // namespace

double hiddenness(const FreeSpace& free, const Point2& p) { return enclosure(free, p) + occlusion(free, p); }

std::vector<Point2> hidden_targets(const FreeSpace& free, std::mt19937_64& rng, int count) {
  std::vector<Point2> candidates;
  std::vector<double> weight;
  for (int k = 0; k < kTargetCandidates; ++k) {
    const std::optional<Point2> p = random_free_point(free, rng, kTargetClearanceKm);
    if (!p) break;
    candidates.push_back(*p);
    weight.push_back(std::exp(kHiddenWeight * hiddenness(free, *p)));
  }
  if (candidates.empty()) throw diffeomap::Error("no free point with clearance " + std::to_string(kTargetClearanceKm) + " km");
  double separation = kTargetSeparationKm;
  for (int halving = 0;; ++halving, separation *= 0.5) {
    std::vector<Point2> chosen;
    std::vector<double> w = weight;
    while (static_cast<int>(chosen.size()) < count) {
      double total = 0.0;
      for (double x : w) total += x;
      if (total <= 0.0) break;
      double r = uniform01(rng) * total;
      size_t pick = 0;
      while (pick + 1 < w.size() && (r -= w[pick]) > 0.0) ++pick;
      if (w[pick] <= 0.0) continue;  // rounding landed on an excluded candidate
      chosen.push_back(candidates[pick]);
      for (size_t c = 0; c < candidates.size(); ++c)
        if ((candidates[c] - candidates[pick]).norm() < separation) w[c] = 0.0;
    }
    if (static_cast<int>(chosen.size()) == count || halving == kSeparationHalvings) {
      while (static_cast<int>(chosen.size()) < count) chosen.push_back(candidates[chosen.size() % candidates.size()]);
      return chosen;
    }
  }
}

std::vector<std::string> generate_set(const SetOptions& o) {
  if (o.count < 1) throw diffeomap::Error("scenarios generate: --count must be at least 1");
  if (o.targets < 1) throw diffeomap::Error("scenarios generate: --targets must be at least 1");
  if (o.dir.empty()) throw diffeomap::Error("scenarios generate: no --dir");
  fs::create_directories(o.dir);
  std::vector<std::string> files;
  json skipped = json::array(), listed = json::array();
  for (int index = 0; static_cast<int>(files.size()) < o.count; ++index) {
    if (index >= kTriesPerScenario * o.count + 10)
      throw diffeomap::Error("scenarios generate: the compiler refused too many environments (" +
                             std::to_string(skipped.size()) + ")");
    envgen::Environment env = envgen::random_environment(envgen::Tier::wide, o.seed, index);
    const std::string name = envgen::indexed_name(o.name, static_cast<int>(files.size()));
    env.name = name;
    const std::string env_path = (fs::path(o.dir) / (name + ".geojson")).string();
    write_text_atomically(env_path, envgen::to_geojson(env));
    try {
      ensure_map(env_path, true);
    } catch (const diffeomap::Error& e) {
      skipped.push_back({{"index", index}, {"reason", e.what()}});
      fs::remove(env_path);
      continue;
    }
    std::mt19937_64 rng(envgen::mix(envgen::mix(o.seed ^ kTargetSalt) ^ static_cast<std::uint64_t>(index)));
    const std::vector<Point2> means = hidden_targets(FreeSpace(env.region, env.obstacles), rng, o.targets);
    const std::string scenario_path = (fs::path(o.dir) / (name + ".json")).string();
    write_text_atomically(scenario_path, scenario_text(name, means));
    files.push_back(scenario_path);
    listed.push_back({{"scenario", name + ".json"}, {"envgen_index", index}, {"region", env.region_kind},
                      {"shapes", env.shapes}});
    if (!o.quiet) std::fprintf(stderr, "\rscenarios generate: %zu/%d", files.size(), o.count);
  }
  if (!o.quiet) std::fprintf(stderr, "\n");
  const json set = {{"name", o.name},
                    {"seed", o.seed},
                    {"count", o.count},
                    {"targets", o.targets},
                    {"generator", "envgen wide tier; targets by hiddenness (samples/searchsim/scenario_sets.hpp)"},
                    {"scenarios", listed},
                    {"skipped", skipped}};
  write_text_atomically((fs::path(o.dir) / "set.json").string(), set.dump(2) + "\n");
  return files;
}

}  // namespace searchsim
