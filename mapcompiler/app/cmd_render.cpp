// `mapcompiler render ENV|MAP.dmap -o FILE.svg|FILE.png [--layers ...] [--method M] [--show S]`: a
// picture of the decomposition and partition (Fig. 5 of the paper), or of a compiled map's φ
// (Fig. 6).
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"
#include "diffeomap/mapcompiler/look.hpp"
#include "diffeomap/mapcompiler/render.hpp"
#include "diffeomap/mapcompiler/render_map.hpp"

namespace diffeomap::app {
namespace {

struct RenderCmdOptions {
  std::string input;
  std::string output;
  std::string layers = "all";
  std::string method = "auto";
  std::string title;
  std::string show;  ///< "phi" or "decomposition"; empty: phi for a map, decomposition otherwise
  int width = 900;
  int height = 900;
  double cond_max = 100.0;
  bool width_set = false;
  bool height_set = false;
};

/// A compiled map like the paper's Fig. 6: F and conv(Q) \ K side by side, warped grid, points, cond(Jφ).
void render_phi(const RenderCmdOptions& o) {
  if (!mapcompiler::is_map_path(o.input)) throw Error(o.input + ": --show phi needs a compiled .dmap map");
  mapcompiler::MapRenderOptions mo;
  mo.layers = mapcompiler::parse_map_layers(o.layers);
  mo.width = o.width_set ? o.width : 1600;
  mo.height = o.height_set ? o.height : 800;
  mo.title = o.title;
  mo.cond_saturation = o.cond_max;
  const formats::DmapFile map = formats::read_dmap(o.input);
  mapcompiler::render_map(o.output, map, mo);
  std::cout << o.output << ": map drawn (" << map.steps.size() << " elementary maps)\n";
}

/// The decomposition and partition (Fig. 5) of an environment, or the one a map stores.
void render_decomposition(const RenderCmdOptions& o) {
  const unsigned layers = mapcompiler::parse_layers(o.layers);
  const auto method = mapcompiler::parse_method(o.method);
  const mapcompiler::Look look = mapcompiler::look_at(o.input, method);
  for (const auto& w : look.env.warnings) std::cerr << "warning: " << w << "\n";
  mapcompiler::RenderOptions ro;
  ro.width = o.width;
  ro.height = o.height;
  ro.layers = layers;
  // the file's name, not its path: an absolute path would fill the title and say where the
  // author's checkout was. A map and its environment get the same title, and so one picture.
  const std::string name = std::filesystem::path(look.source).filename().string();
  ro.title = o.title.empty() ? name + " (" + mapcompiler::to_string(method) + ")" : o.title;
  mapcompiler::render_partition(o.output, look.env, look.partition, ro);
  std::cout << o.output << ": " << look.partition.cells.size() << " cells drawn ("
            << mapcompiler::to_string(look.origin) << ")\n";
}

void run_render(const RenderCmdOptions& o) {
  if (o.width < 16 || o.height < 16 || o.width > 20000 || o.height > 20000)
    throw Error("--width/--height: between 16 and 20000 pixels");
  const std::string show = o.show.empty() ? (mapcompiler::is_map_path(o.input) ? "phi" : "decomposition") : o.show;
  if (show == "phi")
    render_phi(o);
  else
    render_decomposition(o);
}

}  // namespace

void register_render(CLI::App& app) {
  auto opts = std::make_shared<RenderCmdOptions>();
  auto* cmd = app.add_subcommand(
      "render", std::string("Draw the decomposition and partition of an environment, or a compiled map (SVG or\n"
                            "PNG). ") + kQuickLookHelp);
  cmd->add_option("ENV", opts->input,
                  "environment file (GeoJSON or WKT): decomposition and partition (Fig. 5); or a\n"
                  "compiled .dmap: F and conv(Q) \\ K side by side with the φ-warped grid, sampled\n"
                  "points and their images, and a cond(Jφ) heat map (Fig. 6), or with --show\n"
                  "decomposition the pieces and cells it stores (the picture of its environment)")
      ->required();
  cmd->add_option("--show", opts->show,
                  "decomposition (pieces and cells; the only picture of an environment) or phi (a\n"
                  "map's Fig. 6; the default for a .dmap)")
      ->check(CLI::IsMember({"decomposition", "phi"}));
  cmd->add_option("-o,--output", opts->output, "FILE.svg or FILE.png")->required();
  cmd->add_option("--layers", opts->layers,
                  "comma-separated. Environment: region, obstacles, pieces, cells, situations, legend, "
                  "scale, all, notext. Map (.dmap): warp, points, cond, text, all, notext (default all)");
  add_method_option(cmd, opts->method);
  cmd->add_option("--width", opts->width, "picture width in pixels (default 900; 1600 for a .dmap)")
      ->each([opts](const std::string&) { opts->width_set = true; });
  cmd->add_option("--height", opts->height, "picture height in pixels (default 900; 800 for a .dmap)")
      ->each([opts](const std::string&) { opts->height_set = true; });
  cmd->add_option("--title", opts->title, "title text (default: file and method)");
  cmd->add_option(
      "--cond-max", opts->cond_max,
      ".dmap: cond(Jphi) at which the heat map is darkest (log scale from 1; default 100)");
  cmd->callback([opts] { run_render(*opts); });
}

}  // namespace diffeomap::app
