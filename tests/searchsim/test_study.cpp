// searchsim study / job / merge: the grid's expansion into cells and shard jobs, the manifest's
// round trip, the merge of a study's shards into one result per cell (equal to an unsharded
// bench), and merge's refusals (another map, other settings, a missing shard, a shard of
// another cell); the 95 % intervals on textbook cases.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "bench.hpp"
#include "diffeomap/error.hpp"
#include "report.hpp"
#include "study.hpp"
#include "../common/test_output.hpp"

using namespace searchsim;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

const std::string kTinyScenario = std::string(DIFFEOMAP_TEST_DATA) + "/scenarios/tiny.json";

/// A fresh folder under the test output.
fs::path fresh_dir(const std::string& name) {
  const fs::path dir = diffeomap::test::output_dir() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// Writes a study spec on the tiny scenario (identity map, short horizon: runs take milliseconds).
fs::path write_spec(const fs::path& dir, json spec) {
  spec["scenarios"] = {kTinyScenario};
  if (!spec.contains("map")) spec["map"] = "identity";
  if (!spec.contains("horizon_s")) spec["horizon_s"] = 30;
  const fs::path path = dir / "spec.json";
  std::ofstream(path) << spec.dump(2);
  return path;
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  json j;
  in >> j;
  return j;
}

void write_json(const fs::path& p, const json& j) { std::ofstream(p) << j.dump(2); }

/// The message of the diffeomap::Error `f` throws ("" when it throws none).
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const diffeomap::Error& e) {
    return e.what();
  }
  return "";
}

/// A result without what changes from one execution to the next (timings, threads).
json without_timings(const json& j) {
  if (j.is_object()) {
    json out = json::object();
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key() != "cpu_s" && it.key() != "elapsed_s" && it.key() != "threads") out[it.key()] = without_timings(it.value());
    return out;
  }
  if (j.is_array()) {
    json out = json::array();
    for (const json& v : j) out.push_back(without_timings(v));
    return out;
  }
  return j;
}

/// Runs every job of the study in `dir` (writes its shards) and returns the manifest's path.
fs::path make_and_run_study(const fs::path& dir, const json& spec) {
  study_command(write_spec(dir, spec).string(), (dir / "study").string(), "searchsim");
  const fs::path manifest = dir / "study" / "manifest.json";
  const Manifest m = manifest_from_json(read_json(manifest), manifest.string());
  for (size_t k = 0; k < m.jobs.size(); ++k) job_command(manifest.string(), static_cast<int>(k), 1);
  return manifest;
}

}  // namespace

TEST_CASE("study: scenarios x grid x seeds expand into cells and shard jobs", "[searchsim][study]") {
  const fs::path dir = fresh_dir("study_expand");
  const json spec = {{"name", "gain"}, {"grid", {{"coverage.gain", {0.1, 0.5, 1.0}}, {"comms.range_km", {1, 5}}}},
                     {"algorithms", {"coverage", "sweep"}}, {"runs", 6}, {"shards", 3}, {"first_seed", 11}};
  const Manifest m = expand_study(write_spec(dir, spec).string(), (dir / "out").string());
  REQUIRE(m.cells.size() == 3 * 2);
  REQUIRE(m.jobs.size() == 3 * 2 * 3);
  CHECK(m.study == "gain");
  std::set<std::string> settings, labels;
  for (const StudyCell& c : m.cells) {
    CHECK(c.overrides.size() == 2);
    CHECK(c.runs == 6);
    CHECK(c.first_seed == 11);
    CHECK(c.horizon_s == 30);
    CHECK(c.map == "identity");
    CHECK(c.map_fingerprint.rfind("identity:", 0) == 0);
    settings.insert(c.settings);
    labels.insert(c.label);
  }
  CHECK(settings.size() == m.cells.size());  // every cell's overrides change its settings
  CHECK(labels.size() == m.cells.size());
  // The product in sorted key order: comms.range_km varies slowest.
  CHECK(m.cells[0].overrides == std::vector<std::string>{"comms.range_km=1", "coverage.gain=0.1"});
  CHECK(m.cells[1].overrides == std::vector<std::string>{"comms.range_km=1", "coverage.gain=0.5"});
  // A string value goes to --set as that string, even when it looks like a number.
  {
    const json quoted_spec = {{"grid", {{"coverage.pick", {"greedy"}}, {"name", {"5"}}}}, {"runs", 2}};
    const Manifest q = expand_study(write_spec(dir, quoted_spec).string(), (dir / "quoted").string());
    CHECK(q.cells[0].overrides == std::vector<std::string>{"coverage.pick=greedy", "name=\"5\""});
    CHECK(q.cells[0].label == "5 coverage.pick=greedy name=\"5\"");
  }
  // Every (cell, shard) exactly once, each with its own output.
  std::set<std::pair<std::string, int>> jobs;
  std::set<std::string> outputs;
  for (const StudyJob& j : m.jobs) {
    jobs.insert({j.cell, j.shard});
    outputs.insert(j.output);
    CHECK(j.shard < m.cell(j.cell).shards);
  }
  CHECK(jobs.size() == m.jobs.size());
  CHECK(outputs.size() == m.jobs.size());
  // The manifest round trip keeps everything.
  const Manifest back = manifest_from_json(manifest_json(m), (dir / "out" / "manifest.json").string());
  CHECK(manifest_json(back) == manifest_json(m));
  // A job's bench is the cell's, one shard of it.
  const BenchArgs a = job_bench_args(m.cells[4], 2, 1);
  CHECK(a.shard == "2/3");
  CHECK(a.seed == 11);
  CHECK(a.sets == m.cells[4].overrides);
}

TEST_CASE("study: a bad spec is refused with its file and field", "[searchsim][study]") {
  const fs::path dir = fresh_dir("study_bad_spec");
  auto refusal = [&](const json& spec) {
    return error_of([&] { expand_study(write_spec(dir, spec).string(), (dir / "out").string()); });
  };
  CHECK(refusal({{"runs", 4}, {"sweeps", 2}}) == "spec.json: sweeps: unknown field");
  CHECK(refusal({{"grid", {{"coverage.gain", {0.1}}}}}) == "spec.json: runs: missing");
  CHECK(refusal({{"runs", 4}, {"shards", 5}}) == "spec.json: shards: must be in 1..runs (4)");
  CHECK(refusal({{"runs", 4}, {"grid", {{"coverage.gain", 0.1}}}}) ==
        "spec.json: grid.coverage.gain: must be a non-empty array of values");
  CHECK(refusal({{"runs", 4}, {"algorithms", {"lawnmower"}}}) == "spec.json: algorithms: unknown algorithm \"lawnmower\"");
  // An override the scenario refuses is refused at expansion, with the scenario's own message.
  const std::string p0 = refusal({{"runs", 4}, {"grid", {{"sensor.p0", {0.5, 2}}}}});
  CHECK(p0.find("tiny.json") != std::string::npos);
  CHECK(p0.find("sensor.p0") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "out" / "manifest.json"));
}

TEST_CASE("study: merge folds every cell's shards into its unsharded bench", "[searchsim][study][merge]") {
  const fs::path dir = fresh_dir("study_merge");
  const json spec = {{"grid", {{"coverage.gain", {0.2, 0.6}}}}, {"algorithms", {"coverage", "random"}},
                     {"runs", 4}, {"shards", 2}, {"first_seed", 3}};
  const fs::path manifest = make_and_run_study(dir, spec);
  const json merged = merge_results({manifest.string()}, false);
  REQUIRE(merged["cells"].size() == 2);
  const Manifest m = manifest_from_json(read_json(manifest), manifest.string());
  for (size_t k = 0; k < 2; ++k) {
    const json& cell = merged["cells"][k];
    INFO(cell["cell"]);
    CHECK(cell["cell"] == m.cells[k].id);
    CHECK(cell["runs"] == 4);
    for (const char* alg : {"coverage", "random"}) {
      CHECK(cell["algorithms"][alg]["per_run"].size() == 4);
      CHECK(cell["algorithms"][alg].contains("success_ci95"));
    }
    // The same cell as one unsharded bench: equal run for run and in every aggregate.
    BenchArgs whole = job_bench_args(m.cells[k], 0, 1);
    whole.shard.clear();
    json expected = bench_result(whole);
    json got = cell;
    for (const char* key : {"cell", "label", "study"}) got.erase(key);
    CHECK(without_timings(got) == without_timings(expected));
  }
}

TEST_CASE("merge refuses shards of other maps, settings or cells, and missing shards", "[searchsim][study][merge]") {
  const fs::path dir = fresh_dir("study_refusals");
  const json spec = {{"grid", {{"coverage.gain", {0.2, 0.6}}}}, {"algorithms", {"sweep"}}, {"runs", 4}, {"shards", 2}};
  const fs::path manifest = make_and_run_study(dir, spec);
  const fs::path shards = dir / "study" / "shards";
  const fs::path s0 = shards / "c000-s000.json", s1 = shards / "c000-s001.json";
  const json original = read_json(s1);
  REQUIRE(error_of([&] { merge_results({manifest.string()}, false); }).empty());

  // Plain shard files: the same bench merges, another map or other settings do not.
  CHECK(error_of([&] { merge_results({s0.string(), s1.string()}, false); }).empty());
  json other_map = original;
  other_map["map_fingerprint"] = "dmap:crc32=0badf00d:size=1";
  write_json(s1, other_map);
  CHECK(error_of([&] { merge_results({s0.string(), s1.string()}, false); }) ==
        "c000-s001.json: ran on map \"dmap:crc32=0badf00d:size=1\", c000-s000.json on map \"identity:0,0,2,2:1\""
        " (a different or recompiled .dmap) (shards of one result must come from the same bench)");
  // Through the manifest, the cell's recorded map is named too.
  CHECK(error_of([&] { merge_results({manifest.string()}, false); }).find("cell c000 was set up with map identity") !=
        std::string::npos);
  json other_settings = original;
  other_settings["settings"] = "scenario:crc32=12345678:horizon_s=30";
  write_json(s1, other_settings);
  CHECK(error_of([&] { merge_results({s0.string(), s1.string()}, false); })
            .find("c000-s001.json: settings \"scenario:crc32=12345678:horizon_s=30\" differ from c000-s000.json's") == 0);

  // A shard of another cell put in this cell's place.
  json stray = read_json(shards / "c001-s001.json");
  write_json(s1, stray);
  CHECK(error_of([&] { merge_results({manifest.string()}, false); }) ==
        "shards/c000-s001.json: is a result of cell c001, the manifest's job is for cell c000");

  // A missing shard: named, and --partial merges what there is.
  fs::remove(s1);
  CHECK(error_of([&] { merge_results({manifest.string()}, false); }) ==
        "1 of the manifest's shard files missing (shards/c000-s001.json): run their jobs (searchsim job MANIFEST "
        "INDEX), or merge with --partial");
  CHECK(error_of([&] { merge_results({s0.string()}, false); }) ==
        "c000-s000.json: 1 of its 2 shards missing (1/2) of 4 runs from seed 1; give them all, or merge with --partial");
  const json partial = merge_results({manifest.string()}, true);
  CHECK(partial["cells"][0]["runs"] == 2);
  CHECK(partial["cells"][1]["runs"] == 4);

  // The same shard twice.
  CHECK(error_of([&] { merge_results({s0.string(), s0.string()}, false); }).find("appears in two shards") !=
        std::string::npos);
}

TEST_CASE("job: refuses to run when the scenario changed after the study", "[searchsim][study]") {
  const fs::path dir = fresh_dir("study_changed");
  const fs::path scenario = dir / "tiny.json";
  fs::copy_file(kTinyScenario, scenario);
  fs::copy_file(fs::path(kTinyScenario).parent_path() / "tiny.geojson", dir / "tiny.geojson");
  json spec = {{"runs", 2}, {"map", "identity"}, {"horizon_s", 20}, {"scenarios", {scenario.string()}}};
  std::ofstream(dir / "spec.json") << spec.dump();
  study_command((dir / "spec.json").string(), (dir / "study").string(), "searchsim");
  json edited = read_json(scenario);
  edited["sensor"]["p0"] = 0.8;
  write_json(scenario, edited);
  const std::string message = error_of([&] { job_command((dir / "study" / "manifest.json").string(), 0, 1); });
  CHECK(message.find("manifest.json: job 0: ") == 0);
  CHECK(message.find("run the study again") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "study" / "shards" / "c000-s000.json"));
  CHECK(error_of([&] { job_command((dir / "study" / "manifest.json").string(), 1, 1); }) ==
        "manifest.json: no job 1 (jobs 0..0)");
  // A new study in a folder that holds an earlier one's shards is refused.
  write_json(scenario, read_json(kTinyScenario));
  job_command((dir / "study" / "manifest.json").string(), 0, 1);
  CHECK(error_of([&] { study_command((dir / "spec.json").string(), (dir / "study").string(), "searchsim"); }) ==
        (dir / "study" / "shards").string() + ": not empty (shards of an earlier study): remove it or choose another --dir");
}

TEST_CASE("95 % intervals: Wilson on success rates, Student t on mean times", "[searchsim][study][ci]") {
  // Wilson with no success: [0, z²/(n + z²)] (the normal interval would collapse to [0, 0]).
  const double z2 = 1.959963984540054 * 1.959963984540054;
  const auto none = wilson_interval95(0, 10);
  REQUIRE(none);
  CHECK(none->low == Approx(0.0).margin(1e-15));
  CHECK(none->high == Approx(z2 / (10 + z2)));
  // Symmetry: k of n successes mirrors n - k; the interval holds the rate and narrows with n.
  for (int n : {1, 7, 50})
    for (int k = 0; k <= n; ++k) {
      const auto a = wilson_interval95(k, n), b = wilson_interval95(n - k, n);
      CHECK(a->low == Approx(1.0 - b->high).margin(1e-12));
      CHECK(a->low <= double(k) / n + 1e-12);
      CHECK(a->high >= double(k) / n - 1e-12);
    }
  CHECK(wilson_interval95(25, 100)->high - wilson_interval95(25, 100)->low <
        wilson_interval95(5, 20)->high - wilson_interval95(5, 20)->low);
  CHECK_FALSE(wilson_interval95(0, 0));
  // Student t with 1 degree of freedom: t(0.975, 1) = 12.7062 (the tables' value); {0, 2}: mean 1,
  // sd √2, half-width 12.7062·√2/√2.
  const auto t1 = mean_interval95({0.0, 2.0});
  REQUIRE(t1);
  CHECK(t1->low == Approx(1.0 - 12.7062).epsilon(1e-5));
  CHECK(t1->high == Approx(1.0 + 12.7062).epsilon(1e-5));
  CHECK_FALSE(mean_interval95({5.0}));
}
