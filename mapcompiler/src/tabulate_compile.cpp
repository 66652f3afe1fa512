// The compilation pipeline: environment → partition and pieces → φ → tables → DmapFile.
#include <algorithm>
#include <chrono>
#include <limits>
#include <optional>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"

namespace diffeomap::mapcompiler {

// ---------------------------------------------------------------------------------------------
namespace {
/// "obstacle (feature 1, 3)": an obstacle named by the source features united into it.
std::string obstacle_label(const formats::Obstacle& o) {
  std::string s = "obstacle (feature ";
  for (std::size_t i = 0; i < o.features.size(); ++i) s += (i ? ", " : "") + std::to_string(o.features[i]);
  return s + ")";
}

std::string fmt_point(const Point2& p) {
  std::ostringstream s;
  s.precision(9);
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

/// Distance between segments ab and cd (which do not cross: the rings are disjoint and simple),
/// and the midpoint of the closest pair of points.
std::pair<double, Point2> segment_distance(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  auto closest = [](const Point2& p, const Point2& u, const Point2& v) {
    const Vector2 e = v - u;
    const double l2 = e.squaredNorm();
    const double t = l2 > 0.0 ? std::clamp((p - u).dot(e) / l2, 0.0, 1.0) : 0.0;
    return Point2(u + t * e);
  };
  std::pair<double, Point2> best{std::numeric_limits<double>::infinity(), a};
  auto consider = [&](const Point2& p, const Point2& q) {
    const double dist = (p - q).norm();
    if (dist < best.first) best = {dist, 0.5 * (p + q)};
  };
  consider(a, closest(a, c, d));
  consider(b, closest(b, c, d));
  consider(c, closest(c, a, b));
  consider(d, closest(d, a, b));
  return best;
}

/// Looks for the boundary features that are closer than `limit`: two different rings (obstacle
/// and obstacle, or obstacle and region boundary), or two parts of one ring far apart along it (a
/// sliver, a neck or a narrow bay). `fraction` is `limit` over the bounding box diagonal, for the
/// message. Returns a description, or "" when nothing is that close.
/// A sweep over x with boxes grown by `limit` keeps it near O(n log n) for sane input.
std::string close_features(const formats::Environment& env, double limit, double fraction) {
  struct E {
    int ring, index;
    double xmin, xmax;
  };
  std::vector<const Ring*> rings{&env.region};
  std::vector<std::string> labels{"the region boundary"};
  for (const auto& o : env.obstacles) {
    rings.push_back(&o.ring);
    labels.push_back(obstacle_label(o));
  }
  std::vector<std::vector<double>> along(rings.size());  // arc length at each vertex
  std::vector<E> edges;
  for (std::size_t r = 0; r < rings.size(); ++r) {
    const Ring& p = *rings[r];
    along[r].push_back(0.0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Point2& a = p[i];
      const Point2& b = p[(i + 1) % p.size()];
      along[r].push_back(along[r].back() + (b - a).norm());
      edges.push_back({static_cast<int>(r), static_cast<int>(i), std::min(a.x(), b.x()) - limit,
                       std::max(a.x(), b.x()) + limit});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const E& a, const E& b) { return a.xmin < b.xmin; });
  double best = limit;
  std::string found;
  std::vector<std::size_t> active;
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const E& e = edges[k];
    active.erase(std::remove_if(active.begin(), active.end(), [&](std::size_t a) { return edges[a].xmax < e.xmin; }),
                 active.end());
    const Ring& pe = *rings[static_cast<std::size_t>(e.ring)];
    const Point2& a = pe[static_cast<std::size_t>(e.index)];
    const Point2& b = pe[(static_cast<std::size_t>(e.index) + 1) % pe.size()];
    for (std::size_t ai : active) {
      const E& f = edges[ai];
      const Ring& pf = *rings[static_cast<std::size_t>(f.ring)];
      const Point2& c = pf[static_cast<std::size_t>(f.index)];
      const Point2& d = pf[(static_cast<std::size_t>(f.index) + 1) % pf.size()];
      if (std::max(std::min(a.y(), b.y()), std::min(c.y(), d.y())) >
          std::min(std::max(a.y(), b.y()), std::max(c.y(), d.y())) + limit)
        continue;
      const auto [dist, at] = segment_distance(a, b, c, d);
      if (!(dist < best)) continue;
      if (e.ring == f.ring) {
        // One ring: only parts that are far apart along the ring (a tiny edge between two
        // neighbours is not a sliver). Arc length between the edges, the shorter way round.
        const auto& s = along[static_cast<std::size_t>(e.ring)];
        const int i = std::min(e.index, f.index), j = std::max(e.index, f.index);
        const double inner = s[static_cast<std::size_t>(j)] - s[static_cast<std::size_t>(i) + 1];
        const double outer = s.back() - (s[static_cast<std::size_t>(j) + 1] - s[static_cast<std::size_t>(i)]);
        if (std::min(inner, outer) <= 10.0 * limit) continue;
      }
      best = dist;
      std::ostringstream m;
      m.precision(3);
      const std::string& le = labels[static_cast<std::size_t>(std::min(e.ring, f.ring))];
      const std::string& lf = labels[static_cast<std::size_t>(std::max(e.ring, f.ring))];
      if (e.ring == f.ring) {
        m << le << (e.ring == 0 ? " comes within " : " is only ") << dist
          << (e.ring == 0 ? " of itself" : " wide") << " near " << fmt_point(at)
          << (e.ring == 0 ? " (a narrow bay or passage)" : " (a sliver or neck)") << ", less than the clearance "
          << limit << " (" << fraction << " of the diameter) the transformation needs; widen it or cut it off";
      } else {
        m << le << " and " << lf << " are only " << dist << " apart near " << fmt_point(at)
          << ", less than the clearance " << limit << " (" << fraction
          << " of the diameter) the transformation needs between features; move them apart or make them overlap";
      }
      found = m.str();
    }
    active.push_back(k);
  }
  return found;
}

bool is_convex(const Ring& r) {
  const std::size_t n = r.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vector2 a = r[(i + 1) % n] - r[i], b = r[(i + 2) % n] - r[(i + 1) % n];
    if (a.x() * b.y() - a.y() * b.x() < 0.0) return false;
  }
  return true;
}
}  // namespace

namespace {
formats::DmapFile compile_unlabelled(const formats::Environment& env, const CompileOptions& o,
                                     std::vector<std::string>* notes);
}  // namespace

formats::DmapFile compile_environment(const formats::Environment& env, const CompileOptions& o,
                                      std::vector<std::string>* notes) {
  try {
    return compile_unlabelled(env, o, notes);
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.rfind(env.path + ": ", 0) == 0) throw;
    // The construction needs every piece to keep a clearance of min_clearance·diam(Q) from the
    // other material: features closer than that are the likely cause, and the clearer reason.
    // The clearance as build_transformation measures it: a fraction of the bounding box diagonal.
    Point2 lo = env.region.front(), hi = env.region.front();
    for (const auto& p : env.region) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const double fraction = std::max(o.transform.min_clearance, 1e-9);
    const std::string close = close_features(env, fraction * (hi - lo).norm(), fraction);
    if (!close.empty()) throw Error(env.path + ": " + close + " (" + what + ")");
    throw Error(env.path + ": " + what);
  }
}

namespace {
formats::DmapFile compile_unlabelled(const formats::Environment& env, const CompileOptions& o,
                                     std::vector<std::string>* notes) {
  const auto t0 = std::chrono::steady_clock::now();
  auto note = [&](const std::string& s) {
    if (notes) notes->push_back(s);
  };
  if (o.tabulate.progress) o.tabulate.progress("decompose", 0.0);
  std::optional<Partition> part;
  try {
    part = decompose(env, o.method);
  } catch (const Error& e) {
    if (!is_convex(env.region)) throw;
    note(std::string("partition into cells unavailable (") + e.what() +
         "); Situations are not reported");
  }
  if (!part && !is_convex(env.region))
    throw Error(env.path + ": the region is not convex and its bays could not be decomposed");
  std::vector<CollapsePolygon> polys;
  for (std::size_t i = 0; i < env.obstacles.size(); ++i) {
    CollapsePolygon cp;
    cp.obstacle = static_cast<int>(i);
    cp.label = obstacle_label(env.obstacles[i]);
    cp.pieces = part ? part->obstacles[i].pieces : decompose_polygon(env.obstacles[i].ring, o.method).pieces;
    cp.situations.assign(cp.pieces.size(), 0);
    polys.push_back(cp);
  }
  Ring hull = env.region;
  std::vector<Ring> bays;
  if (part) {
    hull = part->hull;
    bays = part->bays;
    for (std::size_t b = 0; b < part->bays.size(); ++b) {
      CollapsePolygon cp;
      cp.bay = static_cast<int>(b);
      {
        Point2 c(0.0, 0.0);
        for (const auto& q : part->bays[b]) c += q;
        cp.label = "bay " + std::to_string(b) + " of the region (near " +
                   fmt_point(c / static_cast<double>(part->bays[b].size())) + ")";
      }
      cp.pieces = part->bay_pieces[b].pieces;
      cp.situations.assign(cp.pieces.size(), 0);
      polys.push_back(cp);
    }
    for (const auto& c : part->cells) {
      if (!c.piece) continue;
      for (auto& cp : polys) {
        const bool match = c.piece->bay ? cp.bay == c.piece->polygon : cp.obstacle == c.piece->polygon;
        if (match && c.piece->piece >= 0 && c.piece->piece < static_cast<int>(cp.situations.size()))
          cp.situations[static_cast<std::size_t>(c.piece->piece)] = c.situation;
      }
    }
  }
  if (o.tabulate.progress) o.tabulate.progress("transformation", 0.0);
  const Transformation T = build_transformation(hull, polys, o.transform);
  for (const auto& s : T.notes) note(s);

  formats::DmapFile m;
  m.units = env.units;
  m.source = env.path;
  m.generator = "diffeomap mapcompiler 0.1.0";
  m.region = env.region;
  m.hull = hull;
  for (const auto& ob : env.obstacles) m.obstacles.push_back(ob.ring);
  m.bays = bays;
  m.collapse_points = T.collapse_points;
  m.steps = T.steps;
  if (part) {
    for (const auto& c : part->cells) {
      formats::CellRecord r;
      r.ring = c.ring;
      r.situation = c.situation;
      r.common_edges = c.common_edges;
      if (c.piece) {
        r.bay = c.piece->bay;
        r.polygon = c.piece->polygon;
        r.piece = c.piece->piece;
      }
      m.cells.push_back(r);
    }
  }
  double diam = 0.0;
  for (const auto& p : hull)
    for (const auto& q : hull) diam = std::max(diam, (p - q).norm());
  m.stats.diameter = diam;
  m.stats.area_region = formats::signed_area(env.region);
  m.stats.area_hull = formats::signed_area(hull);
  double obst = 0.0;
  for (const auto& ob : env.obstacles) obst += formats::signed_area(ob.ring);
  m.stats.area_free = m.stats.area_region - obst;
  m.stats.grid_n = o.tabulate.grid_n;
  tabulate(m, o.tabulate);
  if (o.verify) {
    if (o.tabulate.progress) o.tabulate.progress("verify", 0.0);
    CheckOptions co;
    co.samples_per_side = o.verify_samples;
    co.quadrature_n = std::max(100, 3 * o.verify_samples);
    const CheckReport rep = check_map(m, co);
    // Table-resolution metrics depend on the requested grid; they are part of the verification
    // from 256 nodes on (the default is 512), below that `check` still reports them.
    const bool coarse = o.tabulate.grid_n < 256;
    for (const auto& x : rep.metrics) {
      if (x.pass || x.informational) continue;
      const bool table_metric = x.id.rfind("3.", 0) == 0 || x.id == "6.table";
      if (coarse && table_metric) {
        note("grid " + std::to_string(o.tabulate.grid_n) + " is too coarse for contract item " + x.id + " (" +
             std::to_string(x.value) + " > " + std::to_string(x.limit) + "); see `mapcompiler check`");
        continue;
      }
      std::ostringstream msg;
      msg << env.path << ": the compiled map fails contract item " << x.id << " (" << x.name << " = "
          << x.value << ", limit " << x.limit << "; " << x.detail
          << "): this construction cannot handle the environment, no map written";
      throw Error(msg.str());
    }
    if (o.tabulate.progress) o.tabulate.progress("verify", 1.0);
  }
  m.stats.compile_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return m;
}

}  // namespace

}  // namespace diffeomap::mapcompiler
