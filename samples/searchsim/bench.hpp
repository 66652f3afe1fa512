#pragma once
/// @file bench.hpp
/// `searchsim bench` (every algorithm over seeded runs, optionally one shard of them) and
/// `searchsim merge` (shards, or a study's manifest, folded back into one result per cell with
/// the checks that make the fold exact: same map, same settings, no seed twice, no shard missing).

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace searchsim {

/// Options of one bench (the `searchsim bench` command line).
struct BenchArgs {
  std::string scenario;                 ///< scenario JSON path
  int runs = 50;                        ///< runs per algorithm (all shards together)
  bool json = false;                    ///< print JSON
  int threads = 0;                      ///< worker threads (0: hardware threads)
  std::string shard;                    ///< "i/n": only runs r with r mod n = i ("" = all)
  std::uint64_t seed = 1;               ///< seed of run 0 (run r uses seed + r)
  std::string map = "auto";             ///< auto, identity or a .dmap path
  std::vector<std::string> algorithms{"coverage", "sweep", "random", "oracle"};  ///< algorithms to run
  std::string out;                      ///< directory for the JSON and picture ("" = none)
  double horizon = -1.0;                ///< horizon override, s (< 0: the scenario's)
  bool markdown = false;                ///< print a Markdown table
  std::vector<std::string> sets;        ///< `--set PATH=VALUE` overrides
  bool quiet = false;                   ///< no progress bar nor summary line on stderr
};

/// Runs the bench and returns what `bench --json` prints: scenario, runs, algorithms (summaries
/// with per-run records), horizon_s, dt_s, targets, first_seed, map_fingerprint, settings,
/// elapsed_s, threads, and shard and total_runs for a shard.
/// @throws diffeomap::Error for a bad option, scenario or map, or a failed run
nlohmann::json bench_result(const BenchArgs& args);

/// `searchsim bench`: runs it, writes --out files, prints the table, Markdown or JSON.
void bench_command(const BenchArgs& args);

/// Options of `searchsim merge`.
struct MergeArgs {
  std::vector<std::string> inputs;  ///< shard results (bench --json) and/or study manifests
  bool json = false;                ///< print JSON
  bool markdown = false;            ///< print Markdown tables
  bool partial = false;             ///< merge even when shards are missing
  std::string out;                  ///< directory for the merged JSON (and picture) ("" = none)
};

/// Folds shard results into one result per cell. A manifest input (from `searchsim study`)
/// stands for all its jobs' outputs, checked against the cells it describes. Shards are grouped
/// by their "cell" (none: one group); every group is re-aggregated from its per-run records in
/// seed order, so a complete set of shards gives exactly the unsharded bench.
/// @return one bench result when there is one group and no manifest; otherwise
///         {"study": NAME or null, "cells": [bench result + "cell", "label", "overrides"...]}
/// @throws diffeomap::Error naming the file: unreadable or not a result, shards of one group on
///         different maps, scenarios, settings or horizons, a seed twice, missing shards (unless
///         `partial`), or a shard that does not belong to the manifest's cell
nlohmann::json merge_results(const std::vector<std::string>& inputs, bool partial);

/// `searchsim merge`: merge_results, then --out files and the tables (with confidence intervals
/// for a study) or JSON.
void merge_command(const MergeArgs& args);

}  // namespace searchsim
