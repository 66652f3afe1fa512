#pragma once
/// @file study.hpp
/// `searchsim study SPEC.json --dir DIR`: a grid of scenarios × parameter overrides, each cell a
/// bench of seeded runs cut into shards, written as a manifest of independent jobs that GNU
/// parallel, a Slurm job array or Dask runs (`searchsim job MANIFEST INDEX`), and that
/// `searchsim merge MANIFEST` folds back into one table per cell.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench.hpp"

namespace searchsim {

/// One cell of the grid: one scenario with one set of overrides, benched over seeds
/// first_seed .. first_seed + runs - 1, cut into `shards` shards (run r in shard r mod shards).
struct StudyCell {
  std::string id;                        ///< "c000", "c001", ...: names the cell's shard files
  std::string label;                     ///< scenario name and overrides, for tables
  std::string scenario;                  ///< absolute path of the scenario JSON
  std::vector<std::string> overrides;    ///< `--set PATH=VALUE` of this cell
  std::vector<std::string> algorithms;   ///< algorithms benched
  int runs = 0;                          ///< runs per algorithm
  int shards = 1;                        ///< shards (jobs) of this cell
  std::uint64_t first_seed = 1;          ///< seed of run 0
  double horizon_s = 0.0;                ///< horizon every run flies, s
  std::string map;                       ///< absolute .dmap path, or "identity"
  std::string map_fingerprint;           ///< the map's fingerprint when the study was made
  std::string settings;                  ///< settings_fingerprint() when the study was made
};

/// One job: shard `shard` of a cell, its result written to `output` (relative to the manifest's
/// folder).
struct StudyJob {
  std::string cell;    ///< StudyCell::id
  int shard = 0;       ///< index in 0 .. cell.shards - 1
  std::string output;  ///< shard result file, relative to the manifest's folder
};

/// A study's manifest (DIR/manifest.json).
struct Manifest {
  std::string study;              ///< the spec's name
  std::string dir;                ///< folder of the manifest (outputs are relative to it)
  std::vector<StudyCell> cells;   ///< the grid, in expansion order
  std::vector<StudyJob> jobs;     ///< cells × shards, cell-major
  /// The cell with this id.
  /// @throws diffeomap::Error when there is none
  const StudyCell& cell(const std::string& id) const;
};

/// Expands a study spec (docs/cluster.md: name, scenarios, grid, algorithms, runs, first_seed,
/// shards, horizon_s, map) into its manifest. Every cell's scenario is loaded with its overrides
/// (so that a bad override is refused here, not on the cluster) and its map compiled or loaded
/// once, here, so that the jobs never compile it concurrently and all run on the same bytes.
/// @param dir folder of the manifest and of the shard files
/// @throws diffeomap::Error "SPEC.json: FIELD: problem" for a bad spec, or the scenario's error
Manifest expand_study(const std::string& spec_path, const std::string& dir);

/// The manifest as JSON, and back.
nlohmann::json manifest_json(const Manifest& m);
/// @param path the manifest file (its folder becomes Manifest::dir)
/// @throws diffeomap::Error naming the file and the field when it is malformed
Manifest manifest_from_json(const nlohmann::json& j, const std::string& path);
/// True when the JSON is a study manifest (has "cells" and "jobs"), not a bench result.
bool is_manifest(const nlohmann::json& j);

/// The bench a job runs: the cell's options and shard "INDEX/SHARDS", one thread unless said.
BenchArgs job_bench_args(const StudyCell& cell, int shard, int threads);

/// `searchsim study`: expands, writes DIR/manifest.json and DIR/jobs.txt (one `searchsim job`
/// command line per job, for GNU parallel or a job array) atomically, prints a summary.
/// @throws diffeomap::Error as expand_study, or when DIR/shards already holds files
void study_command(const std::string& spec_path, const std::string& dir, const std::string& searchsim_exe);

/// `searchsim job MANIFEST INDEX`: runs job INDEX and writes its shard result atomically, after
/// checking that the map and settings are still those the manifest was made with.
/// @throws diffeomap::Error when INDEX is out of range or the map or scenario changed
void job_command(const std::string& manifest_path, int index, int threads);

}  // namespace searchsim
