// `mapcompiler decompose ENV|MAP.dmap [--json] [--method auto|paper|optimal|approx|triangulation]`:
// convex pieces of every obstacle and bay, the global partition into convex cells, and their
// Situations, as compile builds them (look.hpp).
#include <algorithm>
#include <chrono>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"
#include "diffeomap/mapcompiler/look.hpp"

namespace diffeomap::app {
namespace {

struct DecomposeOptions {
  std::string input;
  std::string method = "auto";
  bool json = false;
};

nlohmann::json ring_json(const Ring& r) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : r) a.push_back({p.x(), p.y()});
  return a;
}

nlohmann::json segment_json(const Segment2& s) {
  return nlohmann::json::array({{s.a.x(), s.a.y()}, {s.b.x(), s.b.y()}});
}

nlohmann::json decomposition_json(const Ring& ring, const mapcompiler::PolygonDecomposition& d) {
  nlohmann::json o;
  o["ring"] = ring_json(ring);
  o["pieces"] = nlohmann::json::array();
  for (const auto& p : d.pieces) o["pieces"].push_back(ring_json(p));
  o["decomposing_lines"] = nlohmann::json::array();
  for (const auto& s : d.decomposing_lines) o["decomposing_lines"].push_back(segment_json(s));
  o["method"] = mapcompiler::to_string(d.method);
  o["steiner_points"] = d.steiner_points;
  if (d.fallback) o["fallback"] = true;
  return o;
}

/// Counts and shape measures over every piece of a partition.
struct PieceSummary {
  int pieces = 0, bay_pieces = 0, steiner = 0, fallbacks = 0;
  double min_angle = 180.0, worst_aspect = 0.0;  ///< degrees; diameter / width
  std::map<int, int> situations;                 ///< cells per Situation number (0: no piece)
  bool any_piece() const { return pieces + bay_pieces > 0; }
};

PieceSummary summarise(const mapcompiler::Partition& part) {
  PieceSummary s;
  auto measure = [&](const mapcompiler::PolygonDecomposition& d) {
    s.steiner += d.steiner_points;
    s.fallbacks += d.fallback ? 1 : 0;
    for (const auto& p : d.pieces) {
      const auto q = mapcompiler::piece_quality(p);
      s.min_angle = std::min(s.min_angle, q.min_angle_deg);
      s.worst_aspect = std::max(s.worst_aspect, q.aspect_ratio);
    }
  };
  for (const auto& d : part.obstacles) {
    s.pieces += static_cast<int>(d.pieces.size());
    measure(d);
  }
  for (const auto& d : part.bay_pieces) {
    s.bay_pieces += static_cast<int>(d.pieces.size());
    measure(d);
  }
  for (const auto& c : part.cells) ++s.situations[mapcompiler::situation_number(c.situation)];
  return s;
}

nlohmann::json cell_json(const mapcompiler::Cell& c) {
  nlohmann::json cj;
  cj["ring"] = ring_json(c.ring);
  if (c.piece && !c.piece->bay) {
    cj["piece"] = {c.piece->polygon, c.piece->piece};
  } else {
    cj["piece"] = nullptr;
  }
  if (c.piece && c.piece->bay) cj["bay_piece"] = {c.piece->polygon, c.piece->piece};
  cj["situation"] = mapcompiler::situation_number(c.situation);
  cj["common_edges"] = c.common_edges;
  return cj;
}

/// Everything `decompose --json` prints.
nlohmann::json decompose_json(const DecomposeOptions& o, mapcompiler::DecompositionMethod method,
                              const mapcompiler::Look& look, const PieceSummary& s, double ms) {
  const formats::Environment& env = look.env;
  const mapcompiler::Partition& part = look.partition;
  nlohmann::json j;
  j["file"] = o.input;
  j["units"] = formats::to_string(env.units);
  j["method"] = look.origin == mapcompiler::LookOrigin::compiled_map ? "map" : mapcompiler::to_string(method);
  j["choice"] = mapcompiler::to_string(look.origin);
  j["methods"] = nlohmann::json::array();
  for (std::size_t i = 0; i < part.obstacles.size(); ++i)
    j["methods"].push_back({{"obstacle", i}, {"method", mapcompiler::to_string(part.obstacles[i].method)}});
  for (std::size_t i = 0; i < part.bay_pieces.size(); ++i)
    j["methods"].push_back({{"bay", i}, {"method", mapcompiler::to_string(part.bay_pieces[i].method)}});
  j["region"] = {{"ring", ring_json(env.region)}};
  j["hull"] = {{"ring", ring_json(part.hull)}};
  j["obstacles"] = nlohmann::json::array();
  for (std::size_t i = 0; i < env.obstacles.size(); ++i)
    j["obstacles"].push_back(decomposition_json(env.obstacles[i].ring, part.obstacles[i]));
  j["bays"] = nlohmann::json::array();
  for (std::size_t i = 0; i < part.bays.size(); ++i)
    j["bays"].push_back(decomposition_json(part.bays[i], part.bay_pieces[i]));
  j["cells"] = nlohmann::json::array();
  for (const auto& c : part.cells) j["cells"].push_back(cell_json(c));
  j["dividing_lines"] = nlohmann::json::array();
  for (const auto& seg : part.dividing_lines) j["dividing_lines"].push_back(segment_json(seg));
  nlohmann::json sit = nlohmann::json::object();
  for (const auto& [k, v] : s.situations) sit[std::to_string(k)] = v;
  j["stats"] = {{"obstacles", env.obstacles.size()},
                {"pieces", s.pieces},
                {"bays", part.bays.size()},
                {"bay_pieces", s.bay_pieces},
                {"cells", part.cells.size()},
                {"situations", sit},
                {"dividing_lines", part.dividing_lines.size()},
                {"steiner_points", s.steiner},
                {"cgal_fallbacks", s.fallbacks},
                {"min_piece_angle_deg", s.any_piece() ? nlohmann::json(s.min_angle) : nlohmann::json(nullptr)},
                {"max_piece_aspect_ratio", s.any_piece() ? nlohmann::json(s.worst_aspect) : nlohmann::json(nullptr)},
                {"time_ms", ms}};
  return j;
}

/// The text report of `decompose`.
void print_decomposition(const DecomposeOptions& o, mapcompiler::DecompositionMethod method,
                         const mapcompiler::Look& look, const PieceSummary& s, double ms) {
  const formats::Environment& env = look.env;
  const mapcompiler::Partition& part = look.partition;
  std::cout << o.input << ": ";
  if (look.origin == mapcompiler::LookOrigin::compiled_map)
    std::cout << "the compiled map's decomposition";
  else
    std::cout << "method " << mapcompiler::to_string(method);
  if (look.origin == mapcompiler::LookOrigin::compile_cache) std::cout << " (compile's choice for these bytes)";
  if (look.origin == mapcompiler::LookOrigin::predicted) std::cout << " (predicted)";
  std::cout << ", units " << formats::to_string(env.units) << "\n";
  std::cout << "  conv(Q): " << part.hull.size() << " vertices; " << part.bays.size() << " bay(s) with "
            << s.bay_pieces << " piece(s)\n";
  for (std::size_t i = 0; i < env.obstacles.size(); ++i) {
    const auto& d = part.obstacles[i];
    std::cout << "  obstacle " << i << (env.obstacles[i].name.empty() ? "" : " \"" + env.obstacles[i].name + "\"")
              << ": " << env.obstacles[i].ring.size() << " vertices -> " << d.pieces.size() << " convex piece(s), "
              << d.decomposing_lines.size() << " decomposing line(s), " << mapcompiler::to_string(d.method);
    if (d.steiner_points) std::cout << ", " << d.steiner_points << " Steiner point(s)";
    if (d.fallback) std::cout << " (CGAL result invalid, fell back)";
    std::cout << "\n";
  }
  std::cout << "  cells: " << part.cells.size() << " convex cells tiling conv(Q), "
            << part.dividing_lines.size() << " dividing line segment(s)\n";
  std::cout << "  situations:";
  for (const auto& [k, v] : s.situations) std::cout << " " << k << ":" << v;
  std::cout << "  (0 = cell without obstacle)\n";
  if (s.any_piece())
    std::cout << "  pieces: smallest angle " << s.min_angle << " deg, worst aspect ratio " << s.worst_aspect << "\n";
  std::cout << "  time: " << ms << " ms\n";
}

void run_decompose(const DecomposeOptions& o) {
  const auto method = mapcompiler::parse_method(o.method);
  const auto t0 = std::chrono::steady_clock::now();
  const mapcompiler::Look look = mapcompiler::look_at(o.input, method);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& w : look.env.warnings) std::cerr << "warning: " << w << "\n";
  const PieceSummary summary = summarise(look.partition);
  if (o.json) {
    std::cout << decompose_json(o, method, look, summary, ms).dump(2) << "\n";
    return;
  }
  print_decomposition(o, method, look, summary, ms);
}

}  // namespace

void register_decompose(CLI::App& app) {
  auto opts = std::make_shared<DecomposeOptions>();
  auto* cmd = app.add_subcommand(
      "decompose", std::string("Convex decomposition of every obstacle and bay and the partition of conv(Q) into\n"
                               "cells, as compile builds them. ") + kQuickLookHelp);
  cmd->add_option("ENV", opts->input, "environment file (GeoJSON or WKT), or a compiled .dmap")->required();
  cmd->add_flag("--json", opts->json, "print pieces, cells and statistics as JSON");
  add_method_option(cmd, opts->method);
  cmd->callback([opts] { run_decompose(*opts); });
}

}  // namespace diffeomap::app
