// `mapcompiler diff A B [-o FILE.png] [--method-a M] [--method-b M] [--json]`: compares two
// decompositions (two environments, two compiled maps, an environment and its map, or one file
// under two methods). Exit 0 when they are the same, 1 when they differ, 2 on an error, as
// diff(1) does, so that a test suite can call it.
#include <iostream>
#include <sstream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"
#include "diffeomap/mapcompiler/look.hpp"
#include "diffeomap/mapcompiler/render.hpp"

namespace diffeomap::app {
namespace {

/// Exit status of diff: the decompositions are the same, they differ, or diff could not tell.
enum DiffStatus : int { kSame = 0, kDiffer = 1, kTrouble = 2 };

struct DiffOptions {
  std::string a, b, output;
  std::string method = "auto";
  std::string method_a, method_b;
  bool json = false;
};

/// "A.geojson (auto, predicted)", "A.dmap (map)", "A.geojson (paper)".
std::string label(const std::string& path, mapcompiler::DecompositionMethod method, const mapcompiler::Look& look) {
  if (look.origin == mapcompiler::LookOrigin::compiled_map) return path + " (map)";
  if (look.origin == mapcompiler::LookOrigin::named_method) return path + " (" + mapcompiler::to_string(method) + ")";
  return path + " (" + mapcompiler::to_string(method) + ", " + mapcompiler::to_string(look.origin) + ")";
}

nlohmann::json side_json(const std::string& path, const mapcompiler::Look& look, int cells, int pieces, double area) {
  return {{"file", path}, {"choice", mapcompiler::to_string(look.origin)}, {"cells", cells}, {"pieces", pieces},
          {"hull_area", area}};
}

/// The one-line summary: "same decomposition: ..." or "differ: ...".
std::string summary_line(const mapcompiler::PartitionDiff& d) {
  std::ostringstream s;
  s << (d.identical() ? "same decomposition: " : "differ: ") << d.pieces_added << " piece(s) added, "
    << d.pieces_removed << " removed, " << d.polygons_changed << " polygon(s) changed; " << d.common_cells
    << " common cell(s) of " << d.cells_a << " (A) and " << d.cells_b << " (B)";
  if (!d.identical()) s << ", differing cell area " << d.differing_area << " in A, " << d.differing_area_b << " in B";
  return s.str();
}

int run_diff(const DiffOptions& o) {
  const auto ma = mapcompiler::parse_method(o.method_a.empty() ? o.method : o.method_a);
  const auto mb = mapcompiler::parse_method(o.method_b.empty() ? o.method : o.method_b);
  const mapcompiler::Look a = mapcompiler::look_at(o.a, ma);
  const mapcompiler::Look b = mapcompiler::look_at(o.b, mb);
  for (const auto* look : {&a, &b})
    for (const auto& w : look->env.warnings) std::cerr << "warning: " << w << "\n";
  const std::string la = label(o.a, ma, a), lb = label(o.b, mb, b);
  const auto d = mapcompiler::diff_partitions(a.env, a.partition, b.env, b.partition, o.output, la, lb);
  if (o.json) {
    nlohmann::json j = {{"a", side_json(o.a, a, d.cells_a, d.pieces_a, d.area_a)},
                        {"b", side_json(o.b, b, d.cells_b, d.pieces_b, d.area_b)},
                        {"pieces_added", d.pieces_added},
                        {"pieces_removed", d.pieces_removed},
                        {"polygons_changed", d.polygons_changed},
                        {"common_cells", d.common_cells},
                        {"differing_area_a", d.differing_area},
                        {"differing_area_b", d.differing_area_b},
                        {"identical", d.identical()},
                        {"summary", summary_line(d)}};
    j["a"]["method"] = a.origin == mapcompiler::LookOrigin::compiled_map ? "map" : mapcompiler::to_string(ma);
    j["b"]["method"] = b.origin == mapcompiler::LookOrigin::compiled_map ? "map" : mapcompiler::to_string(mb);
    if (!o.output.empty()) j["picture"] = o.output;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "A: " << la << "\nB: " << lb << "\n" << summary_line(d) << "\n";
    if (!o.output.empty()) std::cout << "picture: " << o.output << "\n";
  }
  return d.identical() ? kSame : kDiffer;
}

}  // namespace

void register_diff(CLI::App& app) {
  auto opts = std::make_shared<DiffOptions>();
  auto* cmd = app.add_subcommand(
      "diff",
      "Compare two decompositions: two environments, two compiled maps (their own pieces and cells),\n"
      "an environment and a map, or one file under two methods. Prints one summary line (pieces\n"
      "added, removed, polygons changed, common cells); --json for the detail, -o for a picture.\n"
      "Exit status: 0 the same, 1 they differ, 2 an error (as diff(1)).");
  cmd->add_option("A", opts->a, "first environment file or .dmap")->required();
  cmd->add_option("B", opts->b, "second environment file or .dmap (may be the same file)")->required();
  cmd->add_option("-o,--output", opts->output, "FILE.png (or .svg) overlay picture; omit for numbers only");
  add_method_option(cmd, opts->method, "--method", "decomposition of both environments");
  add_method_option(cmd, opts->method_a, "--method-a", "decomposition of A (default: --method)");
  add_method_option(cmd, opts->method_b, "--method-b", "decomposition of B (default: --method)");
  cmd->add_flag("--json", opts->json, "print the summary as JSON");
  cmd->callback([opts] {
    int status = kTrouble;
    try {
      status = run_diff(*opts);
    } catch (const Error& e) {
      end_progress_line();
      std::cerr << "mapcompiler: " << e.what() << "\n";
    } catch (const std::exception& e) {  // never taken for a difference: exit 2 all the same
      end_progress_line();
      std::cerr << "mapcompiler: internal error: " << e.what() << "\n";
    }
    if (status != kSame) throw ExitStatus{status};
  });
}

}  // namespace diffeomap::app
