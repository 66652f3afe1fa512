// `mapcompiler compile ENV -o OUT.dmap [--grid N]`: environment → φ tables → .dmap (atomically).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>
#include <unistd.h>

#include "commands.hpp"
#include "diffeomap/mapcompiler/look.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/compile.hpp"

namespace diffeomap::app {
namespace {

struct CompileCmd {
  std::string input, output, method = "auto", precision = "double", point_profile =
      mapcompiler::to_string(mapcompiler::TransformOptions{}.point_profile),
      edge_score = mapcompiler::to_string(mapcompiler::TransformOptions{}.edge_score);
  int grid = 512;
  int density = 0;
  int threads = 0;
  bool quiet = false;
  bool progress = false;
  bool json = false;
  bool no_verify = false;
};

/// Whether a compile's choice is what decompose shows for its bytes: that of --method auto with the
/// default construction (edge score, point profile) and the verification on.
bool remembers_choice(const mapcompiler::CompileOptions& co) {
  const mapcompiler::TransformOptions defaults;
  return co.method == mapcompiler::DecompositionMethod::automatic && co.verify &&
         co.transform.settings() == defaults.settings() && co.transform.min_clearance == defaults.min_clearance &&
         co.transform.min_corner_gap_deg == defaults.min_corner_gap_deg;
}

void run_compile(const CompileCmd& o) {
  if (o.grid < 3 || o.grid > 8192) throw Error("--grid: " + std::to_string(o.grid) + " is outside [3, 8192]");
  if (o.density < 0 || o.density > 8192) throw Error("--density: " + std::to_string(o.density) + " is outside [0, 8192]");
  const formats::Environment env = mapcompiler::load_environment(o.input);
  for (const auto& w : env.warnings) std::cerr << "warning: " << w << "\n";
  mapcompiler::CompileOptions co;
  co.method = mapcompiler::parse_method(o.method);
  co.transform.point_profile = mapcompiler::parse_point_profile(o.point_profile);
  co.transform.edge_score = mapcompiler::parse_edge_score(o.edge_score);
  co.tabulate.grid_n = o.grid;
  co.tabulate.density_n = o.density;
  co.verify = !o.no_verify;
  co.precision = o.precision == "float" ? formats::TablePrecision::float32 : formats::TablePrecision::float64;
  co.tabulate.threads = o.threads > 0 ? o.threads : mapcompiler::default_threads();
  auto line = std::make_shared<ProgressLine>(o.progress && !o.quiet);
  if (!o.quiet && (o.progress || ::isatty(2)))
    co.tabulate.progress = [line](const std::string& stage, double f) { line->report("compile", stage, f); };
  std::vector<std::string> notes;
  formats::DmapFile m;
  try {
    m = mapcompiler::compile_environment(env, co, &notes);
  } catch (const Error&) {
    line->finish();
    for (const auto& n : notes) std::cerr << "note: " << n << "\n";  // what was tried before giving up
    throw;
  }
  line->finish();
  for (const auto& n : notes) std::cerr << "note: " << n << "\n";
  const std::string bytes = formats::serialize_dmap(m);
  write_file_atomically(o.output, bytes);
  // decompose, render and diff show this choice for the same bytes from now on (look.hpp), when it
  // is the choice of compile's own construction, verified
  if (remembers_choice(co)) mapcompiler::remember_choice(m);
  int point = 0, edge = 0;
  for (const auto& s : m.steps) (formats::is_point_collapse(s.kind) ? point : edge)++;
  if (o.json) {
    nlohmann::json j;
    j["output"] = o.output;
    j["bytes"] = bytes.size();
    j["steps"] = m.steps.size();
    j["point_collapses"] = point;
    j["edge_collapses"] = edge;
    j["collapse_points"] = m.collapse_points.size();
    j["cells"] = m.cells.size();
    j["phi_grid"] = {m.phi.grid.size.x(), m.phi.grid.size.y()};
    j["phi_inv_grid"] = {m.phi_inv.grid.size.x(), m.phi_inv.grid.size.y()};
    j["resample_grid"] = {m.resample.grid.size.x(), m.resample.grid.size.y()};
    j["precision"] = formats::to_string(m.precision);
    j["seconds"] = m.stats.compile_seconds;
    j["methods"] = method_list(m);
    j["notes"] = notes;
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("%s: compiled %s\n", o.output.c_str(), o.input.c_str());
  std::printf("  elementary maps: %zu (%d edge collapses, %d point collapses), |K| = %zu\n", m.steps.size(), edge,
              point, m.collapse_points.size());
  std::printf("  grids: phi %dx%d, phi-inv %dx%d, resample %dx%d (%s)\n", m.phi.grid.size.x(), m.phi.grid.size.y(),
              m.phi_inv.grid.size.x(), m.phi_inv.grid.size.y(), m.resample.grid.size.x(), m.resample.grid.size.y(),
              formats::to_string(m.precision));
  std::printf("  decompositions: %s\n", method_summary(m).c_str());
  std::printf("  %zu bytes in %.3f s\n", bytes.size(), m.stats.compile_seconds);
}

}  // namespace

void register_compile(CLI::App& app) {
  auto o = std::make_shared<CompileCmd>();
  CLI::App* sub = app.add_subcommand(
      "compile",
      "Compile an environment into a .dmap transformation map: convex decomposition, the\n"
      "composition of elementary maps phi (F -> conv(Q) \\ K), the phi / phi-inv tables and the\n"
      "Lloyd resampling table. Progress goes to stderr; the output is written atomically.");
  sub->add_option("ENV", o->input, "environment file (.geojson, .json or .wkt)")->required()->check(CLI::ExistingFile);
  sub->add_option("-o,--output", o->output, "output .dmap file")->required();
  sub->add_option("--grid", o->grid, "table nodes on the longer side of the bounding box (default 512)");
  sub->add_option("--density", o->density, "resampling cells on the longer side (default grid/2)");
  add_method_option(sub, o->method);
  sub->add_option("--precision", o->precision,
                  "table storage: double (default) or float (coordinates as float displacements from\n"
                  "the grid nodes: about 2/3 of the file; refused, with the reason, when the float\n"
                  "tables would miss a table-accuracy item of the contract)")
      ->check(CLI::IsMember({"double", "float"}));
  sub->add_option("--point-profile", o->point_profile,
                  "radial profile of the point collapses: root (default; g = sqrt(r * linear g):\n"
                  "about half the cond(J) next to each obstacle) or linear (eq. 23, the paper's)")
      ->check(CLI::IsMember({"linear", "root"}));
  sub->add_option("--edge-score", o->edge_score,
                  "where the edge collapses' candidate cells are scored: composed (default; by the\n"
                  "p99 of cond(J) of the whole map built so far, at 14400 probes; each concave\n"
                  "obstacle is built from every root, also with band, and the lowest p99 kept; back\n"
                  "collapses also try concentrated profiles that keep their shear next to the piece:\n"
                  "with root, cond(J) p99 below the puncture estimate on a median map, against 4-5x\n"
                  "it with box and linear), box (a grid of the cell, the paper's local choice; compile\n"
                  "up to 2-3x faster) or band (also just outside the piece's sides, where a wedge's rays\n"
                  "run nearly parallel to a side). A map that fails its check is built again more\n"
                  "conservatively (composed with concentrations at most 64, 16, 4, then linear\n"
                  "profiles, capped, band, box, box with linear points), with a note")
      ->check(CLI::IsMember({"box", "band", "composed"}));
  sub->add_option("--threads", o->threads, "worker threads (default: hardware, at most 8)");
  sub->add_flag("-q,--quiet", o->quiet, "no progress on stderr");
  sub->add_flag("--progress", o->progress, "draw progress on stderr even when it is not a terminal");
  sub->add_flag("--json", o->json, "print the summary as JSON");
  sub->add_flag("--no-verify", o->no_verify,
                "skip the built-in contract check of the result (by default a map that fails any\n"
                "contract metric is rejected and not written)");
  sub->callback([o]() { run_compile(*o); });
}

}  // namespace diffeomap::app
