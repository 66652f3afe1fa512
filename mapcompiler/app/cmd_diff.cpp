// `mapcompiler diff A B -o FILE.png [--method-a M] [--method-b M] [--json]`: overlays two
// decompositions (two files, or one file under two methods) and prints how they differ.
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/render.hpp"
#include "diffeomap/mapcompiler/compile.hpp"

namespace diffeomap::app {
namespace {

struct DiffOptions {
  std::string a, b, output;
  std::string method = "auto";
  std::string method_a, method_b;
  bool json = false;
};

void run_diff(const DiffOptions& o) {
  const auto ma = mapcompiler::parse_method(o.method_a.empty() ? o.method : o.method_a);
  const auto mb = mapcompiler::parse_method(o.method_b.empty() ? o.method : o.method_b);
  const formats::Environment ea = mapcompiler::load_environment(o.a);
  const formats::Environment eb = mapcompiler::load_environment(o.b);
  const auto pa = mapcompiler::decompose_as_compiled(ea, ma);
  const auto pb = mapcompiler::decompose_as_compiled(eb, mb);
  const std::string la = o.a + " (" + mapcompiler::to_string(ma) + ")";
  const std::string lb = o.b + " (" + mapcompiler::to_string(mb) + ")";
  const auto d = mapcompiler::diff_partitions(ea, pa, eb, pb, o.output, la, lb);
  if (o.json) {
    nlohmann::json j = {{"a", {{"file", o.a}, {"method", mapcompiler::to_string(ma)}, {"cells", d.cells_a},
                               {"pieces", d.pieces_a}, {"hull_area", d.area_a}}},
                        {"b", {{"file", o.b}, {"method", mapcompiler::to_string(mb)}, {"cells", d.cells_b},
                               {"pieces", d.pieces_b}, {"hull_area", d.area_b}}},
                        {"common_cells", d.common_cells},
                        {"differing_area_a", d.differing_area},
                        {"differing_area_b", d.differing_area_b},
                        {"identical", d.common_cells == d.cells_a && d.common_cells == d.cells_b}};
    if (!o.output.empty()) j["picture"] = o.output;
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << "A: " << la << ": " << d.cells_a << " cells, " << d.pieces_a << " pieces, conv(Q) area " << d.area_a
            << "\n";
  std::cout << "B: " << lb << ": " << d.cells_b << " cells, " << d.pieces_b << " pieces, conv(Q) area " << d.area_b
            << "\n";
  std::cout << "common cells: " << d.common_cells << "; area of differing cells: " << d.differing_area << " in A ("
            << (d.area_a > 0 ? 100.0 * d.differing_area / d.area_a : 0.0) << "%), " << d.differing_area_b
            << " in B\n";
  if (!o.output.empty()) std::cout << "picture: " << o.output << "\n";
}

}  // namespace

void register_diff(CLI::App& app) {
  auto opts = std::make_shared<DiffOptions>();
  auto* cmd = app.add_subcommand("diff", "Overlay two decompositions (two files, or one file under two methods)");
  cmd->add_option("A", opts->a, "first environment file")->required();
  cmd->add_option("B", opts->b, "second environment file (may be the same file)")->required();
  cmd->add_option("-o,--output", opts->output, "FILE.png (or .svg) overlay picture; omit for numbers only");
  add_method_option(cmd, opts->method, "--method", "decomposition of both");
  add_method_option(cmd, opts->method_a, "--method-a", "decomposition of A (default: --method)");
  add_method_option(cmd, opts->method_b, "--method-b", "decomposition of B (default: --method)");
  cmd->add_flag("--json", opts->json, "print the summary as JSON");
  cmd->callback([opts] { run_diff(*opts); });
}

}  // namespace diffeomap::app
