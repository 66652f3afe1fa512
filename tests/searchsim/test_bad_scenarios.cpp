// The bad scenario corpus, tests/data/bad/scenario/: one named test per file checks its one-line
// message (the scenario file, the JSON path or the environment, the problem); one CLI test runs
// `searchsim run FILE --out DIR` on every file: exit 1, nothing on stdout, exactly that line on
// stderr, and nothing written (no output directory, no map, no temporary file).
//
// The files point at ../../scenarios/tiny.geojson (a valid 2 km square with one block) or at
// ../env/bowtie_region.geojson (a bad environment). The CLI runs on a copy of that layout whose
// tiny.dmap is compiled beforehand, so that a scenario which is rejected only once the world is
// built (a target in an obstacle) would show any stray write.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "../common/cli_run.hpp"

#include "../common/error_checks.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/scenario.hpp"
#include "../common/test_output.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using diffeomap::test::quoted;

namespace {

const fs::path kDir = fs::path(DIFFEOMAP_BAD_DATA) / "scenario";

/// Where a file is rejected: by formats::read_scenario, or only by searchsim once it looks at the
/// environment and builds the world.
enum class Stage { parse, world };

struct Expected {
  Stage stage;
  std::string message;  ///< the whole message after "searchsim: " (world stage: its start)
};

/// Every file of the corpus and its message. A file added to the directory without an entry here
/// fails "every bad scenario file has a named expectation".
const std::map<std::string, Expected>& expected() {
  static const std::map<std::string, Expected> m = {
      {"alpha_90.json", {Stage::parse, "alpha_90.json: sensor.alpha_deg: must be in [0,90)"}},
      {"beta_zero.json", {Stage::parse, "beta_zero.json: sensor.beta_deg: must be in (0,90)"}},
      {"fov_past_horizon.json", {Stage::parse, "fov_past_horizon.json: sensor.beta_deg: alpha_deg + beta_deg must be below 90 (the far edge of the field of view would lie at or beyond the horizon)"}},
      {"blank.json", {Stage::parse, "blank.json: file is empty"}},
      {"cell_too_small.json", {Stage::world, "cell_too_small.json: grid.cell_km: cells of 1e-06 km give 4e+12 cells over the environment (at most 1e+07)"}},
      {"cell_zero.json", {Stage::parse, "cell_zero.json: grid.cell_km: must be > 0"}},
      {"comms_negative.json", {Stage::parse, "comms_negative.json: comms.range_km: must be >= 0"}},
      {"count_fractional.json", {Stage::parse, "count_fractional.json: uavs.count: must be an integer"}},
      {"count_negative.json", {Stage::parse, "count_negative.json: uavs.count: must be an integer in [1,1000]"}},
      {"count_string.json", {Stage::parse, "count_string.json: uavs.count: must be an integer"}},
      {"count_too_large.json", {Stage::parse, "count_too_large.json: uavs.count: must be an integer in [1,1000]"}},
      {"count_zero.json", {Stage::parse, "count_zero.json: uavs.count: must be an integer in [1,1000]"}},
      {"coverage_unknown_preset.json", {Stage::parse, "coverage_unknown_preset.json: coverage.preset: must be one of \"engineered\", \"paper\", \"paper-min\" (got \"fast\")"}},
      {"coverage_zero_gain.json", {Stage::parse, "coverage_zero_gain.json: coverage.gain: must be > 0"}},
      {"dt_negative.json", {Stage::parse, "dt_negative.json: time.dt_s: must be > 0"}},
      {"dt_string.json", {Stage::parse, "dt_string.json: time.dt_s: must be a number"}},
      {"dt_zero.json", {Stage::parse, "dt_zero.json: time.dt_s: must be > 0"}},
      {"empty.json", {Stage::parse, "empty.json: file is empty"}},
      {"environment_empty.json", {Stage::parse, "environment_empty.json: environment: must not be empty"}},
      {"environment_file_missing.json", {Stage::world, "environment_file_missing.json: environment: file not found ("}},
      {"environment_invalid.json", {Stage::world, "environment_invalid.json: environment: "}},
      {"environment_is_directory.json", {Stage::world, "environment_is_directory.json: environment: not a regular file ("}},
      {"environment_not_string.json", {Stage::parse, "environment_not_string.json: environment: must be a string"}},
      {"false_alarm_above_p0.json", {Stage::parse, "false_alarm_above_p0.json: sensor.false_alarm: must be < sensor.p0 (else detections carry no information)"}},
      {"fov_unknown.json", {Stage::parse, "fov_unknown.json: sensor.fov: must be one of \"rotated\", \"axis\" (got \"diagonal\")"}},
      {"height_zero.json", {Stage::parse, "height_zero.json: uavs.height_m: must be > 0"}},
      {"horizon_below_dt.json", {Stage::parse, "horizon_below_dt.json: time.horizon_s: must be >= time.dt_s"}},
      {"horizon_missing.json", {Stage::parse, "horizon_missing.json: time.horizon_s: missing"}},
      {"initial_beyond_range.json", {Stage::parse, "initial_beyond_range.json: uavs.initial[1][0]: coordinate beyond 1e7"}},
      {"initial_count_mismatch.json", {Stage::parse, "initial_count_mismatch.json: uavs.initial: has 2 poses but uavs.count is 3"}},
      {"initial_in_obstacle.json", {Stage::world, "initial_in_obstacle.json: uavs.initial[1]: (1, 1) is not in the free space"}},
      {"initial_outside_region.json", {Stage::world, "initial_outside_region.json: uavs.initial[1]: (3, 1) is not in the free space"}},
      {"initial_short_pose.json", {Stage::parse, "initial_short_pose.json: uavs.initial[0]: must be [x, y] or [x, y, heading_deg]"}},
      {"initial_unknown_word.json", {Stage::parse, "initial_unknown_word.json: uavs.initial: must be \"random\" or a list of [x, y] or [x, y, heading_deg]"}},
      {"invalid_utf8.json", {Stage::parse, "invalid_utf8.json: byte 22: not valid JSON (invalid string: ill-formed UTF-8 byte; last read: '\"invalid_\\xFF')"}},
      {"lambda_negative.json", {Stage::parse, "lambda_negative.json: sensor.lambda: must be >= 0"}},
      {"max_turn_above_180.json", {Stage::parse, "max_turn_above_180.json: uavs.max_turn_deg: must be in (0,180]"}},
      {"max_turn_zero.json", {Stage::parse, "max_turn_zero.json: uavs.max_turn_deg: must be in (0,180]"}},
      {"mean_in_obstacle.json", {Stage::world, "mean_in_obstacle.json: targets.means[1]: (1, 1) is not in the free space"}},
      {"mean_not_a_pair.json", {Stage::parse, "mean_not_a_pair.json: targets.means[1]: must be [x, y]"}},
      {"mean_outside_region.json", {Stage::world, "mean_outside_region.json: targets.means[1]: (5, 5) is not in the free space"}},
      {"means_count_with_list.json", {Stage::parse, "means_count_with_list.json: targets.count: only allowed with \"means\": \"random\""}},
      {"means_empty.json", {Stage::parse, "means_empty.json: targets.means: must hold at least one target"}},
      {"means_random_without_count.json", {Stage::parse, "means_random_without_count.json: targets.count: missing"}},
      {"means_unknown_word.json", {Stage::parse, "means_unknown_word.json: targets.means: must be a list of [x, y] or \"random\""}},
      {"missing_environment.json", {Stage::parse, "missing_environment.json: environment: missing"}},
      {"misspelt_field.json", {Stage::parse, "misspelt_field.json: sensor.pmax: unknown field"}},
      {"name_not_string.json", {Stage::parse, "name_not_string.json: name: must be a string"}},
      {"not_json.json", {Stage::parse, "not_json.json: byte 2: not valid JSON (invalid literal; last read: 'na')"}},
      {"number_overflow.json", {Stage::parse, "number_overflow.json: byte 121: number '1e400' overflows a double"}},
      {"p0_zero.json", {Stage::parse, "p0_zero.json: sensor.p0: must be in (0,1]"}},
      {"p_max_one.json", {Stage::parse, "p_max_one.json: sensor.p_max: must be in (0,1)"}},
      {"prior_unknown.json", {Stage::parse, "prior_unknown.json: targets.prior: must be one of \"paper\", \"mass\" (got \"uniform\")"}},
      {"sigma_zero.json", {Stage::parse, "sigma_zero.json: targets.sigma_km: must be > 0"}},
      {"speed_negative.json", {Stage::parse, "speed_negative.json: uavs.speed_km_s: must be > 0"}},
      {"speed_zero.json", {Stage::parse, "speed_zero.json: uavs.speed_km_s: must be > 0"}},
      {"time_not_object.json", {Stage::parse, "time_not_object.json: time: must be an object"}},
      {"too_many_steps.json", {Stage::parse, "too_many_steps.json: time.horizon_s: more than 1e7 steps"}},
      {"top_level_array.json", {Stage::parse, "top_level_array.json: (top level): must be a JSON object"}},
      {"trailing_comma.json", {Stage::parse, "trailing_comma.json: byte 74: not valid JSON (unexpected '}'; expected string literal)"}},
      {"truncated.json", {Stage::parse, "truncated.json: byte 149: truncated JSON (unexpected end of input)"}},
      {"truth_unknown.json", {Stage::parse, "truth_unknown.json: targets.truth: must be one of \"mean\", \"sampled\" (got \"exact\")"}},
      {"units_unknown.json", {Stage::parse, "units_unknown.json: units: must be one of \"km\", \"m\", \"deg\" (got \"miles\")"}},
      {"unknown_field.json", {Stage::parse, "unknown_field.json: algorithm: unknown field"}},
      {"update_unknown.json", {Stage::parse, "update_unknown.json: sensor.update: must be one of \"cell\", \"fov\" (got \"batch\")"}},
  };
  return m;
}


/// Every file under `root` with its size and modification time: equal snapshots mean nothing
/// was written, renamed or removed.
std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> snapshot(const fs::path& root) {
  std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> s;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string rel = fs::relative(e.path(), root).string();
    s[rel] = {e.is_regular_file() ? e.file_size() : 0, e.last_write_time()};
  }
  return s;
}

#ifdef DIFFEOMAP_MAPCOMPILER
/// A copy of the corpus layout with tiny.dmap already compiled: <root>/data/bad/scenario/*,
/// <root>/data/bad/env/bowtie_region.geojson, <root>/data/scenarios/tiny.{geojson,dmap}.
fs::path make_layout(const std::string& name) {
  const fs::path root = diffeomap::test::output_dir() / ("bad_scenarios_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "data" / "bad" / "env");
  fs::create_directories(root / "data" / "scenarios");
  fs::copy(kDir, root / "data" / "bad" / "scenario");
  fs::copy_file(fs::path(DIFFEOMAP_BAD_DATA) / "env" / "bowtie_region.geojson",
                root / "data" / "bad" / "env" / "bowtie_region.geojson");
  const fs::path env = root / "data" / "scenarios" / "tiny.geojson";
  fs::copy_file(fs::path(DIFFEOMAP_TEST_DATA) / "scenarios" / "tiny.geojson", env);
  const std::string cmd = quoted(DIFFEOMAP_MAPCOMPILER) + " compile " + quoted(env) + " -o " +
                          quoted(root / "data" / "scenarios" / "tiny.dmap") +
                          " --grid 64 -q >/dev/null 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  return root;
}


using diffeomap::test::Run;
using diffeomap::test::slurp;

/// `searchsim run SCENARIO --out <root>/out`, stdout and stderr captured beside (not inside) root.
Run run_searchsim(const fs::path& root, const std::string& file) {
  const fs::path out = root.string() + ".stdout", err = root.string() + ".stderr";
  return diffeomap::test::run_captured(
      SEARCHSIM_EXE,
      "run " + quoted(root / "data" / "bad" / "scenario" / file) + " --out " + quoted(root / "out"),
      out, err);
}

/// Runs one file through the CLI on a fresh layout: exit 1, nothing on stdout, one line on
/// stderr, nothing written. Returns that line without "searchsim: " and the newline.
std::string cli_message(const fs::path& root, const std::string& file) {
  const auto before = snapshot(root);
  const Run r = run_searchsim(root, file);
  INFO(file << ": stderr: " << r.err);
  CHECK(r.code == 1);
  CHECK(r.out.empty());
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK_THAT(r.err, StartsWith("searchsim: "));
  CHECK_THAT(r.err, !Contains("internal error"));
  CHECK(!fs::exists(root / "out"));
  CHECK(snapshot(root) == before);
  std::string line = r.err.substr(0, r.err.find('\n'));
  return line.rfind("searchsim: ", 0) == 0 ? line.substr(11) : line;
}
#endif

/// The named check of one file: the message of read_scenario (parse stage) or of `searchsim run`
/// (world stage) is the expected one, names the file first and is one line.
void check_file(const std::string& file) {
  const auto it = expected().find(file);
  REQUIRE(it != expected().end());
  const Expected& e = it->second;
  REQUIRE(fs::exists(kDir / file));
  const std::string parsed =
      diffeomap::test::error_of([&] { diffeomap::formats::read_scenario((kDir / file).string()); });
  if (e.stage == Stage::parse) {
    diffeomap::test::check_message(parsed, file + ": ", {});
    CHECK(parsed == e.message);
    return;
  }
  CHECK(parsed.empty());  // a valid scenario file; the problem is in what it refers to
#ifdef DIFFEOMAP_MAPCOMPILER
  const fs::path root = make_layout(fs::path(file).stem().string());
  const std::string m = cli_message(root, file);
  CHECK_THAT(m, StartsWith(e.message));
  fs::remove_all(root);
#endif
}

}  // namespace

TEST_CASE("bad scenario: every file has a named expectation, and every expectation a file",
          "[searchsim][errors][corpus]") {
  std::set<std::string> files;
  for (const auto& f : fs::directory_iterator(kDir)) files.insert(f.path().filename().string());
  std::set<std::string> named;
  for (const auto& [f, e] : expected()) named.insert(f);
  CHECK(files == named);
  CHECK(files.size() >= 60);
}

#define BAD_SCENARIO_TEST(FILE, WHAT) \
  TEST_CASE("bad scenario " FILE ": " WHAT, "[searchsim][errors][corpus]") { check_file(FILE); }

BAD_SCENARIO_TEST("empty.json", "an empty file")
BAD_SCENARIO_TEST("blank.json", "only white space")
BAD_SCENARIO_TEST("not_json.json", "not JSON at all")
BAD_SCENARIO_TEST("truncated.json", "truncated JSON")
BAD_SCENARIO_TEST("trailing_comma.json", "a trailing comma")
BAD_SCENARIO_TEST("invalid_utf8.json", "invalid UTF-8 in a string")
BAD_SCENARIO_TEST("number_overflow.json", "a number beyond the double range")
BAD_SCENARIO_TEST("top_level_array.json", "top level not an object")
BAD_SCENARIO_TEST("missing_environment.json", "no environment")
BAD_SCENARIO_TEST("environment_not_string.json", "environment not a string")
BAD_SCENARIO_TEST("environment_empty.json", "environment empty")
BAD_SCENARIO_TEST("environment_file_missing.json", "environment file missing")
BAD_SCENARIO_TEST("environment_is_directory.json", "environment is a directory")
BAD_SCENARIO_TEST("environment_invalid.json", "environment file invalid (self-intersecting region)")
BAD_SCENARIO_TEST("units_unknown.json", "unknown units")
BAD_SCENARIO_TEST("name_not_string.json", "name not a string")
BAD_SCENARIO_TEST("unknown_field.json", "an unknown top-level field")
BAD_SCENARIO_TEST("misspelt_field.json", "a misspelt field")
BAD_SCENARIO_TEST("time_not_object.json", "time not an object")
BAD_SCENARIO_TEST("dt_zero.json", "zero dt")
BAD_SCENARIO_TEST("dt_negative.json", "negative dt")
BAD_SCENARIO_TEST("dt_string.json", "dt a string")
BAD_SCENARIO_TEST("horizon_missing.json", "no horizon")
BAD_SCENARIO_TEST("horizon_below_dt.json", "horizon below dt")
BAD_SCENARIO_TEST("too_many_steps.json", "more than 1e7 steps")
BAD_SCENARIO_TEST("cell_zero.json", "zero cell size")
BAD_SCENARIO_TEST("cell_too_small.json", "a cell size giving 4e12 cells")
BAD_SCENARIO_TEST("count_zero.json", "zero UAVs")
BAD_SCENARIO_TEST("count_negative.json", "a negative UAV count")
BAD_SCENARIO_TEST("count_fractional.json", "a fractional UAV count")
BAD_SCENARIO_TEST("count_string.json", "a UAV count as a string")
BAD_SCENARIO_TEST("count_too_large.json", "5000 UAVs")
BAD_SCENARIO_TEST("initial_count_mismatch.json", "fewer initial poses than UAVs")
BAD_SCENARIO_TEST("initial_unknown_word.json", "initial neither random nor a list")
BAD_SCENARIO_TEST("initial_short_pose.json", "an initial pose with one number")
BAD_SCENARIO_TEST("initial_beyond_range.json", "an initial pose beyond 1e7")
BAD_SCENARIO_TEST("initial_in_obstacle.json", "a UAV starting inside an obstacle")
BAD_SCENARIO_TEST("initial_outside_region.json", "a UAV starting outside the region")
BAD_SCENARIO_TEST("speed_zero.json", "zero speed")
BAD_SCENARIO_TEST("speed_negative.json", "negative speed")
BAD_SCENARIO_TEST("max_turn_zero.json", "zero turn limit")
BAD_SCENARIO_TEST("max_turn_above_180.json", "turn limit above 180 degrees")
BAD_SCENARIO_TEST("height_zero.json", "zero flight height")
BAD_SCENARIO_TEST("alpha_90.json", "camera tilt of 90 degrees")
BAD_SCENARIO_TEST("beta_zero.json", "zero beta")
BAD_SCENARIO_TEST("fov_past_horizon.json", "alpha + beta of 90 degrees: the far edge at the horizon")
BAD_SCENARIO_TEST("p0_zero.json", "zero detection probability")
BAD_SCENARIO_TEST("false_alarm_above_p0.json", "false alarms above p0")
BAD_SCENARIO_TEST("lambda_negative.json", "negative lambda")
BAD_SCENARIO_TEST("p_max_one.json", "P_max of 1")
BAD_SCENARIO_TEST("fov_unknown.json", "unknown FoV frame")
BAD_SCENARIO_TEST("update_unknown.json", "unknown map update")
BAD_SCENARIO_TEST("comms_negative.json", "negative comms range")
BAD_SCENARIO_TEST("truth_unknown.json", "unknown truth")
BAD_SCENARIO_TEST("prior_unknown.json", "unknown prior")
BAD_SCENARIO_TEST("sigma_zero.json", "zero sigma")
BAD_SCENARIO_TEST("means_empty.json", "no targets")
BAD_SCENARIO_TEST("means_unknown_word.json", "means neither random nor a list")
BAD_SCENARIO_TEST("means_random_without_count.json", "random means without a count")
BAD_SCENARIO_TEST("means_count_with_list.json", "a count beside a list of means")
BAD_SCENARIO_TEST("mean_not_a_pair.json", "a mean with one number")
BAD_SCENARIO_TEST("mean_in_obstacle.json", "a target mean inside an obstacle")
BAD_SCENARIO_TEST("mean_outside_region.json", "a target mean outside the region")
BAD_SCENARIO_TEST("coverage_unknown_preset.json", "unknown coverage preset")
BAD_SCENARIO_TEST("coverage_zero_gain.json", "zero coverage gain")

#ifdef DIFFEOMAP_MAPCOMPILER
TEST_CASE("bad scenario: `searchsim run` on every file exits 1 with its one line and writes nothing",
          "[searchsim][errors][corpus][cli]") {
  const fs::path root = make_layout("all");
  int runs = 0;
  for (const auto& [file, e] : expected()) {
    INFO(file);
    const std::string m = cli_message(root, file);
    if (e.stage == Stage::parse) {
      CHECK(m == e.message);
    } else {
      CHECK_THAT(m, StartsWith(e.message));
    }
    ++runs;
  }
  CHECK(runs == static_cast<int>(expected().size()));
  // The bad environment's own message comes through, naming its file, place and problem.
  CHECK_THAT(cli_message(root, "environment_invalid.json"),
             Contains("bowtie_region.geojson: feature 0 ring 0 edge 0 and edge 2: self-intersection (edges cross)"));
  fs::remove_all(root);
}
#endif
