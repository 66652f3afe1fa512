#pragma once
/// @file report.hpp
/// Aggregation of runs into Table 2's numbers and their JSON (bench, merge), and the per-step log
/// of one run (JSON and CSV).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sim.hpp"

namespace searchsim {

/// The record of one run kept in bench results (enough to re-aggregate merged shards).
struct RunRecord {
  std::uint64_t seed = 0;             ///< the run's seed
  std::vector<double> found_time_s;   ///< per target; NaN (JSON null) when not found
  long long observations = 0;         ///< cell observations
  long long repeated = 0;             ///< repeated cell observations
  long long revisited = 0;            ///< repeated ones other than the same UAV's previous look
  int incursions = 0;                 ///< obstacle incursions
  int target_incursions = 0;  ///< moving targets: target steps that left F (must be 0)
  int kinematic_violations = 0;       ///< limit violations
  int false_targets = 0;              ///< false declarations
  double cpu_s = 0.0;                 ///< wall time of the run on its thread
  double held_s = 0.0;                ///< UAV-seconds the safety step held a UAV in place
  std::optional<double> bound_s;      ///< the run's lower bound on the time to find all (bounds.hpp)
  std::optional<double> coverage_bound;  ///< sampled targets: expected targets in the best sweepable area
};

/// Turns a run result into its record, with the run's bounds (bounds.hpp) over `horizon_s`.
RunRecord record_of(const World& world, const RunResult& r, double cpu_s, double horizon_s);

/// A two-sided confidence interval [low, high].
struct Interval {
  double low = 0.0;   ///< lower bound
  double high = 0.0;  ///< upper bound
};

/// Wilson score 95 % interval of a success probability from `successes` of `runs` (fractions in
/// [0, 1]; good at 0 % and 100 %, where the normal interval collapses); nullopt when runs = 0.
std::optional<Interval> wilson_interval95(int successes, int runs);

/// Student-t 95 % interval of the mean of `values` (mean ± t(0.975, n-1)·sd/√n, in the values'
/// unit); nullopt with fewer than 2 values.
std::optional<Interval> mean_interval95(const std::vector<double>& values);

/// Table 2's numbers for one algorithm over its runs.
/// @param records the runs; @param horizon_s success horizon; @param dt_s step (found_vs_time grid)
/// @return {"runs", "successes", "success_rate", "success_ci95" ([low, high], Wilson),
///          "mean_time_all_s" (null when no success), "time_all_ci95_s" ([low, high] s, Student t
///          over the successful runs; null with fewer than 2),
///          "repeat_rate", "incursions", "kinematic_violations", "false_targets" (mean per run),
///          "ratio_to_bound" (mean over the successful runs with a positive bound of time to find
///          all / that run's bound_s; null when none), "found_at_horizon" (mean targets found),
///          "false_targets_total", "found_vs_time": {"t_s": [...], "mean_found": [...]},
///          "cpu_s", "per_run": [...]}
nlohmann::json summarize(const std::vector<RunRecord>& records, int targets, double horizon_s, double sample_s);

/// The mean of the records' bound_s and of their coverage_bound (null where no record has one):
/// {"bound_s", "coverage_bound"}, the top-level fields of a bench result.
nlohmann::json bounds_summary(const std::vector<RunRecord>& records);

/// A record as JSON and back.
nlohmann::json to_json(const RunRecord& r);
/// @throws diffeomap::Error naming `where` when a field is missing or mistyped
RunRecord record_from_json(const nlohmann::json& j, const std::string& where);

/// The per-step log of a traced run as JSON: scenario, algorithm, seed, targets, metrics and
/// one entry per step {t_s, found, uavs: [[x, y, heading_deg, u, v], ...], declared: [...]}.
nlohmann::json run_log_json(const World& world, const RunResult& run);
/// The per-step log as CSV: t_s,uav,x,y,heading_deg,u,v,found (u, v = φ(x, y)).
std::string run_log_csv(const World& world, const RunResult& run);
/// Metrics of one run as JSON (time_all_s, success, found_time_s, repeat_rate, incursions, ...).
nlohmann::json run_metrics_json(const RunResult& run);

/// Reads a JSON file.
/// @throws diffeomap::Error "NAME: cannot open (PATH)" or "NAME: not valid JSON" (NAME = file name)
nlohmann::json read_json_file(const std::string& path);

/// Writes text atomically (temporary file beside it, then rename).
/// @throws diffeomap::Error when it cannot be written
void write_text_atomically(const std::string& path, const std::string& text);

}  // namespace searchsim
