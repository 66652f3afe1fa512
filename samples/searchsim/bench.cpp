// bench and merge (see bench.hpp).
#include "bench.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include "diffeomap/error.hpp"
#include "diffeomap/text.hpp"
#include "load.hpp"
#include "render.hpp"
#include "report.hpp"
#include "study.hpp"

namespace searchsim {

namespace fs = std::filesystem;
using diffeomap::printf_string;
using nlohmann::json;

namespace {

/// Progress bar on stderr, redrawn at most 10 times a second.
class Progress {
 public:
  Progress(int total, bool quiet) : total_(total), quiet_(quiet), start_(std::chrono::steady_clock::now()) {}
  void tick(const std::string& what) {
    std::lock_guard<std::mutex> lock(m_);
    ++done_;
    const auto now = std::chrono::steady_clock::now();
    if (quiet_ || (done_ < total_ && now - last_ < std::chrono::milliseconds(100))) return;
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
  bool quiet_;
  std::chrono::steady_clock::time_point start_, last_{};
};

std::string pretty(const json& j) { return j.dump(2) + "\n"; }

json bench_json(const std::string& name, int runs, double horizon, double dt, int targets,
                const std::vector<std::string>& algorithms,
                const std::map<std::string, std::vector<RunRecord>>& records) {
  json algs = json::object();
  const double sample = std::max(dt, std::round(horizon / 100.0));
  for (const auto& a : algorithms) algs[a] = summarize(records.at(a), targets, horizon, sample);
  json b = {{"scenario", name}, {"runs", runs}, {"algorithms", algs}};
  // Every algorithm flies the same truths (run r: seed + r), so the first one's bounds are all's.
  if (!algorithms.empty()) b.update(bounds_summary(records.at(algorithms.front())));
  return b;
}

std::string time_text(const json& mean) {
  return mean.is_null() ? "N/A" : printf_string("%.1f", mean.get<double>());
}

/// "x.xx" of a number that may be null (or absent), "N/A" for null.
std::string number_text(const json& b, const char* key, const char* format) {
  return !b.contains(key) || b[key].is_null() ? "N/A" : printf_string(format, b[key].get<double>());
}

/// The line under a table with the bounds (bounds.hpp): the lower bound, and the coverage bound
/// for sampled targets.
std::string bounds_line(const json& b) {
  std::string s = "lower bound on the time to find all (mean over runs): " + number_text(b, "bound_s", "%.1f") + " s";
  if (b.contains("coverage_bound") && !b["coverage_bound"].is_null())
    s += "; coverage bound (expected targets in the best sweepable area): " + number_text(b, "coverage_bound", "%.2f");
  return s + "\n";
}

void print_markdown(const json& b) {
  std::cout << "| " << b["scenario"].get<std::string>() << " (" << b["runs"].get<int>()
            << " runs) | success | mean time to find all (s) | ratio to bound | found at horizon | repeated detection | revisits | incursions | false targets / run | kinematic violations |\n";
  std::cout << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (auto it = b["algorithms"].begin(); it != b["algorithms"].end(); ++it) {
    const json& a = it.value();
    std::cout << printf_string(
        "| %s | %.0f %% | %s | %s | %s | %.2f %% | %.2f %% | %d | %.2f | %d |\n", it.key().c_str(),
        100 * a["success_rate"].get<double>(), time_text(a["mean_time_all_s"]).c_str(),
        number_text(a, "ratio_to_bound", "%.2f").c_str(), number_text(a, "found_at_horizon", "%.2f").c_str(),
        100 * a["repeat_rate"].get<double>(), 100 * a["revisit_rate"].get<double>(), a["incursions"].get<int>(),
        a["false_targets"].get<double>(), a["kinematic_violations"].get<int>());
  }
  std::cout << "\n" << bounds_line(b);
}

void print_table(const json& b) {
  std::cout << b["scenario"].get<std::string>() << ", " << b["runs"].get<int>() << " runs\n";
  std::cout << "algorithm   success  mean time all (s)  ratio to bound  found at horizon  repeat rate  revisits  incursions  false targets/run  held/run (UAV s)\n";
  for (auto it = b["algorithms"].begin(); it != b["algorithms"].end(); ++it) {
    const json& a = it.value();
    std::cout << printf_string("%-10s  %6.1f%%  %17s  %14s  %16s  %10.2f%%  %7.2f%%  %10d  %17.2f  %16.1f\n",
                               it.key().c_str(), 100 * a["success_rate"].get<double>(),
                               time_text(a["mean_time_all_s"]).c_str(), number_text(a, "ratio_to_bound", "%.2f").c_str(),
                               number_text(a, "found_at_horizon", "%.2f").c_str(), 100 * a["repeat_rate"].get<double>(),
                               100 * a["revisit_rate"].get<double>(), a["incursions"].get<int>(),
                               a["false_targets"].get<double>(), a.value("mean_held_s", 0.0));
  }
  std::cout << bounds_line(b);
}

/// "[lo, hi]" of a confidence interval in percent, or "-" when there is none.
std::string percent_interval(const json& ci) {
  return ci.is_null() ? "-" : printf_string("[%.0f, %.0f]", 100 * ci[0].get<double>(), 100 * ci[1].get<double>());
}

/// "mean ± half-width" of the time to find all targets, seconds.
std::string time_interval(const json& a) {
  if (a["mean_time_all_s"].is_null()) return "N/A";
  const json& ci = a["time_all_ci95_s"];
  if (ci.is_null()) return time_text(a["mean_time_all_s"]);
  return printf_string("%.1f ± %.1f", a["mean_time_all_s"].get<double>(),
                       0.5 * (ci[1].get<double>() - ci[0].get<double>()));
}

/// One cell of a study: a heading, then every algorithm with the 95 % intervals.
void print_cell(const json& c, bool markdown) {
  std::string overrides;
  for (const json& o : c.value("overrides", json::array())) overrides += " " + o.get<std::string>();
  const std::string head = c.value("cell", std::string("-")) + ": " + c["scenario"].get<std::string>() +
                           overrides + ", " + std::to_string(c["runs"].get<int>()) + " runs, seeds from " +
                           std::to_string(c.value("first_seed", 1));
  if (markdown) {
    std::cout << "\n**" << head << "**\n\n| algorithm | success | 95 % CI (Wilson) | mean time to find all (s) ± 95 % (t) | repeated detection | incursions | false targets / run |\n|---|---|---|---|---|---|---|\n";
  } else {
    std::cout << "\n" << head << "\nalgorithm   success  95% CI (Wilson)  mean time all (s) ± 95% (t)  repeat rate  incursions  false targets/run\n";
  }
  for (auto it = c["algorithms"].begin(); it != c["algorithms"].end(); ++it) {
    const json& a = it.value();
    const std::string ci = percent_interval(a["success_ci95"]), t = time_interval(a);
    if (markdown)
      std::cout << printf_string("| %s | %.0f %% | %s %% | %s | %.2f %% | %d | %.2f |\n", it.key().c_str(),
                                 100 * a["success_rate"].get<double>(), ci.c_str(), t.c_str(),
                                 100 * a["repeat_rate"].get<double>(), a["incursions"].get<int>(),
                                 a["false_targets"].get<double>());
    else
      std::cout << printf_string("%-10s  %6.1f%%  %15s  %27s  %10.2f%%  %10d  %17.2f\n", it.key().c_str(),
                                 100 * a["success_rate"].get<double>(), ci.c_str(), t.c_str(),
                                 100 * a["repeat_rate"].get<double>(), a["incursions"].get<int>(),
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

/// Parses "i/n" (0 <= i < n).
std::pair<int, int> parse_shard(const std::string& text, const std::string& where) {
  int i = 0, n = 1;
  char slash = 0;
  std::istringstream is(text);
  if (!(is >> i >> slash >> n) || slash != '/' || n < 1 || i < 0 || i >= n || !(is >> std::ws).eof())
    throw diffeomap::Error(where + text + ": must be i/n with 0 <= i < n");
  return {i, n};
}

}  // namespace

json bench_result(const BenchArgs& a) {
  int shard_i = 0, shard_n = 1;
  if (!a.shard.empty()) std::tie(shard_i, shard_n) = parse_shard(a.shard, "--shard ");
  for (const auto& name : a.algorithms)
    if (!parse_algorithm(name)) throw diffeomap::Error("--algorithms: unknown algorithm \"" + name + "\"");
  auto world = load_world(a.scenario, a.map, a.quiet, a.sets);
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
  Progress progress(static_cast<int>(jobs.size()), a.quiet);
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
        records[jobs[j].alg][slot] = record_of(*world, res, s, horizon);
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
  // What makes shards mergeable, checked by merge: the seeds, the map, the settings.
  b["first_seed"] = a.seed;
  b["map_fingerprint"] = world->map->fingerprint();
  b["settings"] = settings_fingerprint(a.scenario, a.sets, horizon);
  b["elapsed_s"] = progress.seconds();
  b["threads"] = threads;
  if (!a.quiet)
    std::fprintf(stderr, "searchsim: %zu runs in %.1f s on %d threads\n", jobs.size(), progress.seconds(), threads);
  return b;
}

void bench_command(const BenchArgs& a) {
  const json b = bench_result(a);
  if (!a.out.empty()) {
    fs::create_directories(a.out);
    const std::string base = (fs::path(a.out) / (b["scenario"].get<std::string>() + "_bench")).string();
    write_text_atomically(base + ".json", pretty(b));
    draw_bench(b, base + "_found.png");
  }
  if (a.json) std::cout << pretty(b);
  else if (a.markdown) print_markdown(b);
  else print_table(b);
}

// ---- merge ----

namespace {

/// One shard to merge: its JSON, its name in messages, and the manifest's cell it must belong to.
struct Shard {
  std::string where;
  json result;
  const StudyCell* expected = nullptr;
};

/// The field of a shard that must be the same in every shard of a group, as text for messages.
std::string field_text(const json& shard, const char* key) {
  return shard.contains(key) ? shard[key].dump() : std::string("(none)");
}

/// Refuses a shard that disagrees with the group's first one on what makes runs comparable.
void check_same_settings(const Shard& first, const Shard& s) {
  const std::string why = " (shards of one result must come from the same bench)";
  if (field_text(s.result, "scenario") != field_text(first.result, "scenario"))
    throw diffeomap::Error(s.where + ": scenario " + field_text(s.result, "scenario") + " differs from " +
                           first.where + "'s " + field_text(first.result, "scenario") + why);
  if (field_text(s.result, "map_fingerprint") != field_text(first.result, "map_fingerprint"))
    throw diffeomap::Error(s.where + ": ran on map " + field_text(s.result, "map_fingerprint") + ", " + first.where +
                           " on map " + field_text(first.result, "map_fingerprint") +
                           " (a different or recompiled .dmap)" + why);
  if (std::abs(s.result["horizon_s"].get<double>() - first.result["horizon_s"].get<double>()) > 1e-9)
    throw diffeomap::Error(s.where + ": horizon " + field_text(s.result, "horizon_s") + " s differs from " +
                           first.where + "'s " + field_text(first.result, "horizon_s") + " s" + why);
  if (field_text(s.result, "settings") != field_text(first.result, "settings"))
    throw diffeomap::Error(s.where + ": settings " + field_text(s.result, "settings") + " differ from " +
                           first.where + "'s " + field_text(first.result, "settings") +
                           " (another scenario file content or --set overrides)" + why);
}

/// Refuses a shard of a manifest's job that was run for another cell or on another map.
void check_against_cell(const Shard& s) {
  const StudyCell& c = *s.expected;
  const std::string cell = s.result.value("cell", std::string("(none)"));
  if (cell != c.id)
    throw diffeomap::Error(s.where + ": is a result of cell " + cell + ", the manifest's job is for cell " + c.id);
  if (s.result.value("map_fingerprint", std::string()) != c.map_fingerprint)
    throw diffeomap::Error(s.where + ": ran on map " + field_text(s.result, "map_fingerprint") + ", cell " + c.id +
                           " was set up with map " + c.map_fingerprint + " (" + c.map +
                           " changed after `searchsim study`: run the study again)");
  if (s.result.value("settings", std::string()) != c.settings)
    throw diffeomap::Error(s.where + ": settings " + field_text(s.result, "settings") + " differ from cell " + c.id +
                           "'s " + c.settings + " (the scenario file changed after `searchsim study`)");
}

/// Names the shards i/n missing from the bench of `total` runs from `first_seed`.
void check_complete(const std::vector<Shard>& shards) {
  std::map<std::tuple<std::uint64_t, int, int>, std::set<int>> seen;  // (first seed, runs, n) -> i
  std::map<std::tuple<std::uint64_t, int, int>, std::string> where;
  for (const Shard& s : shards) {
    if (!s.result.contains("shard")) continue;
    const auto [i, n] = parse_shard(s.result["shard"].get<std::string>(), s.where + ": shard ");
    const auto key = std::make_tuple(s.result.value("first_seed", std::uint64_t{1}),
                                     s.result.value("total_runs", 0), n);
    seen[key].insert(i);
    where[key] = s.where;
  }
  for (const auto& [key, got] : seen) {
    std::string missing;
    int count = 0;
    for (int i = 0; i < std::get<2>(key); ++i)
      if (!got.count(i)) {
        if (count++ < 8) missing += (missing.empty() ? "" : ", ") + std::to_string(i) + "/" + std::to_string(std::get<2>(key));
      }
    if (count)
      throw diffeomap::Error(where[key] + ": " + std::to_string(count) + " of its " + std::to_string(std::get<2>(key)) +
                             " shards missing (" + missing + (count > 8 ? ", ..." : "") + ") of " +
                             std::to_string(std::get<1>(key)) + " runs from seed " +
                             std::to_string(std::get<0>(key)) + "; give them all, or merge with --partial");
  }
}

/// Merges the shards of one group into one bench result, records in seed order.
json merge_group(const std::vector<Shard>& shards, bool partial) {
  const Shard& first = shards.front();
  std::map<std::string, std::vector<RunRecord>> records;
  std::vector<std::string> order;
  int targets = first.result.value("targets", 0);
  std::set<std::pair<std::string, std::uint64_t>> seen;
  for (const Shard& s : shards) {
    if (s.expected) check_against_cell(s);  // first: it names what the study set up
    check_same_settings(first, s);
    const json& j = s.result;
    for (auto it = j["algorithms"].begin(); it != j["algorithms"].end(); ++it) {
      if (!records.count(it.key())) order.push_back(it.key());
      if (!it.value().contains("per_run"))
        throw diffeomap::Error(s.where + ": algorithms." + it.key() + ": no per_run records");
      size_t k = 0;
      for (const json& r : it.value()["per_run"]) {
        RunRecord rec = record_from_json(r, s.where + ": algorithms." + it.key() + ".per_run[" + std::to_string(k++) + "]");
        if (!seen.insert({it.key(), rec.seed}).second)
          throw diffeomap::Error(s.where + ": algorithms." + it.key() + ": seed " + std::to_string(rec.seed) +
                                 " appears in two shards");
        if (targets == 0) targets = static_cast<int>(rec.found_time_s.size());
        records[it.key()].push_back(rec);
      }
    }
  }
  if (!partial) check_complete(shards);
  if (order.empty()) throw diffeomap::Error(first.where + ": no results");
  // Seed order is the unsharded bench's order, so that every sum is taken in the same order and
  // the merged numbers are bit-identical to it.
  for (auto& [alg, recs] : records)
    std::sort(recs.begin(), recs.end(), [](const RunRecord& x, const RunRecord& y) { return x.seed < y.seed; });
  const int runs = static_cast<int>(records[order.front()].size());
  for (const auto& a : order)
    if (static_cast<int>(records[a].size()) != runs)
      throw diffeomap::Error(first.where + ": algorithms have different run counts across the shards");
  const double horizon = first.result["horizon_s"].get<double>();
  json b = bench_json(first.result["scenario"].get<std::string>(), runs, horizon, first.result.value("dt_s", 1.0),
                      targets, order, records);
  for (const char* key : {"overrides", "cell", "label", "study"})
    if (first.result.contains(key)) b[key] = first.result[key];
  b["horizon_s"] = horizon;
  b["dt_s"] = first.result.value("dt_s", 1.0);
  b["targets"] = targets;
  std::uint64_t first_seed = records[order.front()].empty() ? 1 : records[order.front()].front().seed;
  b["first_seed"] = first_seed;
  for (const char* key : {"map_fingerprint", "settings"})
    if (first.result.contains(key)) b[key] = first.result[key];
  return b;
}

}  // namespace

json merge_results(const std::vector<std::string>& inputs, bool partial) {
  std::vector<Manifest> manifests;
  manifests.reserve(inputs.size());  // Shard::expected points into them
  std::vector<Shard> shards;
  std::vector<std::string> missing;
  for (const std::string& path : inputs) {
    json j = read_json_file(path);
    const std::string where = fs::path(path).filename().string();
    if (is_manifest(j)) {
      manifests.push_back(manifest_from_json(j, path));
      const Manifest& m = manifests.back();
      for (const StudyJob& job : m.jobs) {
        const std::string file = (fs::path(m.dir) / job.output).string();
        if (!fs::exists(file)) {
          missing.push_back(job.output);
          continue;
        }
        shards.push_back({job.output, read_json_file(file), &m.cell(job.cell)});
      }
      continue;
    }
    shards.push_back({where, std::move(j), nullptr});
  }
  if (!missing.empty() && !partial) {
    std::string list;
    for (size_t k = 0; k < missing.size() && k < 8; ++k) list += (k ? ", " : "") + missing[k];
    throw diffeomap::Error(std::to_string(missing.size()) + " of the manifest's shard files missing (" + list +
                           (missing.size() > 8 ? ", ..." : "") +
                           "): run their jobs (searchsim job MANIFEST INDEX), or merge with --partial");
  }
  for (const Shard& s : shards)
    if (!s.result.is_object() || !s.result.contains("algorithms") || !s.result.contains("scenario") ||
        !s.result.contains("horizon_s"))
      throw diffeomap::Error(s.where + ": not a searchsim bench result (missing scenario/algorithms/horizon_s)");
  if (shards.empty()) throw diffeomap::Error("merge: no results");
  // Groups by cell, in the order cells first appear.
  std::vector<std::string> cells;
  std::map<std::string, std::vector<Shard>> groups;
  for (Shard& s : shards) {
    // A manifest's job belongs to its cell whatever the file says (check_against_cell checks).
    const std::string cell = s.expected ? s.expected->id : s.result.value("cell", std::string());
    if (!groups.count(cell)) cells.push_back(cell);
    groups[cell].push_back(std::move(s));
  }
  if (manifests.empty() && cells.size() == 1) return merge_group(groups[cells.front()], partial);
  // The study's name: the manifest's, else the one the shards carry (null for plain shards).
  json study = manifests.empty() ? groups[cells.front()].front().result.value("study", json(nullptr))
                                 : json(manifests.front().study);
  json out = {{"study", study}, {"cells", json::array()}};
  for (const std::string& c : cells) out["cells"].push_back(merge_group(groups[c], partial));
  return out;
}

void merge_command(const MergeArgs& a) {
  const json merged = merge_results(a.inputs, a.partial);
  const bool study = merged.contains("cells");
  if (!a.out.empty()) {
    fs::create_directories(a.out);
    if (study) {
      write_text_atomically((fs::path(a.out) / "study.json").string(), pretty(merged));
    } else {
      const std::string base = (fs::path(a.out) / (merged["scenario"].get<std::string>() + "_bench")).string();
      write_text_atomically(base + ".json", pretty(merged));
      draw_bench(merged, base + "_found.png");
    }
  }
  if (a.json) std::cout << pretty(merged);
  else if (study)
    for (const json& c : merged["cells"]) print_cell(c, a.markdown);
  else if (a.markdown) print_markdown(merged);
  else print_table(merged);
}

}  // namespace searchsim
