// `mapcompiler inspect OUT.dmap [--json]`: header, sections, cells and Situations, maps, grids.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/runtime/map.hpp"
#include "diffeomap/text.hpp"

namespace diffeomap::app {
namespace {

struct InspectCmd {
  std::string input;
  bool json = false;
};

nlohmann::json ring_json(const Ring& r) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : r) a.push_back({p.x(), p.y()});
  return a;
}

std::size_t count_flag(const std::vector<std::uint8_t>& flags, std::uint8_t bit) {
  std::size_t n = 0;
  for (auto f : flags) n += (f & bit) ? 1 : 0;
  return n;
}

namespace nf = formats::node_flags;

/// The whole file, for the section table and the parser.
std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Cells per Situation number (0: no piece).
std::map<int, int> situation_counts(const formats::DmapFile& m) {
  std::map<int, int> situations;
  for (const auto& c : m.cells) situations[c.situation]++;
  return situations;
}

double weight_sum(const formats::ResampleTable& r) {
  double w = 0;
  for (double x : r.weight) w += x;
  return w;
}

nlohmann::json grid_json(const formats::GridSpec& g) {
  return nlohmann::json{{"origin", {g.origin.x(), g.origin.y()}},
                        {"spacing", {g.spacing.x(), g.spacing.y()}},
                        {"size", {g.size.x(), g.size.y()}}};
}

nlohmann::json cells_json(const formats::DmapFile& m) {
  nlohmann::json cells = nlohmann::json::array();
  for (const auto& c : m.cells) {
    nlohmann::json cell;  // an object: its keys print sorted, whatever the order here
    cell["ring"] = ring_json(c.ring);
    cell["situation"] = c.situation;
    cell["common_edges"] = c.common_edges;
    cell["bay"] = c.bay;
    cell["polygon"] = c.polygon;
    cell["piece"] = c.piece;
    cells.push_back(std::move(cell));
  }
  return cells;
}

nlohmann::json steps_json(const formats::DmapFile& m) {
  nlohmann::json steps = nlohmann::json::array();
  for (const auto& s : m.steps) {
    nlohmann::json e = {{"kind", formats::to_string(s.kind)},
                        {"centre", {s.centre.x(), s.centre.y()}},
                        {"cell", ring_json(s.cell)},
                        {"piece", ring_json(s.piece)},
                        {"obstacle", s.obstacle},
                        {"bay", s.bay},
                        {"piece_index", s.piece_index},
                        {"situation", s.situation}};
    if (s.kind == formats::StepKind::edge_parallel) e["direction"] = {s.direction.x(), s.direction.y()};
    if (s.kind == formats::StepKind::edge_back) e["concentration"] = s.concentration;
    if (s.kind == formats::StepKind::point_collapse_root) e["root_core_fraction"] = s.root_core_fraction;
    steps.push_back(e);
  }
  return steps;
}

/// Everything `inspect --json` prints.
nlohmann::json inspect_json(const std::string& path, const std::string& bytes,
                            const std::vector<formats::DmapSection>& sections, const formats::DmapFile& m) {
  nlohmann::json j;
  j["file"] = path;
  j["bytes"] = bytes.size();
  j["format_version"] = m.version;
  j["units"] = formats::to_string(m.units);
  if (m.geo) j["crs"] = crs_json(*m.geo);
  j["precision"] = formats::to_string(m.precision);
  j["source"] = m.source;
  j["generator"] = m.generator;
  j["methods"] = method_list(m);
  j["sections"] = nlohmann::json::array();
  for (const auto& s : sections) {
    j["sections"].push_back({{"tag", s.tag},
                             {"offset", s.offset},
                             {"size", s.size},
                             {"crc32", printf_string("%08x", s.crc32)}});
  }
  j["stats"] = {{"diameter", m.stats.diameter},       {"area_region", m.stats.area_region},
                {"area_free", m.stats.area_free},     {"area_hull", m.stats.area_hull},
                {"compile_seconds", m.stats.compile_seconds}, {"grid_n", m.stats.grid_n}};
  j["region"] = ring_json(m.region);
  j["hull"] = ring_json(m.hull);
  j["obstacles"] = nlohmann::json::array();
  for (const auto& r : m.obstacles) j["obstacles"].push_back(ring_json(r));
  j["bays"] = nlohmann::json::array();
  for (const auto& r : m.bays) j["bays"].push_back(ring_json(r));
  j["collapse_points"] = ring_json(m.collapse_points);
  j["cells"] = cells_json(m);
  j["situation_counts"] = nlohmann::json::object();
  for (const auto& [s, n] : situation_counts(m)) j["situation_counts"][std::to_string(s)] = n;
  j["steps"] = steps_json(m);
  j["phi"] = grid_json(m.phi.grid);
  j["phi"]["free_nodes"] = count_flag(m.phi.flags, nf::kFree);
  j["phi"]["obstacle_nodes"] = count_flag(m.phi.flags, nf::kObstacle);
  j["phi"]["straddle_cells"] = count_flag(m.phi.flags, nf::kStraddle);
  j["phi_inv"] = grid_json(m.phi_inv.grid);
  j["phi_inv"]["free_nodes"] = count_flag(m.phi_inv.flags, nf::kFree);
  j["phi_inv"]["collapse_nodes"] = count_flag(m.phi_inv.flags, nf::kCollapse);
  j["phi_inv"]["straddle_cells"] = count_flag(m.phi_inv.flags, nf::kStraddle);
  j["resample"] = grid_json(m.resample.grid);
  j["resample"]["weight_sum"] = weight_sum(m.resample);
  return j;
}

/// The header, sections and geometry summary of the text report.
void print_header(const std::string& path, const std::string& bytes, const std::vector<formats::DmapSection>& sections,
                  const formats::DmapFile& m) {
  const char* u = formats::to_string(m.units);
  std::printf("%s: .dmap format version %u, %zu bytes, units %s, %s tables\n", path.c_str(), m.version,
              bytes.size(), u, formats::to_string(m.precision));
  std::printf("  source %s, generator %s, compiled in %.3f s at --grid %d\n", m.source.c_str(), m.generator.c_str(),
              m.stats.compile_seconds, m.stats.grid_n);
  if (m.geo)
    std::printf("  geographic: WGS84 lon/lat in a local %s frame centred on %s (lengths in m)\n",
                formats::to_string(m.geo->projection()), formats::format_lonlat(m.geo->origin()).c_str());
  std::printf("  sections:\n");
  for (const auto& s : sections)
    std::printf("    %-8s offset %10llu  size %10llu  crc32 %08x  ok\n", s.tag.c_str(),
                static_cast<unsigned long long>(s.offset), static_cast<unsigned long long>(s.size), s.crc32);
  std::printf("  region: %zu vertices, area %.6g %s^2; conv(Q) area %.6g; diam %.6g %s\n", m.region.size(),
              m.stats.area_region, u, m.stats.area_hull, m.stats.diameter, u);
  std::printf("  obstacles: %zu, bays: %zu, free area %.6g %s^2\n", m.obstacles.size(), m.bays.size(),
              m.stats.area_free, u);
}

/// The partition cells with their Situations, and the decomposition methods.
void print_cells(const formats::DmapFile& m) {
  std::printf("  partition cells: %zu (", m.cells.size());
  bool first = true;
  for (const auto& [s, n] : situation_counts(m)) {
    std::printf("%s%d %s", first ? "" : ", ", n, s == 0 ? "empty" : ("Situation " + std::to_string(s)).c_str());
    first = false;
  }
  std::printf(")\n");
  for (std::size_t i = 0; i < m.cells.size(); ++i) {
    const auto& c = m.cells[i];
    if (c.polygon < 0) continue;
    std::printf("    cell %3zu: %s %d piece %d, Situation %d (%d common edges), %zu vertices\n", i,
                c.bay ? "bay" : "obstacle", c.polygon, c.piece, c.situation, c.common_edges, c.ring.size());
  }
  std::printf("  decompositions: %s\n", m.decompositions.empty() ? "not recorded (file written before METHODS)"
                                                                  : method_summary(m).c_str());
}

/// The elementary maps in order, and the collapse points.
void print_steps(const formats::DmapFile& m) {
  std::printf("  elementary maps (applied in this order): %zu\n", m.steps.size());
  for (std::size_t i = 0; i < m.steps.size(); ++i) {
    const auto& s = m.steps[i];
    std::printf("    %3zu: %-8s %s %d piece %d, centre (%.6g, %.6g), cell %zu vertices, Situation %d", i,
                formats::to_string(s.kind), s.bay >= 0 ? "bay" : "obstacle", s.bay >= 0 ? s.bay : s.obstacle,
                s.piece_index, s.centre.x(), s.centre.y(), s.cell.size(), s.situation);
    if (s.concentration > 0.0) std::printf(", concentration %g", s.concentration);
    if (s.kind == formats::StepKind::point_collapse_root) std::printf(", root core %g", s.root_core_fraction);
    std::printf("\n");
  }
  std::printf("  collapse points K: %zu\n", m.collapse_points.size());
  for (const auto& k : m.collapse_points) std::printf("    (%.9g, %.9g)\n", k.x(), k.y());
}

/// The three tables' grids and flag counts, and the share of cells the runtime's lookup evaluates
/// exactly (after its re-qualification at load: what `query`, `check` and embedders get).
void print_tables(const formats::DmapFile& m, const runtime::Map& lookup) {
  std::printf("  phi grid:     %d x %d nodes, spacing %.6g x %.6g; %zu free, %zu obstacle nodes; %zu straddle cells\n",
              m.phi.grid.size.x(), m.phi.grid.size.y(), m.phi.grid.spacing.x(), m.phi.grid.spacing.y(),
              count_flag(m.phi.flags, nf::kFree), count_flag(m.phi.flags, nf::kObstacle),
              count_flag(m.phi.flags, nf::kStraddle));
  std::printf("  phi-inv grid: %d x %d nodes, spacing %.6g x %.6g; %zu free, %zu near K; %zu straddle cells\n",
              m.phi_inv.grid.size.x(), m.phi_inv.grid.size.y(), m.phi_inv.grid.spacing.x(),
              m.phi_inv.grid.spacing.y(), count_flag(m.phi_inv.flags, nf::kFree),
              count_flag(m.phi_inv.flags, nf::kCollapse), count_flag(m.phi_inv.flags, nf::kStraddle));
  std::printf("  runtime lookup: %.2f %% of phi cells and %.2f %% of phi-inv cells evaluated exactly\n",
              100.0 * lookup.exact_cell_fraction(), 100.0 * lookup.exact_inverse_cell_fraction());
  std::printf("  resampling table: %d x %d cells, weights sum %.6g (area(F) %.6g)\n", m.resample.grid.size.x(),
              m.resample.grid.size.y(), weight_sum(m.resample), m.stats.area_free);
}

void run_inspect(const InspectCmd& o) {
  const std::string bytes = read_bytes(o.input);
  const std::vector<formats::DmapSection> sections = formats::dmap_sections(bytes, o.input);
  const formats::DmapFile m = formats::parse_dmap(bytes, o.input);
  const runtime::Map lookup(m, o.input);
  if (o.json) {
    nlohmann::json j = inspect_json(o.input, bytes, sections, m);
    j["phi"]["exact_cell_fraction"] = lookup.exact_cell_fraction();
    j["phi_inv"]["exact_cell_fraction"] = lookup.exact_inverse_cell_fraction();
    std::cout << j.dump(2) << "\n";
    return;
  }
  print_header(o.input, bytes, sections, m);
  print_cells(m);
  print_steps(m);
  print_tables(m, lookup);
}

}  // namespace

void register_inspect(CLI::App& app) {
  auto o = std::make_shared<InspectCmd>();
  CLI::App* sub = app.add_subcommand(
      "inspect",
      "Print a .dmap file's header, section table with checksums, partition cells with their\n"
      "Situation (Prop. 7), the elementary maps, the collapse points K, grids and sizes.\n"
      "Validates every checksum on the way.");
  sub->add_option("DMAP", o->input, "compiled map (.dmap)")->required()->check(CLI::ExistingFile);
  sub->add_flag("--json", o->json, "print everything as JSON");
  sub->callback([o]() { run_inspect(*o); });
}

}  // namespace diffeomap::app
