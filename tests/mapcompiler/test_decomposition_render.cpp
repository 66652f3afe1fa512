// Pictures of the partition: golden PNGs of the samples (font-free layers, pixel tolerance),
// SVG output, atomic writes, and the `decompose --json` / `diff` command lines.
#include <array>
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "../common/cli_run.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/mapcompiler/partition.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/render.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;
using namespace diffeomap::mapcompiler;
namespace fs = std::filesystem;
using diffeomap::test::quoted;

namespace {

/// This test case's output folder (pictures and their diffs).
std::string out_dir() { return diffeomap::test::output_dir().string(); }
const std::string kGolden = std::string(DIFFEOMAP_TESTS_DIR) + "/golden";

std::string sample(const std::string& name) { return std::string(DIFFEOMAP_SAMPLES_DIR) + "/" + name; }

/// Renders a sample with the font-free layers at 400 x 400 (what the golden files hold).
std::string render_sample(const std::string& name, DecompositionMethod method, const std::string& out) {
  const auto env = load_environment(sample(name + ".geojson"));
  const auto part = decompose(env, method);
  RenderOptions o;
  o.width = o.height = 400;
  o.layers = layer_no_text;
  render_partition(out, env, part, o);
  return out;
}

std::string run(const std::string& cmd) {
  std::array<char, 4096> buf{};
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> p(popen(cmd.c_str(), "r"), pclose);
  REQUIRE(p);
  while (std::fgets(buf.data(), buf.size(), p.get())) out += buf.data();
  return out;
}

}  // namespace

TEST_CASE("render: samples match the golden pictures", "[render]") {
  fs::create_directories(out_dir());
  for (const std::string name : {"scenario1", "scenario2"}) {
    const std::string golden = kGolden + "/decomposition_" + name + ".png";
    const std::string got = render_sample(name, DecompositionMethod::paper, out_dir() + "/" + name + ".png");
    if (std::getenv("DIFFEOMAP_UPDATE_GOLDEN")) fs::copy_file(got, golden, fs::copy_options::overwrite_existing);
    INFO("golden " << golden << ", rendered " << got);
    REQUIRE(fs::exists(golden));
    const std::string diff = out_dir() + "/" + name + "-diff.png";
    const ImageDiff d = compare_png(got, golden, 24, diff);
    INFO("differing pixels " << d.differing_fraction * 100 << "%, diff picture written to " << diff);
    REQUIRE(d.same_size);
    // tolerance: anti-aliasing and rasteriser versions, not a different partition (a changed
    // Situation tint alone differs by more than 24/255 over a whole cell)
    CHECK(d.differing_fraction <= 0.003);
    if (d.differing_fraction <= 0.003) fs::remove(diff);
  }
}

TEST_CASE("render: the golden comparison notices a different partition", "[render]") {
  fs::create_directories(out_dir());
  // a picture of scenario 1 against the golden picture of scenario 2 must fail the comparison
  const std::string got = render_sample("scenario1", DecompositionMethod::paper, out_dir() + "/s1-vs-s2.png");
  const ImageDiff d = compare_png(got, kGolden + "/decomposition_scenario2.png", 24, "");
  REQUIRE(d.same_size);
  CHECK(d.differing_fraction > 0.02);
}

TEST_CASE("render: SVG output, layers, atomic writes", "[render]") {
  fs::create_directories(out_dir());
  const auto env = load_environment(sample("scenario2.geojson"));
  const auto part = decompose(env, DecompositionMethod::paper);
  RenderOptions o;
  o.layers = layer_all;
  const std::string svg = out_dir() + "/scenario2.svg";
  render_partition(svg, env, part, o);
  std::ifstream in(svg);
  std::string head((std::istreambuf_iterator<char>(in)), {});
  CHECK(head.find("<svg") != std::string::npos);
  CHECK(parse_layers("region,obstacles") == (layer_region | layer_obstacles));
  CHECK(parse_layers("all") == layer_all);
  CHECK_THROWS_AS(parse_layers("grid"), diffeomap::Error);
  CHECK_THROWS_AS(render_partition(out_dir() + "/x.jpg", env, part, o), diffeomap::Error);
  const std::string missing = out_dir() + "/no-such-dir/x.png";
  CHECK_THROWS_AS(render_partition(missing, env, part, o), diffeomap::Error);
  CHECK(!fs::exists(missing));
  for (const auto& e : fs::directory_iterator(out_dir())) CHECK(e.path().string().find(".tmp") == std::string::npos);
}

TEST_CASE("diff_partitions: identical and different decompositions", "[render]") {
  const auto env = load_environment(sample("scenario2.geojson"));
  const auto a = decompose(env, DecompositionMethod::paper);
  const auto same = diff_partitions(env, a, env, a, "", "a", "a");
  CHECK(same.common_cells == same.cells_a);
  CHECK(same.differing_area == 0.0);
  const auto env1 = load_environment(sample("scenario1.geojson"));
  const auto b = decompose(env1, DecompositionMethod::paper);
  fs::create_directories(out_dir());
  const auto d = diff_partitions(env, a, env1, b, out_dir() + "/diff-s2-s1.png", "s2", "s1");
  CHECK(d.differing_area > 0.0);
  CHECK(d.differing_area == Approx(100.0));  // no cell in common
  CHECK(fs::exists(out_dir() + "/diff-s2-s1.png"));
}

#ifdef DIFFEOMAP_MAPCOMPILER
TEST_CASE("mapcompiler decompose --json: rings open and counter-clockwise, cells hold at most one piece", "[render]") {
  for (const std::string name : {"scenario1", "scenario2"}) {
    const auto j = nlohmann::json::parse(run(quoted(DIFFEOMAP_MAPCOMPILER) + " decompose " +
                                             quoted(sample(name + ".geojson")) + " --json"));
    auto ccw_open = [](const nlohmann::json& ring) {
      double a = 0;
      const std::size_t n = ring.size();
      for (std::size_t i = 0; i < n; ++i)
        a += ring[i][0].get<double>() * ring[(i + 1) % n][1].get<double>() -
             ring[(i + 1) % n][0].get<double>() * ring[i][1].get<double>();
      return n >= 3 && a > 0 && ring.front() != ring.back();
    };
    CHECK(ccw_open(j["region"]["ring"]));
    for (const auto& o : j["obstacles"]) {
      CHECK(ccw_open(o["ring"]));
      for (const auto& p : o["pieces"]) CHECK(ccw_open(p));
    }
    double area = 0;
    for (const auto& c : j["cells"]) {
      CHECK(ccw_open(c["ring"]));
      const int s = c["situation"];
      CHECK((c["piece"].is_null() == (s == 0) || c.contains("bay_piece")));
      if (!c["piece"].is_null()) CHECK(c["piece"].size() == 2);
      const auto& r = c["ring"];
      for (std::size_t i = 0; i < r.size(); ++i)
        area += 0.5 * (r[i][0].get<double>() * r[(i + 1) % r.size()][1].get<double>() -
                       r[(i + 1) % r.size()][0].get<double>() * r[i][1].get<double>());
    }
    CHECK(area == Approx(100.0).epsilon(1e-12));
    CHECK(j["stats"]["cells"] == j["cells"].size());
  }
}

TEST_CASE("mapcompiler diff and render: exit codes and no partial files", "[render]") {
  fs::create_directories(out_dir());
  const std::string tool = quoted(DIFFEOMAP_MAPCOMPILER);
  const std::string s2 = quoted(sample("scenario2.geojson"));
  const std::string png = quoted(out_dir() + "/cli.png");
  const auto j = nlohmann::json::parse(run(tool + " diff " + s2 + " " + s2 + " --method-a paper --method-b approx --json"));
  CHECK(j["a"]["method"] == "paper");
  CHECK(j["b"]["method"] == "approx");
  CHECK(j["common_cells"].get<int>() <= j["a"]["cells"].get<int>());
  CHECK(std::system((tool + " render " + s2 + " -o " + png + " > /dev/null").c_str()) == 0);
  CHECK(fs::exists(out_dir() + "/cli.png"));
  CHECK(std::system(
            (tool + " render " + s2 + " -o " + png + " --layers nonsense 2> /dev/null").c_str()) !=
        0);
  CHECK(std::system((tool + " decompose /nonexistent.geojson 2> /dev/null").c_str()) != 0);
}
#endif
