// bench, merge, study and job command lines (see commands.hpp; docs/cli.md, docs/cluster.md).
#include "commands.hpp"

#include <filesystem>
#include <string>
#include <vector>

#include "bench.hpp"
#include "study.hpp"

namespace searchsim {

namespace {

/// This executable's absolute path, written into jobs.txt so that cluster nodes run the same one.
std::string own_path() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("searchsim") : p.string();
}

}  // namespace

void add_bench_commands(CLI::App& app) {
  static BenchArgs ba;
  auto* bench = app.add_subcommand("bench", "Table 2: every algorithm R times (seeds 1..R)");
  bench->add_option("scenario", ba.scenario, "Scenario JSON")->required()->check(CLI::ExistingFile);
  bench->add_option("--runs,-r", ba.runs, "Runs per algorithm")->check(CLI::Range(1, 1000000));
  bench->add_flag("--json", ba.json, "Print the results as JSON");
  bench->add_option("--threads,-t", ba.threads, "Worker threads (default: hardware threads)")->check(CLI::Range(0, 256));
  bench->add_option("--shard", ba.shard, "Only runs r with r mod n = i (i/n); join with `searchsim merge`");
  bench->add_option("--seed", ba.seed, "Seed of run 0 (run r uses seed + r)");
  bench->add_option("--map", ba.map, "auto, identity, or a .dmap path");
  bench->add_option("--algorithms", ba.algorithms, "Subset of coverage, sweep, random, oracle")->delimiter(',');
  bench->add_option("--out,-o", ba.out, "Directory for the JSON result and the found-vs-time picture");
  bench->add_option("--horizon", ba.horizon, "Override the scenario's horizon, seconds");
  bench->add_option("--set", ba.sets, "Override a scenario field before validation, e.g. coverage.preset=paper");
  bench->add_flag("--markdown", ba.markdown, "Print the results as a Markdown table (docs/results.md)");
  bench->add_flag("--quiet,-q", ba.quiet, "No progress bar nor summary line on stderr");
  bench->callback([] { bench_command(ba); });

  static MergeArgs ma;
  auto* merge = app.add_subcommand("merge", "Join `bench --shard` results, or a study's shards (its manifest)");
  merge->add_option("results", ma.inputs, "bench --json outputs of the shards, or a study's manifest.json")
      ->required()
      ->check(CLI::ExistingFile);
  merge->add_flag("--json", ma.json, "Print the merged results as JSON");
  merge->add_option("--out,-o", ma.out, "Directory for the merged JSON (and picture)");
  merge->add_flag("--markdown", ma.markdown, "Print the merged results as Markdown tables");
  merge->add_flag("--partial", ma.partial, "Merge even when shards are missing");
  merge->callback([] { merge_command(ma); });

  static std::string spec, dir;
  auto* study = app.add_subcommand("study", "Expand a study spec into a manifest of shard jobs (docs/cluster.md)");
  study->add_option("spec", spec, "Study spec JSON: scenarios x grid of overrides x seeds")
      ->required()
      ->check(CLI::ExistingFile);
  study->add_option("--dir,-d", dir, "Folder for manifest.json, jobs.txt and shards/")->required();
  study->callback([] { study_command(spec, dir, own_path()); });

  static std::string manifest;
  static int index = 0, threads = 1;
  auto* job = app.add_subcommand("job", "Run one job of a study's manifest and write its shard result");
  job->add_option("manifest", manifest, "manifest.json written by `searchsim study`")->required()->check(CLI::ExistingFile);
  job->add_option("index", index, "Job index, 0-based (a Slurm array task id, a GNU parallel argument)")->required();
  job->add_option("--threads,-t", threads, "Worker threads (default 1: the engine gives one CPU per job)")
      ->check(CLI::Range(1, 256));
  job->callback([] { job_command(manifest, index, threads); });
}

}  // namespace searchsim
