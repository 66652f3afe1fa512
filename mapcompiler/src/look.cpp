// Quick looks: the decomposition compile builds, from the choice cache, a prediction or a map.
#include "diffeomap/mapcompiler/look.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/io.hpp"
#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/runtime/elementary.hpp"
#include "diffeomap/version.hpp"

namespace diffeomap::mapcompiler {

const char* to_string(LookOrigin origin) {
  switch (origin) {
    case LookOrigin::named_method: return "method";
    case LookOrigin::compiled_map: return "map";
    case LookOrigin::compile_cache: return "compile cache";
    case LookOrigin::predicted: return "predicted";
  }
  return "?";
}

namespace {

/// The partition around every polygon decomposed by its own method: obstacles first, then the
/// bays, as `methods` lists them (DecompositionRecord order).
Partition partition_by_methods(const formats::Environment& env, const HullAndBays& hull_bays,
                               const std::vector<formats::DecompositionRecord>& methods, const std::string& path) {
  std::vector<PolygonDecomposition> obstacles(env.obstacles.size()), bays(hull_bays.bays.size());
  std::vector<bool> done_obstacle(obstacles.size(), false), done_bay(bays.size(), false);
  for (const formats::DecompositionRecord& r : methods) {
    const auto i = static_cast<std::size_t>(r.polygon);
    const std::size_t count = r.bay ? bays.size() : obstacles.size();
    if (r.polygon < 0 || i >= count)
      throw Error(path + ": METHODS names " + (r.bay ? "bay " : "obstacle ") + std::to_string(r.polygon) +
                  ", which the map does not have");
    const Ring& ring = r.bay ? hull_bays.bays[i] : env.obstacles[i].ring;
    (r.bay ? bays : obstacles)[i] = decompose_polygon(ring, parse_method(r.method));
    (r.bay ? done_bay : done_obstacle)[i] = true;
  }
  for (std::size_t i = 0; i < obstacles.size(); ++i)
    if (!done_obstacle[i]) throw Error(path + ": METHODS has no entry for obstacle " + std::to_string(i));
  for (std::size_t i = 0; i < bays.size(); ++i)
    if (!done_bay[i]) throw Error(path + ": METHODS has no entry for bay " + std::to_string(i));
  return decompose(env, hull_bays, std::move(obstacles), std::move(bays));
}

/// Whether segment ab lies on the boundary of `ring`: its midpoint within `tol` of an edge.
bool on_boundary(const Point2& a, const Point2& b, const Ring& ring, double tol) {
  return runtime::distance_to_ring(ring, 0.5 * (a + b)) <= tol;
}

/// Where segment ab meets the boundary of `ring`, as parameters t in (0, 1) along it.
void crossings(const Point2& a, const Point2& b, const Ring& ring, std::vector<double>& ts) {
  const Vector2 d = b - a;
  for (std::size_t k = 0; k < ring.size(); ++k) {
    const Point2& p = ring[k];
    const Vector2 e = ring[(k + 1) % ring.size()] - p;
    const double denom = cross(d, e);
    if (denom == 0.0) continue;  // parallel: a shared stretch is told by on_boundary below
    const double t = cross(p - a, e) / denom, u = cross(p - a, d) / denom;
    if (t > 0.0 && t < 1.0 && u >= 0.0 && u <= 1.0) ts.push_back(t);
  }
}

/// The parts of a cell edge ab in free space, each as one segment: a cell's edge runs on along
/// its piece's sides and cuts through the obstacle (or bay) along decomposing lines, which are
/// no dividing lines.
void free_parts(const Point2& a, const Point2& b, const formats::DmapFile& map, double tol,
                std::vector<Segment2>& out) {
  if (on_boundary(a, b, map.hull, tol)) return;
  const Box2 box = inflated(bounding_box(a, b), tol);
  std::vector<const Ring*> near;
  std::vector<double> ts{0.0, 1.0};
  for (const auto* rings : {&map.obstacles, &map.bays}) {
    for (const Ring& ring : *rings) {
      if (box_distance(box, bounding_box(ring)) > 0.0) continue;
      near.push_back(&ring);
      crossings(a, b, ring, ts);
    }
  }
  std::sort(ts.begin(), ts.end());
  const std::size_t first = out.size();  // only this edge's own stretches are joined
  const Vector2 d = b - a;
  for (std::size_t k = 0; k + 1 < ts.size(); ++k) {
    const Point2 p = a + ts[k] * d, q = a + ts[k + 1] * d;
    if ((q - p).norm() <= tol) continue;
    bool material = false;
    for (const Ring* ring : near)
      material = material || on_boundary(p, q, *ring, tol) || point_in_ring(0.5 * (p + q), *ring);
    if (material) continue;
    if (out.size() > first && (out.back().b - p).norm() <= tol)
      out.back().b = q;  // the next stretch of the same edge
    else
      out.push_back({p, q});
  }
}

/// The partition's dividing lines as the cells give them: the free parts of every cell edge, off
/// conv(Q)'s boundary, the obstacles and the bays, each once. The cells are counter-clockwise and tile
/// conv(Q), so the two sides of an edge run along it in opposite directions: only the side that
/// runs in increasing (x, y) order keeps it, also where the other side has a vertex on it.
std::vector<Segment2> dividing_lines(const formats::DmapFile& map) {
  const double tol = 1e-9 * bounding_box(map.hull).extent().norm();
  std::vector<Segment2> lines;
  for (const formats::CellRecord& r : map.cells) {
    for (std::size_t k = 0; k < r.ring.size(); ++k) {
      const Point2& a = r.ring[k];
      const Point2& b = r.ring[(k + 1) % r.ring.size()];
      if (a.x() < b.x() || (a.x() == b.x() && a.y() < b.y())) free_parts(a, b, map, tol, lines);
    }
  }
  return lines;
}

/// The environment a map was compiled from, as far as the map holds it.
formats::Environment environment_of(const formats::DmapFile& map, const std::string& path) {
  formats::Environment env;
  env.path = path;
  env.units = map.units;
  env.geo = map.geo;
  env.region = map.region;
  for (const Ring& ring : map.obstacles) {
    formats::Obstacle ob;
    ob.ring = ring;
    env.obstacles.push_back(std::move(ob));
  }
  return env;
}

std::string cache_file(const std::string& dir, const std::string& source_hash) {
  std::string name = source_hash;
  for (char& c : name)
    if (c == ':' || c == '/') c = '-';
  return (std::filesystem::path(dir) / "choices" / (name + ".json")).string();
}

}  // namespace

Look look_at_map(const formats::DmapFile& map, const std::string& path) {
  if (map.decompositions.empty() && !(map.obstacles.empty() && map.bays.empty()))
    throw Error(path + ": the map has no METHODS section (written by an older compiler); "
                "look at its environment file instead");
  Look look;
  look.env = environment_of(map, path);
  look.origin = LookOrigin::compiled_map;
  look.source = map.source.empty() ? path : map.source;
  // conv(Q) and its bays as compile found them (the map's own copy lacks on_hull)
  const HullAndBays hull_bays = hull_and_bays(map.region);
  if (hull_bays.bays.size() != map.bays.size())
    throw Error(path + ": the map holds " + std::to_string(map.bays.size()) + " bays, its region has " +
                std::to_string(hull_bays.bays.size()));
  // The pieces as compile cut them, the cells as it stored them.
  Partition part = partition_by_methods(look.env, hull_bays, map.decompositions, path);
  part.cells.clear();
  for (const formats::CellRecord& r : map.cells) {
    Cell c;
    c.ring = r.ring;
    c.situation = static_cast<Situation>(r.situation);
    c.common_edges = r.common_edges;
    if (r.polygon >= 0) c.piece = PieceRef{r.bay, r.polygon, r.piece};
    part.cells.push_back(std::move(c));
  }
  part.dividing_lines = dividing_lines(map);
  look.partition = std::move(part);
  return look;
}

Look look_at_environment(const formats::Environment& env, DecompositionMethod method) {
  Look look;
  look.env = env;
  look.source = env.path;
  if (method != DecompositionMethod::automatic) {
    look.origin = LookOrigin::named_method;
    look.partition = decompose(env, method);
    return look;
  }
  if (!env.source_hash.empty()) {
    if (const auto methods = recall_choice(env.source_hash)) {
      try {
        look.partition = partition_by_methods(env, hull_and_bays(env.region), *methods, env.path);
        look.origin = LookOrigin::compile_cache;
        return look;
      } catch (const Error&) {
        // an entry that does not fit the environment (a hash collision): predict instead
      }
    }
  }
  look.origin = LookOrigin::predicted;
  look.partition = decompose_as_compiled(env, method);
  return look;
}

bool is_map_path(const std::string& path) { return std::filesystem::path(path).extension() == ".dmap"; }

Look look_at(const std::string& path, DecompositionMethod method) {
  if (!is_map_path(path)) return look_at_environment(load_environment(path), method);
  if (method != DecompositionMethod::automatic)
    throw Error(path + ": a compiled map shows its own decomposition; --method " + to_string(method) +
                " applies to environment files");
  return look_at_map(formats::read_dmap(path), path);
}

std::string choice_cache_dir() {
  if (const char* dir = std::getenv("DIFFEOMAP_CACHE_DIR"); dir && *dir) return dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return (std::filesystem::path(xdg) / "diffeomap").string();
  if (const char* home = std::getenv("HOME"); home && *home)
    return (std::filesystem::path(home) / ".cache" / "diffeomap").string();
  return "";
}

bool remember_choice(const formats::DmapFile& map) {
  const std::string dir = choice_cache_dir();
  if (dir.empty() || map.source_hash.empty()) return false;
  nlohmann::json methods = nlohmann::json::array();
  for (const auto& d : map.decompositions)
    methods.push_back({{"bay", d.bay}, {"polygon", d.polygon}, {"method", d.method}});
  const nlohmann::json entry = {{"generator", map.generator},
                                {"source_hash", map.source_hash},
                                {"source", map.source},
                                {"grid", map.stats.grid_n},
                                {"methods", methods}};
  try {
    const std::string file = cache_file(dir, map.source_hash);
    std::filesystem::create_directories(std::filesystem::path(file).parent_path());
    formats::write_file_atomically(file, entry.dump(1) + "\n");
    return true;
  } catch (const std::exception&) {  // Error, filesystem_error: the cache only saves time
    return false;
  }
}

std::optional<std::vector<formats::DecompositionRecord>> recall_choice(const std::string& source_hash) {
  const std::string dir = choice_cache_dir();
  if (dir.empty() || source_hash.empty()) return std::nullopt;
  try {
    const nlohmann::json entry = nlohmann::json::parse(formats::read_file(cache_file(dir, source_hash)));
    if (entry.at("generator").get<std::string>() != kCompilerGenerator ||
        entry.at("source_hash").get<std::string>() != source_hash)
      return std::nullopt;
    std::vector<formats::DecompositionRecord> methods;
    for (const auto& m : entry.at("methods"))
      methods.push_back({m.at("bay").get<bool>(), m.at("polygon").get<int>(), m.at("method").get<std::string>()});
    return methods;
  } catch (const std::exception&) {  // no entry, or one this version cannot read
    return std::nullopt;
  }
}

}  // namespace diffeomap::mapcompiler
