// Issue 12, "mapcompiler accepts every environment a user would draw": the acceptance property
// suite on envgen's random environments, the named cases that were refused before, and the
// `--method paper` opt-out, which must still refuse what the default (auto) accepts.
//
// The property suite draws 100 environments per tier (wide and narrow, envgen.hpp) with suite
// seed 3: seed 1 is the tuning set and seed 7 the measuring set of docs/robustness.md, so this is
// a third, independent sample. Every environment is compiled in-process as `mapcompiler compile
// --grid 129 --edge-score box --point-profile linear` does (default method, verify on; one
// tabulation thread): the paper's construction, which is the last of compile's build stages, so
// that what it accepts the default (root, composed) accepts too; it is 2.3 × faster, and the
// default at 100 per tier would cost CI about 4 minutes more. The default itself is held to the
// same properties on the first 10 of each tier, and to accepting every one of them that the
// paper's construction accepts. For both,
//  - every accepted map must pass check_map with compile's own verification sampling (64 per
//    side, quadrature max(100, 3 × 64)), except the table-resolution metrics (see exempt());
//  - every refusal must be one line (a diffeomap::Error, never another exception); it counts as
//    an input refusal only when the environment's smallest feature distance is within the
//    compiler's clearance and the message blames the input (as samples/envgen/acceptance.cpp
//    classifies), else as a construction failure;
//  - accepted / (accepted + construction failures) must be ≥ 99 % (wide) and ≥ 95 % (narrow).
//
// One TEST_CASE per tier compiles all of its environments on two std::threads (one tabulation
// thread each) and asserts both the per-map properties and the tier's rate: the rate is a
// property of the whole tier, and chunked TEST_CASEs (which ctest runs as separate processes)
// could only assert it by compiling every environment a second time. Catch2 is not thread-safe:
// the workers only record outcomes, every assertion is made on the main thread afterwards.
//
// Under the sanitizer build (DIFFEOMAP_SANITIZE, DIFFEOMAP_TEST_SANITIZED here) only environments
// 1-5 of each tier run (1 with the default): instrumented at -O1 the compiler is about 20 times
// slower, and 15 per tier took 570 s (wide) and over 600 s (narrow, the timeout) on 2 shared
// cores; 5 per tier take about 300 s. The rate threshold is then relaxed to (count − 1) /
// count, i.e. one construction failure per tier is allowed: 99 % or 95 % of 5 would allow none,
// a stricter test than the full suite's.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../common/cli_run.hpp"
#include "../common/error_checks.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/mapcompiler/transformation.hpp"
#include "envgen/envgen.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
namespace fs = std::filesystem;
namespace mc = diffeomap::mapcompiler;

namespace {

constexpr std::uint64_t kSuiteSeed = 3;  // not 1 (tuning set) nor 7 (measuring set)
constexpr int kGrid = 129;               // table nodes on the longer side
constexpr int kVerifySamples = 64;       // the issue: check --samples 64 (compile verifies with the same)
constexpr int kWorkers = 2;              // environments compiled at once
#ifdef DIFFEOMAP_TEST_SANITIZED
constexpr int kPerTier = 5;
constexpr int kDefaultPerTier = 1;
constexpr int kFirstIndex = 1;  // wide-000 alone (three verification retries) took 268 s instrumented
constexpr bool kSanitized = true;
#else
constexpr int kPerTier = 100;
constexpr int kDefaultPerTier = 10;
constexpr int kFirstIndex = 0;
constexpr bool kSanitized = false;
#endif
// Phrases of the compiler's messages that blame the input (as samples/envgen/acceptance.cpp).
constexpr const char* kInputPhrases[] = {"less than the clearance", "disconnected"};

/// A fresh scratch directory under the test output.
fs::path scratch(const std::string& name) {
  const fs::path dir = diffeomap::test::output_dir() / "acceptance" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// What `mapcompiler compile --grid 129` does, on one tabulation thread.
mc::CompileOptions compile_options(mc::DecompositionMethod method = mc::DecompositionMethod::automatic,
                                   const mc::TransformOptions& transform = {}) {
  mc::CompileOptions o;
  o.method = method;
  o.transform = transform;
  o.tabulate.grid_n = kGrid;
  o.tabulate.threads = 1;
  o.verify = true;
  o.verify_samples = kVerifySamples;
  return o;
}

/// True for a metric a grid of kGrid nodes exempts. The table-resolution metrics (ids "3.*", the
/// tables against the exact maps, and "6.table", the resampling weights against area(F)) measure
/// how finely the tables resolve φ, which is a matter of the grid the user asks for, not of the
/// construction: compile's own verification (compile.cpp) skips them below 256 nodes and
/// only notes that the grid is too coarse. Everything else (containment, round trips, det Jφ,
/// Jφ against finite differences, continuity, coverage, identity on ∂Q) holds at any grid.
bool exempt(const mc::CheckMetric& m) {
  return kGrid < 256 && (m.id.rfind("3.", 0) == 0 || m.id == "6.table");
}

/// The contract metrics a compiled map fails (informational and exempt ones aside), one line
/// each; empty when it passes.
std::vector<std::string> contract_failures(const formats::DmapFile& map) {
  mc::CheckOptions co;
  co.samples_per_side = kVerifySamples;
  co.quadrature_n = std::max(100, 3 * kVerifySamples);  // as compile's verification
  const mc::CheckReport report = mc::check_map(map, co);
  std::vector<std::string> failed;
  for (const auto& m : report.metrics) {
    if (m.pass || m.informational || exempt(m)) continue;
    std::ostringstream s;
    s << m.id << " " << m.name << " = " << m.value << " (limit " << m.limit << "): " << m.detail;
    failed.push_back(s.str());
  }
  return failed;
}

/// The compiler's clearance for a region, km: TransformOptions::min_clearance × the diagonal of
/// the region's bounding box (as compile_environment measures it).
double compiler_clearance_km(const Ring& region) {
  return mc::TransformOptions{}.min_clearance * diffeomap::bounding_box(region).extent().norm();
}

/// One compilation of one environment.
struct Outcome {
  std::string name;
  int obstacles = 0;
  double min_gap_km = 0.0;            ///< envgen::min_feature_distance
  double clearance_km = 0.0;          ///< compiler_clearance_km
  bool accepted = false;
  std::string message;                ///< the refusal (refused only)
  bool clear_error = true;            ///< the refusal was a diffeomap::Error (not another exception)
  bool input = false;                 ///< an input refusal (see the file comment), else construction
  std::vector<std::string> failures;  ///< contract_failures (accepted only)
  double seconds = 0.0;               ///< write + load + compile (with its verification) + check, s
  double check_seconds = 0.0;         ///< the check alone, s
};

/// Writes the environment to `dir`, loads it as `mapcompiler compile` does, compiles and, when
/// accepted, checks it. Never throws for a refusal; safe to call from several threads.
Outcome compile_one(const envgen::Environment& env, const fs::path& dir,
                    mc::DecompositionMethod method = mc::DecompositionMethod::automatic,
                    const mc::TransformOptions& transform = {}) {
  const auto t0 = std::chrono::steady_clock::now();
  Outcome r;
  r.name = env.name;
  r.obstacles = static_cast<int>(env.obstacles.size());
  r.min_gap_km = env.min_gap_km;
  r.clearance_km = compiler_clearance_km(env.region);
  const fs::path file = dir / (env.name + ".geojson");
  {
    std::ofstream out(file, std::ios::binary);
    out << envgen::to_geojson(env);
  }
  formats::DmapFile map;
  try {
    map = mc::compile_environment(mc::load_environment(file.string()), compile_options(method, transform));
    r.accepted = true;
  } catch (const Error& e) {
    r.message = e.what();
  } catch (const std::exception& e) {
    r.message = std::string("internal error (not a diffeomap::Error): ") + e.what();
    r.clear_error = false;
  } catch (...) {
    r.message = "internal error: an exception that is not a std::exception";
    r.clear_error = false;
  }
  if (r.accepted) {
    const auto t1 = std::chrono::steady_clock::now();
    r.failures = contract_failures(map);
    r.check_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  } else if (r.min_gap_km <= r.clearance_km) {
    for (const char* phrase : kInputPhrases)
      if (r.message.find(phrase) != std::string::npos) r.input = true;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

/// The paper's construction: cell box scores, eq. 23's linear point profile (compile's last stage).
mc::TransformOptions paper_construction() {
  mc::TransformOptions paper;
  paper.point_profile = mc::PointProfile::linear;
  paper.edge_score = mc::EdgeScore::cell_box;
  return paper;
}

/// Compiles environments 0 .. count − 1 of the tier's suite on kWorkers threads with `transform`.
std::vector<Outcome> compile_tier(envgen::Tier tier, int count, const fs::path& dir,
                                  const mc::TransformOptions& transform) {
  std::vector<Outcome> outcomes(count);
  std::atomic<int> next{0};
  auto worker = [&]() {
    for (int i; (i = next++) < count;)
      outcomes[i] = compile_one(envgen::random_environment(tier, kSuiteSeed, kFirstIndex + i), dir,
                                mc::DecompositionMethod::automatic, transform);
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::min(kWorkers, count); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  return outcomes;
}

/// The property suite of one tier (see the file comment). @param percent the required rate
void check_tier(envgen::Tier tier, int percent) {
  const std::string tier_name = envgen::to_string(tier);
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Outcome> outcomes = compile_tier(tier, kPerTier, scratch(tier_name), paper_construction());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  int accepted = 0, input = 0, construction = 0;
  double slowest = 0.0, busy = 0.0, checking = 0.0;
  std::string slowest_name, refusals;
  for (const Outcome& o : outcomes) {
    if (o.seconds > slowest) slowest = o.seconds, slowest_name = o.name;
    busy += o.seconds;
    checking += o.check_seconds;
    INFO(o.name << " (" << o.obstacles << " obstacles, min feature distance " << o.min_gap_km
                << " km, compiler clearance " << o.clearance_km << " km)");
    if (o.accepted) {
      ++accepted;
      for (const auto& f : o.failures) FAIL_CHECK("accepted, but fails contract item " << f);
      continue;
    }
    (o.input ? input : construction)++;
    refusals += "\n  " + o.name + " [" + (o.input ? "input" : "construction") + "]: " + o.message;
    INFO("refused: " << o.message);
    CHECK(o.clear_error);                              // a refusal is a diffeomap::Error ...
    CHECK(o.message.find('\n') == std::string::npos);  // ... of one line
  }
  const int counted = accepted + construction;     // input refusals count neither way
  int allowed = (100 - percent) * counted / 100;   // accepted ≥ percent % of counted, exactly
  if (kSanitized) allowed = std::max(allowed, 1);  // ≥ (count − 1) / count on the small subset
  std::ostringstream counts, summary;
  counts << tier_name << ", suite seed " << kSuiteSeed << ", grid " << kGrid << ": " << accepted << "/"
         << outcomes.size() << " accepted (" << (counted ? 100.0 * accepted / counted : 0.0)
         << " % of those not refused for their input), " << construction << " construction failures (at most "
         << allowed << " allowed), " << input << " input refusals; " << wall << " s on " << kWorkers
         << " threads (" << busy << " s of work, " << checking << " s of it the check), slowest " << slowest_name
         << " " << slowest << " s";
  summary << counts.str() << (refusals.empty() ? std::string() : "; refusals:" + refusals);
  WARN(counts.str());  // the measurement, in the log whether it passes or not
  INFO(summary.str());
  CHECK(construction <= allowed);
}

/// Holds a named special case to acceptance at grid 129 and the contract check.
void check_accepted(const envgen::Environment& env) {
  const Outcome o = compile_one(env, scratch(env.name));
  INFO(env.name << ": " << o.message);
  REQUIRE(o.accepted);
  for (const auto& f : o.failures) FAIL_CHECK("fails contract item " << f);
}

// The environment that `--method paper` refuses and auto accepts (its "name" says where it is from).
const std::string kPaperRefuses = std::string(DIFFEOMAP_TEST_DATA) + "/env/paper_refuses_comb.geojson";

using test::quoted;

test::Run run_mapcompiler(const std::string& args, const fs::path& dir) {
  return test::run_captured(DIFFEOMAP_MAPCOMPILER, args, dir);
}

}  // namespace

// --------------------------------------------------------------------------- property suite

TEST_CASE("acceptance: wide tier, suite seed 3: the paper's construction (compile's last stage) accepts >= 99 % at "
          "grid 129, every accepted map passes check",
          "[acceptance]") {
  check_tier(envgen::Tier::wide, 99);
}

TEST_CASE("acceptance: narrow tier, suite seed 3: the paper's construction (compile's last stage) accepts >= 95 % "
          "at grid 129, every accepted map passes check",
          "[acceptance]") {
  check_tier(envgen::Tier::narrow, 95);
}

// --------------------------------------------------------------------------- named cases

// Both were refused before issue 12's work: the L's piece tree and the spiral's corridors.
TEST_CASE("acceptance: the default construction (root, composed) accepts the first environments of each tier "
          "(suite seed 3) that the paper's accepts, and its maps pass check",
          "[acceptance][edge_score]") {
  // The composed score takes the flattest attempts it can see, and a map of it that fails its
  // verification is built again (lower concentrations, linear profiles, capped, band, box, box
  // with linear points): what it accepts must still pass, and it must refuse nothing the paper's
  // construction accepts.
  for (envgen::Tier tier : {envgen::Tier::wide, envgen::Tier::narrow}) {
    const std::string name = std::string("default-") + envgen::to_string(tier);
    const std::vector<Outcome> by_default = compile_tier(tier, kDefaultPerTier, scratch(name), {});
    const std::vector<Outcome> by_paper =
        compile_tier(tier, kDefaultPerTier, scratch(name + "-paper"), paper_construction());
    for (std::size_t k = 0; k < by_default.size(); ++k) {
      const Outcome& o = by_default[k];
      INFO(o.name << ": " << o.message);
      if (by_paper[k].accepted) CHECK(o.accepted);
      for (const auto& f : o.failures) FAIL_CHECK(o.name << " fails contract item " << f);
    }
  }
}

namespace {
/// The methods of a `decompose --json` or `compile --json` report, in its order (obstacles, then bays).
std::vector<std::string> methods_of(const nlohmann::json& report) {
  std::vector<std::string> out;
  for (const auto& m : report.at("methods")) out.push_back(m.at("method").get<std::string>());
  return out;
}

/// How compile's notes name polygon `k` (obstacles, then bays) of `env`.
std::string note_label(const formats::Environment& env, std::size_t k) {
  if (k >= env.obstacles.size()) return "bay " + std::to_string(k - env.obstacles.size()) + " of the region";
  std::string label = "obstacle (feature ";
  const auto& features = env.obstacles[k].features;
  for (std::size_t i = 0; i < features.size(); ++i) label += (i ? ", " : "") + std::to_string(features[i]);
  return label + ")";
}

/// Whether compile's notes say its verification rebuilt the polygon labelled `label`.
bool rebuilt(const nlohmann::json& notes, const std::string& label) {
  for (const auto& n : notes) {
    const std::string text = n.get<std::string>();
    if (text.rfind(label + ": rebuilt alone", 0) == 0) return true;
  }
  return false;
}
}  // namespace

TEST_CASE("quick look: decompose shows what compile stores in METHODS, for the first 20 environments of each tier "
          "(suite seed 3)",
          "[acceptance][look]") {
  // Issue 36. Before compile, decompose predicts (BuildPurpose::decomposition_choice): the
  // prediction equals compile's choice for every polygon, except where compile's verification
  // rebuilt that polygon (its notes say so). After compile, decompose shows compile's own choice
  // for the same bytes (the choice cache), with no exception.
  const int per_tier = kSanitized ? 1 : 20;
  int polygons = 0, predicted_right = 0;
  for (envgen::Tier tier : {envgen::Tier::wide, envgen::Tier::narrow}) {
    const fs::path dir = scratch(std::string("look-") + envgen::to_string(tier));
    for (int i = 0; i < per_tier; ++i) {
      const envgen::Environment generated = envgen::random_environment(tier, kSuiteSeed, kFirstIndex + i);
      const fs::path file = dir / (generated.name + ".geojson");
      std::ofstream(file, std::ios::binary) << envgen::to_geojson(generated);
      INFO(file.string());
      const test::Run before = run_mapcompiler("decompose " + quoted(file) + " --json", dir);
      REQUIRE(before.code == 0);
      const test::Run compiled = run_mapcompiler(
          "compile " + quoted(file) + " -o " + quoted(dir / (generated.name + ".dmap")) + " --grid " +
              std::to_string(kGrid) + " --json -q",
          dir);
      if (compiled.code != 0) continue;  // a refusal: the acceptance cases judge those
      const test::Run after = run_mapcompiler("decompose " + quoted(file) + " --json", dir);
      REQUIRE(after.code == 0);
      const auto predicted = nlohmann::json::parse(before.out), stored = nlohmann::json::parse(compiled.out),
                 shown = nlohmann::json::parse(after.out);
      CHECK(predicted.at("choice") == "predicted");
      CHECK(shown.at("choice") == "compile cache");
      const std::vector<std::string> chose = methods_of(stored);
      CHECK(methods_of(shown) == chose);
      const std::vector<std::string> guess = methods_of(predicted);
      REQUIRE(guess.size() == chose.size());
      const formats::Environment env = mc::load_environment(file.string());
      for (std::size_t k = 0; k < chose.size(); ++k) {
        ++polygons;
        if (guess[k] == chose[k]) {
          ++predicted_right;
          continue;
        }
        INFO("polygon " << k << " (" << note_label(env, k) << "): predicted " << guess[k] << ", compiled "
                        << chose[k] << "; notes " << stored.at("notes").dump());
        CHECK(rebuilt(stored.at("notes"), note_label(env, k)));
      }
    }
  }
  WARN("decompose's prediction matched compile's METHODS for " << predicted_right << " of " << polygons
                                                              << " polygons");
  CHECK(polygons > 0);
}

TEST_CASE("acceptance: a deep rectangular bay, --edge-score composed concentrates its back collapse's profile "
          "and meets issue 20's target for every map on it",
          "[acceptance][edge_score]") {
  // Regression (issue 20): envgen's maps of bays only have a puncture estimate of 1, so their ratio
  // is cond(Jφ) p99 itself. A back collapse of a bay deeper than wide leaves, with the linear
  // profile, a band of shear along the rays that graze its sides all the way across the region
  // (p99 about 9 for samples/deep_bay.geojson); the concentrated profile keeps that shear next to
  // the bay.
  const formats::Environment env =
      mc::load_environment(std::string(DIFFEOMAP_SAMPLES_DIR) + "/deep_bay.geojson");
  mc::TransformOptions band, composed;
  band.point_profile = composed.point_profile = mc::PointProfile::root;
  band.edge_score = mc::EdgeScore::side_band;
  composed.edge_score = mc::EdgeScore::composed;
  const formats::DmapFile by_band = mc::compile_environment(env, compile_options(mc::DecompositionMethod::automatic, band));
  const formats::DmapFile by_composed =
      mc::compile_environment(env, compile_options(mc::DecompositionMethod::automatic, composed));
  for (const auto& f : contract_failures(by_composed)) FAIL_CHECK("composed map fails contract item " << f);
  const auto concentrated = [](const formats::DmapFile& m) {
    return std::count_if(m.steps.begin(), m.steps.end(), [](const auto& s) { return s.concentration > 0.0; });
  };
  CHECK(concentrated(by_band) == 0);  // the band keeps eq. 24
  CHECK(concentrated(by_composed) > 0);
  mc::CheckOptions co;
  co.samples_per_side = 90;
  const mc::ConditionReport band_report = mc::check_map(by_band, co).condition;
  const mc::ConditionReport composed_report = mc::check_map(by_composed, co).condition;
  INFO("cond p99: band " << band_report.measured.p99 << ", composed " << composed_report.measured.p99);
  CHECK(composed_report.estimate.p99 == Approx(1.0));  // bays only
  CHECK(composed_report.measured.p99 <= 4.0);          // issue 20: ratio <= 4 for every map
  CHECK(composed_report.measured.p99 <= 0.5 * band_report.measured.p99);
}

TEST_CASE("acceptance: samples/comb5 compiles by default within issue 20's target for every map (a lower "
          "concentration when 64 costs the round trip)",
          "[acceptance][edge_score]") {
  // Regression (issue 20): the comb's stacked concentrated layers (β = 64, and 16) cost φ⁻¹ its
  // round trip (2.backward), and with linear profiles the p99 ratio was 4.17; compile's stage
  // with concentrations at most 4 keeps the round trip and a ratio of about 1.6.
  const formats::Environment env = mc::load_environment(std::string(DIFFEOMAP_SAMPLES_DIR) + "/comb5.geojson");
  mc::CompileOptions options;  // compile's defaults, its verification included
  options.tabulate.grid_n = kGrid;
  options.tabulate.threads = 1;
  std::vector<std::string> notes;
  const formats::DmapFile map = mc::compile_environment(env, options, &notes);
  std::string noted;
  for (const auto& n : notes) noted += "note: " + n + "\n";
  INFO(noted);
  for (const auto& f : contract_failures(map)) FAIL_CHECK("comb5 fails contract item " << f);
  const auto concentrated = std::count_if(map.steps.begin(), map.steps.end(),
                                          [](const auto& s) { return s.concentration > 0.0; });
  CHECK(concentrated > 0);
  mc::CheckOptions co;
  co.samples_per_side = 90;
  const mc::ConditionReport report = mc::check_map(map, co).condition;
  INFO("cond p99 " << report.measured.p99 << ", estimate p99 " << report.estimate.p99);
  CHECK(report.measured.p99 <= 4.0 * report.estimate.p99);
}

TEST_CASE("acceptance: l-in-l compiles at grid 129 and passes check", "[acceptance]") {
  check_accepted(envgen::l_in_l());
}

TEST_CASE("acceptance: square-spiral (0.4 km corridors) compiles at grid 129 and passes check", "[acceptance]") {
  check_accepted(envgen::square_spiral(0.4));
}

// ------------------------------------------------------------------ --method paper still refuses

// A comb of envgen's wide tier (see the file's "name"): the paper's visibility cuts leave a piece
// 4.6e-5 km thin, below the compiler's clearance; auto falls back to the optimal decomposition.
TEST_CASE("acceptance: method paper refuses the comb (too thin), the default (auto) accepts it (library)",
          "[acceptance]") {
  const formats::Environment env = mc::load_environment(kPaperRefuses);
  const std::string paper = test::error_of(
      [&] { mc::compile_environment(env, compile_options(mc::DecompositionMethod::paper)); });
  test::check_message(paper, kPaperRefuses + ": ", {"obstacle (feature 1): piece", "is too thin"});

  formats::DmapFile map;
  const std::string automatic = test::error_of([&] { map = mc::compile_environment(env, compile_options()); });
  INFO("auto: " << automatic);
  REQUIRE(automatic.empty());
  for (const auto& f : contract_failures(map)) FAIL_CHECK("auto's map fails contract item " << f);
  REQUIRE(map.decompositions.size() == 1);
  CHECK_FALSE(map.decompositions[0].bay);
  CHECK(map.decompositions[0].method != "paper");
}

TEST_CASE("acceptance: mapcompiler compile --method paper refuses the comb, without --method it compiles (CLI)",
          "[acceptance][cli]") {
  const fs::path dir = scratch("paper_refuses_cli");
  fs::create_directories(dir / "out");
  const fs::path dmap = dir / "out" / "comb.dmap";

  const test::Run paper = run_mapcompiler(
      "compile " + quoted(kPaperRefuses) + " -o " + quoted(dmap) + " --grid 129 --method paper -q",
      dir);
  INFO("stderr (paper): " << paper.err);
  CHECK(paper.code == 1);
  CHECK(std::count(paper.err.begin(), paper.err.end(), '\n') == 1);
  CHECK_THAT(paper.err, StartsWith("mapcompiler: "));
  CHECK_THAT(paper.err, Contains("is too thin"));
  CHECK(fs::is_empty(dir / "out"));

  const test::Run automatic = run_mapcompiler(
      "compile " + quoted(kPaperRefuses) + " -o " + quoted(dmap) + " --grid 129 -q", dir);
  INFO("stderr (auto): " << automatic.err);
  REQUIRE(automatic.code == 0);
  REQUIRE(fs::exists(dmap));

  const test::Run inspect = run_mapcompiler("inspect " + quoted(dmap) + " --json", dir);
  INFO("stderr (inspect): " << inspect.err);
  REQUIRE(inspect.code == 0);
  const nlohmann::json j = nlohmann::json::parse(inspect.out);
  REQUIRE(j.contains("methods"));
  REQUIRE(j["methods"].is_array());
  bool other_than_paper = false;
  for (const auto& m : j["methods"])
    if (m.contains("obstacle") && m.value("method", std::string()) != "paper") other_than_paper = true;
  INFO("methods: " << j["methods"].dump());
  CHECK(other_than_paper);
}
