// Aggregation, JSON and logs (see report.hpp).
#include "report.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unistd.h>

#include <boost/math/distributions/students_t.hpp>

#include "bounds.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/geometry.hpp"

namespace searchsim {

using nlohmann::json;

RunRecord record_of(const World& world, const RunResult& r, double cpu_s, double horizon_s) {
  RunRecord rec;
  rec.bound_s = time_bound_s(world, r.truth);
  rec.coverage_bound = coverage_bound(world, r.truth, horizon_s);
  rec.seed = r.seed;
  rec.found_time_s = r.metrics.found_time_s;
  rec.observations = r.metrics.observations;
  rec.repeated = r.metrics.repeated;
  rec.revisited = r.metrics.revisited;
  rec.incursions = r.metrics.incursions;
  rec.target_incursions = r.metrics.target_incursions;
  rec.kinematic_violations = r.metrics.kinematic_violations;
  rec.false_targets = r.metrics.false_targets;
  rec.cpu_s = cpu_s;
  rec.held_s = r.held_uav_steps * world.scenario.dt_s;
  return rec;
}

json to_json(const RunRecord& r) {
  json ft = json::array();
  for (double t : r.found_time_s) ft.push_back(std::isnan(t) ? json(nullptr) : json(t));
  return {{"seed", r.seed},
          {"found_time_s", ft},
          {"observations", r.observations},
          {"repeated", r.repeated},
          {"revisited", r.revisited},
          {"incursions", r.incursions},
          {"target_incursions", r.target_incursions},
          {"kinematic_violations", r.kinematic_violations},
          {"false_targets", r.false_targets},
          {"cpu_s", r.cpu_s},
          {"held_s", r.held_s},
          {"bound_s", r.bound_s ? json(*r.bound_s) : json(nullptr)},
          {"coverage_bound", r.coverage_bound ? json(*r.coverage_bound) : json(nullptr)}};
}

RunRecord record_from_json(const json& j, const std::string& where) {
  RunRecord r;
  try {
    r.seed = j.at("seed").get<std::uint64_t>();
    for (const json& t : j.at("found_time_s"))
      r.found_time_s.push_back(t.is_null() ? std::numeric_limits<double>::quiet_NaN() : t.get<double>());
    r.observations = j.at("observations").get<long long>();
    r.repeated = j.at("repeated").get<long long>();
    r.revisited = j.value("revisited", 0LL);
    r.incursions = j.at("incursions").get<int>();
    r.target_incursions = j.value("target_incursions", 0);
    r.kinematic_violations = j.at("kinematic_violations").get<int>();
    r.false_targets = j.at("false_targets").get<int>();
    r.cpu_s = j.value("cpu_s", 0.0);
    r.held_s = j.value("held_s", 0.0);  // results written before it was recorded: none
    // Results written before the bounds existed have none.
    if (j.contains("bound_s") && !j["bound_s"].is_null()) r.bound_s = j["bound_s"].get<double>();
    if (j.contains("coverage_bound") && !j["coverage_bound"].is_null())
      r.coverage_bound = j["coverage_bound"].get<double>();
  } catch (const json::exception& e) {
    throw diffeomap::Error(where + ": bad run record (" + std::string(e.what()) + ")");
  }
  return r;
}

namespace {

/// Two-sided 95 % coverage: the normal quantile z(0.975) of the Wilson interval and the
/// tail probability of the t quantile.
constexpr double kZ95 = 1.959963984540054;
constexpr double kTail95 = 0.025;

}  // namespace

std::optional<Interval> wilson_interval95(int successes, int runs) {
  if (runs <= 0) return std::nullopt;
  const double n = runs, p = successes / n, z2 = kZ95 * kZ95;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = kZ95 / (1 + z2 / n) * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  return Interval{std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

std::optional<Interval> mean_interval95(const std::vector<double>& values) {
  const std::size_t n = values.size();
  if (n < 2) return std::nullopt;
  double mean = 0.0;
  for (double v : values) mean += v;
  mean /= double(n);
  double ss = 0.0;
  for (double v : values) ss += (v - mean) * (v - mean);
  const double sd = std::sqrt(ss / double(n - 1));
  const boost::math::students_t t(double(n - 1));
  const double half = boost::math::quantile(boost::math::complement(t, kTail95)) * sd / std::sqrt(double(n));
  return Interval{mean - half, mean + half};
}

json summarize(const std::vector<RunRecord>& records, int targets, double horizon_s, double sample_s) {
  int successes = 0;
  double sum_time = 0.0;
  std::vector<double> times_all;  // of the successful runs
  long long obs = 0, rep = 0, rev = 0;
  int incursions = 0, violations = 0, false_total = 0, target_incursions = 0;
  double cpu = 0.0, held = 0.0;
  double ratio_sum = 0.0, found_sum = 0.0;
  int ratios = 0;
  json per_run = json::array();
  for (const RunRecord& r : records) {
    double last = 0.0;
    for (double t : r.found_time_s) found_sum += !std::isnan(t) && t <= horizon_s + 1e-9 ? 1.0 : 0.0;
    bool all = static_cast<int>(r.found_time_s.size()) == targets;
    for (double t : r.found_time_s) {
      if (std::isnan(t) || t > horizon_s + 1e-9) all = false;
      else last = std::max(last, t);
    }
    if (all) {
      ++successes;
      sum_time += last;
      times_all.push_back(last);
      if (r.bound_s && *r.bound_s > 0.0) ratio_sum += last / *r.bound_s, ++ratios;
    }
    obs += r.observations;
    rep += r.repeated;
    rev += r.revisited;
    incursions += r.incursions;
    target_incursions += r.target_incursions;
    violations += r.kinematic_violations;
    false_total += r.false_targets;
    cpu += r.cpu_s;
    held += r.held_s;
    per_run.push_back(to_json(r));
  }
  const int n = static_cast<int>(records.size());
  json fvt_t = json::array(), fvt_f = json::array();
  for (double t = 0.0; t <= horizon_s + 1e-9; t += sample_s) {
    double found = 0.0;
    for (const RunRecord& r : records)
      for (double ft : r.found_time_s)
        if (!std::isnan(ft) && ft <= t + 1e-9) found += 1.0;
    fvt_t.push_back(t);
    fvt_f.push_back(n ? found / n : 0.0);
  }
  json out;
  out["runs"] = n;
  out["successes"] = successes;
  out["success_rate"] = n ? double(successes) / n : 0.0;
  out["mean_time_all_s"] = successes ? json(sum_time / successes) : json(nullptr);
  const auto interval_json = [](const std::optional<Interval>& i) { return i ? json{i->low, i->high} : json(nullptr); };
  out["success_ci95"] = interval_json(wilson_interval95(successes, n));
  out["time_all_ci95_s"] = interval_json(mean_interval95(times_all));
  out["repeat_rate"] = obs ? double(rep) / double(obs) : 0.0;
  out["revisit_rate"] = obs ? double(rev) / double(obs) : 0.0;
  out["incursions"] = incursions;
  out["target_incursions"] = target_incursions;
  out["kinematic_violations"] = violations;
  out["false_targets"] = n ? double(false_total) / n : 0.0;
  out["false_targets_total"] = false_total;
  out["ratio_to_bound"] = ratios ? json(ratio_sum / ratios) : json(nullptr);
  out["found_at_horizon"] = n ? found_sum / n : 0.0;
  out["found_vs_time"] = {{"t_s", fvt_t}, {"mean_found", fvt_f}, {"targets", targets}};
  out["cpu_s"] = cpu;
  out["mean_held_s"] = n ? held / n : 0.0;
  out["per_run"] = per_run;
  return out;
}

json bounds_summary(const std::vector<RunRecord>& records) {
  double bound = 0.0, coverage = 0.0;
  int bounds = 0, coverages = 0;
  for (const RunRecord& r : records) {
    if (r.bound_s) bound += *r.bound_s, ++bounds;
    if (r.coverage_bound) coverage += *r.coverage_bound, ++coverages;
  }
  return {{"bound_s", bounds ? json(bound / bounds) : json(nullptr)},
          {"coverage_bound", coverages ? json(coverage / coverages) : json(nullptr)}};
}

json run_metrics_json(const RunResult& run) {
  const RunMetrics& m = run.metrics;
  json ft = json::array();
  for (double t : m.found_time_s) ft.push_back(std::isnan(t) ? json(nullptr) : json(t));
  return {{"success", run.success()},
          {"time_all_s", m.time_all_s ? json(*m.time_all_s) : json(nullptr)},
          {"found", m.found()},
          {"targets", m.found_time_s.size()},
          {"found_time_s", ft},
          {"repeat_rate", m.repeat_rate()},
          {"revisit_rate", m.revisit_rate()},
          {"observations", m.observations},
          {"repeated", m.repeated},
          {"revisited", m.revisited},
          {"incursions", m.incursions},
          {"kinematic_violations", m.kinematic_violations},
          {"false_targets", m.false_targets},
          {"steps", run.steps}};
}

json run_log_json(const World& world, const RunResult& run) {
  DIFFEOMAP_ASSERT(run.trace.has_value(), "the log needs a trace");
  const Trace& tr = *run.trace;
  json targets = json::array(), means = json::array();
  for (const Point2& p : run.truth.targets) targets.push_back({p.x(), p.y()});
  for (const Point2& p : run.truth.means) means.push_back({p.x(), p.y()});
  json steps = json::array();
  for (size_t k = 0; k < tr.t_s.size(); ++k) {
    json uavs = json::array();
    for (const Pose2& p : tr.poses[k]) {
      const auto q = world.map->phi(p.position);
      uavs.push_back({p.position.x(), p.position.y(), p.heading_rad * 180.0 / diffeomap::kPi,
                      q ? json(q->x()) : json(nullptr), q ? json(q->y()) : json(nullptr)});
    }
    steps.push_back({{"t_s", tr.t_s[k]}, {"found", tr.found[k]}, {"uavs", uavs}, {"declared", tr.declared[k]}});
  }
  return {{"scenario", world.scenario.name},
          {"algorithm", to_string(run.algorithm)},
          {"seed", run.seed},
          {"map", world.map_path},
          {"targets", targets},
          {"means", means},
          {"metrics", run_metrics_json(run)},
          {"uav_columns", {"x", "y", "heading_deg", "u", "v"}},
          {"steps", steps}};
}

std::string run_log_csv(const World& world, const RunResult& run) {
  DIFFEOMAP_ASSERT(run.trace.has_value(), "the log needs a trace");
  const Trace& tr = *run.trace;
  std::ostringstream os;
  os.precision(10);
  os << "t_s,uav,x,y,heading_deg,u,v,found\n";
  for (size_t k = 0; k < tr.t_s.size(); ++k)
    for (size_t i = 0; i < tr.poses[k].size(); ++i) {
      const Pose2& p = tr.poses[k][i];
      const auto q = world.map->phi(p.position);
      os << tr.t_s[k] << ',' << i << ',' << p.position.x() << ',' << p.position.y() << ','
         << p.heading_rad * 180.0 / diffeomap::kPi << ',';
      if (q) os << q->x() << ',' << q->y();
      else os << ',';
      os << ',' << tr.found[k] << '\n';
    }
  return os.str();
}

json read_json_file(const std::string& path) {
  const std::string name = std::filesystem::path(path).filename().string();
  std::ifstream in(path);
  if (!in) throw diffeomap::Error(name + ": cannot open (" + path + ")");
  json j;
  try {
    in >> j;
  } catch (const json::exception&) {
    throw diffeomap::Error(name + ": not valid JSON");
  }
  return j;
}

void write_text_atomically(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw diffeomap::Error(path + ": cannot open for writing");
    out << text;
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw diffeomap::Error(path + ": write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw diffeomap::Error(path + ": cannot rename temporary file into place");
  }
}

}  // namespace searchsim
