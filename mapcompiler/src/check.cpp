// `check`: every property of the contract (transformation.md §6), measured on fixed-seed samples.
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "diffeomap/mapcompiler/tabulate.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/runtime/box_grid.hpp"
#include "diffeomap/runtime/elementary.hpp"
#include "diffeomap/runtime/free_space.hpp"
#include "check_condition.hpp"
#include "det_integral.hpp"
#include "singular_values.hpp"

namespace diffeomap::mapcompiler {
namespace {

using contract::kBackwardLimit;
using contract::kBackwardMinDistance;
using contract::kForwardFarDistance;
using contract::kForwardLimit;
using contract::kForwardNearFraction;

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Indexes over the obstacles and K, so that each sample costs the same whatever their number.
class Nearby {
 public:
  explicit Nearby(const formats::DmapFile& map)
      : map_(map), obstacles_(runtime::ring_index(map.obstacles)), collapse_points_(runtime::point_index(map.collapse_points)) {}
  /// True when some collapse point lies within r of q.
  bool near_k(const Point2& q, double r) const {
    bool near = false;
    collapse_points_.for_each_in({q - Vector2::Constant(r), q + Vector2::Constant(r)}, [&](std::int32_t k) {
      near = near || (q - map_.collapse_points[static_cast<std::size_t>(k)]).norm() <= r;
    });
    return near;
  }
  /// True when p lies within `on` of an obstacle's boundary.
  bool on_obstacle_boundary(const Point2& p, double on) const {
    bool hit = false;
    obstacles_.for_each_in({p - Vector2::Constant(on), p + Vector2::Constant(on)}, [&](std::int32_t k) {
      hit = hit || runtime::distance_to_ring(map_.obstacles[static_cast<std::size_t>(k)], p) <= on;
    });
    return hit;
  }
  /// True when p lies inside an obstacle farther than `tol` from its boundary.
  bool deep_in_obstacle(const Point2& p, double tol) const {
    for (std::int32_t k : obstacles_.at(p)) {
      const Ring& ob = map_.obstacles[static_cast<std::size_t>(k)];
      if (runtime::point_in_ring(ob, p) && runtime::distance_to_ring(ob, p) > tol) return true;
    }
    return false;
  }

 private:
  const formats::DmapFile& map_;
  runtime::BoxGrid obstacles_, collapse_points_;
};



std::string pt(const Point2& p) {
  std::ostringstream s;
  s.precision(9);
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

/// Sample points along the edges of a ring, offset by `offsets` (outward normal for a CCW ring).
void edge_samples(const Ring& r, int per_edge, const std::vector<double>& offsets, std::vector<Point2>& out) {
  for (std::size_t e = 0; e < r.size(); ++e) {
    const Point2 a = r[e], b = r[(e + 1) % r.size()];
    const Vector2 d = (b - a).normalized();
    const Vector2 n(d.y(), -d.x());
    for (int k = 0; k < per_edge; ++k) {
      const Point2 p = a + ((k + 0.5) / per_edge) * (b - a);
      for (double o : offsets) out.push_back(p + o * n);
    }
  }
}

/// Contract item 8's metrics: cond(Jφ) p99 and its ratio to the puncture estimate's p99.
template <class Add>
void add_condition_metrics(const ConditionReport& c, Add&& add) {
  std::ostringstream d;
  d << "median " << c.measured.p50 << ", p99 " << c.measured.p99 << ", max " << c.measured.max << " over "
    << c.measured.samples << " uniform samples (cond grows like r0/d next to a point-collapsed piece)";
  add("8", "cond(J_phi) 99th percentile (aim <= 50; informational)", c.measured.p99, 50.0, d.str(), true);
  std::ostringstream e;
  e << "puncture estimate max(1, L/(4 pi d)): median " << c.estimate.p50 << ", p99 " << c.estimate.p99 << ", max "
    << c.estimate.max;
  add("8.ratio", "cond(J_phi) p99 / puncture-estimate p99 (aim: <= 2 typical, <= 4 every map; informational)", c.p99_ratio, 4.0, e.str(),
      true);
}

}  // namespace

CheckReport check_map(const formats::DmapFile& map, const CheckOptions& o) {
  CheckReport rep;
  const MapEvaluator ev(map);
  const Nearby nearby(map);
  const runtime::MapChain& chain = ev.chain();
  const Box2 fbox = runtime::ring_box(map.region), qbox = runtime::ring_box(map.hull);
  const double diam = map.stats.diameter > 0 ? map.stats.diameter : qbox.extent().norm();
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto add = [&](std::string id, std::string name, double value, double limit, std::string detail,
                 bool info = false) {
    CheckMetric m;
    m.id = std::move(id);
    m.name = std::move(name);
    m.value = value;
    m.limit = limit;
    m.pass = value <= limit;
    m.informational = info;
    m.detail = std::move(detail);
    rep.metrics.push_back(m);
  };

  // ---- samples ----
  std::vector<Point2> free_pts, target_pts;
  const int n = std::max(8, o.samples_per_side);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Point2 p = fbox.min + Vector2((i + U(rng)) / n * fbox.extent().x(), (j + U(rng)) / n * fbox.extent().y());
      if (ev.in_free_space(p)) free_pts.push_back(p);
      const Point2 q = qbox.min + Vector2((i + U(rng)) / n * qbox.extent().x(), (j + U(rng)) / n * qbox.extent().y());
      if (ev.in_target(q)) target_pts.push_back(q);
    }
  const std::size_t grid_free = free_pts.size();  // uniform samples (for the cond distribution)
  {  // close to every obstacle, where the maps stretch most
    std::vector<Point2> near;
    for (const auto& ob : map.obstacles) edge_samples(ob, 40, {1e-7 * diam, 1e-4 * diam, 1e-2 * diam}, near);
    // A sample offset from one obstacle can land on the boundary of another (a gap of exactly
    // that offset). The boundary of an obstacle is not in the open free space: φ collapses it
    // with the obstacle, so it has no round trip and no Jacobian there. Such samples are left out.
    for (const auto& p : near)
      if (ev.in_free_space(p) && !nearby.on_obstacle_boundary(p, 1e-12 * diam)) free_pts.push_back(p);
    // around every collapse point, where φ⁻¹ blows up
    for (const auto& k : map.collapse_points)
      for (double r : {1e-7, 1e-5, 1e-3, 1e-2})
        for (int a = 0; a < 64; ++a) {
          const double t = 2 * M_PI * (a + U(rng)) / 64;
          const Point2 q = k + r * diam * Vector2(std::cos(t), std::sin(t));
          if (ev.in_target(q)) target_pts.push_back(q);
        }
  }
  rep.free_samples = static_cast<int>(free_pts.size());
  rep.target_samples = static_cast<int>(target_pts.size());
  // The exact images every item below needs, evaluated once: φ of the free samples and φ⁻¹ of
  // the target samples, and their round trips.
  std::vector<Point2> phi_free, inv_target, back_free, back_target;
  for (const auto& p : free_pts) phi_free.push_back(chain.phi(p));
  for (const auto& q : target_pts) inv_target.push_back(chain.phi_inv(q));
  for (const auto& q : phi_free) back_free.push_back(chain.phi_inv(q));
  for (const auto& p : inv_target) back_target.push_back(chain.phi(p));

  // ---- 1. φ(F) ⊂ conv(Q), φ⁻¹(conv(Q) \ K) ⊂ F ----
  {
    int bad_fwd = 0, bad_inv = 0;
    std::string worst;
    for (std::size_t i = 0; i < free_pts.size(); ++i) {
      const Point2& p = free_pts[i];
      const Point2& q = phi_free[i];
      if (!(runtime::point_in_ring(map.hull, q) || runtime::distance_to_ring(map.hull, q) <= 1e-9 * diam)) {
        if (!bad_fwd++) worst = "phi" + pt(p) + " = " + pt(q) + " outside conv(Q)";
      }
    }
    for (std::size_t j = 0; j < target_pts.size(); ++j) {
      const Point2& q = target_pts[j];
      const Point2& p = inv_target[j];
      bool ok = runtime::point_in_ring(map.region, p) || runtime::distance_to_ring(map.region, p) <= 1e-9 * diam;
      if (nearby.deep_in_obstacle(p, 1e-9 * diam)) ok = false;
      if (!ok && !bad_inv++) worst = "phi_inv" + pt(q) + " = " + pt(p) + " not in F";
    }
    add("1", "samples mapped outside the codomain / preimages outside F (count)", bad_fwd + bad_inv, 0,
        worst.empty() ? "phi(F) in conv(Q): all " + std::to_string(free_pts.size()) +
                            "; phi_inv(conv(Q)\\K) in F: all " + std::to_string(target_pts.size())
                      : worst);
  }

  // ---- 2. exact round trip, measured where double precision can meet it (§6 item 2) ----
  {
    // a. backward error |φ(φ⁻¹(q)) − q| at sampled q of conv(Q) at least kBackwardMinDistance·diam
    //    from K: φ⁻¹ may amplify rounding next to a puncture, φ then lands back on q.
    double worst_back = 0.0;
    Point2 at_back(0, 0);
    int tested_back = 0;
    for (std::size_t j = 0; j < target_pts.size(); ++j) {
      const Point2& q = target_pts[j];
      if (nearby.near_k(q, kBackwardMinDistance * diam)) continue;
      ++tested_back;
      const double e = (back_target[j] - q).norm() / diam;
      if (!(e <= worst_back)) {
        worst_back = std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
        at_back = q;
      }
    }
    add("2.backward", "backward error |phi(phi_inv(q)) - q| / diam(Q), exact maps", worst_back, kBackwardLimit,
        std::to_string(tested_back) + " samples of conv(Q) at least " + num(kBackwardMinDistance) +
            "·diam from K; worst at " + pt(at_back));
    // b. forward round trip |φ⁻¹(φ(p)) − p|: ≤ kForwardLimit·diam where c(p) = dist(p, ∂F) is at
    //    least kForwardFarDistance·diam; closer to ∂F, ≤ kForwardNearFraction·c(p) and back in F.
    //    The ratio to the allowed error is what is reported (≤ 1 passes).
    const runtime::FreeSpace free_space(map.region, map.obstacles);
    double worst_ratio = 0.0, worst_far = 0.0;
    Point2 at(0, 0);
    int near = 0, outside = 0;
    for (std::size_t i = 0; i < free_pts.size(); ++i) {
      const Point2& p = free_pts[i];
      const Point2& back = back_free[i];
      const double e = (back - p).norm();
      const double c = free_space.clearance(p);
      const bool far = c >= kForwardFarDistance * diam;
      const double allowed = contract::forward_bound(c, diam);
      const bool lost = !far && !ev.in_free_space(back);  // near ∂F, the round trip must stay in F
      if (!far) {
        ++near;
        if (lost) ++outside;
      } else if (std::isfinite(e)) {
        worst_far = std::max(worst_far, e / diam);
      }
      const double ratio = std::isfinite(e) ? (lost ? std::max(1.5, e / allowed) : e / allowed)
                                            : std::numeric_limits<double>::infinity();
      if (!(ratio <= worst_ratio)) {
        worst_ratio = ratio;
        at = p;
      }
    }
    std::ostringstream d;
    d << "error over its bound (" << kForwardLimit << "·diam where dist(p, dF) >= " << kForwardFarDistance
      << "·diam, else " << kForwardNearFraction << "·dist(p, dF) and back in F); " << free_pts.size()
      << " samples, " << near << " near dF (" << outside << " back outside F); worst far error "
      << worst_far << "·diam; worst at " << pt(at);
    add("2.forward", "forward round trip |phi_inv(phi(p)) - p| over its bound, exact maps", worst_ratio, 1.0,
        d.str());
    rep.metrics.back().where = at;
  }

  // ---- 3. table vs exact ----
  {
    std::vector<double> ef, ei;
    ef.reserve(free_pts.size());
    for (std::size_t i = 0; i < free_pts.size(); ++i) {
      const auto t = ev.phi(free_pts[i], false);
      ef.push_back(t ? (*t - phi_free[i]).norm() / diam : std::numeric_limits<double>::infinity());
    }
    for (std::size_t j = 0; j < target_pts.size(); ++j) {
      const auto t = ev.phi_inv(target_pts[j], false);
      ei.push_back(t ? (*t - inv_target[j]).norm() / diam : std::numeric_limits<double>::infinity());
    }
    const double mf = ef.empty() ? 0 : *std::max_element(ef.begin(), ef.end());
    const double mi = ei.empty() ? 0 : *std::max_element(ei.begin(), ei.end());
    add("3.phi.max", "table vs exact, phi, max error / diam(Q)", mf, 1e-3, "");
    add("3.phi.p99", "table vs exact, phi, 99th percentile / diam(Q)", quantile(ef, 0.99), 1e-4, "");
    add("3.inv.max", "table vs exact, phi_inv, max error / diam(Q)", mi, 1e-3, "");
    add("3.inv.p99", "table vs exact, phi_inv, 99th percentile / diam(Q)", quantile(ei, 0.99), 1e-4, "");
  }

  // ---- 4. det J > 0; analytic J vs central differences away from kinks ----
  std::vector<double> conds;
  std::vector<Point2> cond_points;  // the uniform samples conds[k] was measured at
  {
    int nonpos = 0, compared = 0;
    double worst_rel = 0.0;
    Point2 at(0, 0), at_det(0, 0);
    const double h = 1e-6 * diam;
    for (std::size_t s = 0; s < free_pts.size(); ++s) {
      const Point2& p = free_pts[s];
      Matrix2 J;
      chain.phi(p, &J);
      const double d = J.determinant();
      if (!(d > 0.0)) {
        if (!nonpos++) at_det = p;
        continue;
      }
      if (s < grid_free) {
        conds.push_back(condition_number(J));
        cond_points.push_back(p);
      }
      const std::uint64_t sig = chain.signature(p);
      // Fourth-order central differences with step `step`; false when a stencil point leaves F
      // or the piece of the chain that p lies in.
      auto differences = [&](double step, Matrix2& fd) {
        for (int k = 0; k < 2; ++k) {
          Vector2 e = Vector2::Zero();
          e[k] = step;
          const Point2 a = p + e, b = p - e, a2 = p + 2 * e, b2 = p - 2 * e;
          for (const Point2* s : {&a, &b, &a2, &b2})
            if (!ev.in_free_space(*s) || chain.signature(*s) != sig) return false;
          fd.col(k) = (8.0 * (chain.phi(a) - chain.phi(b)) - (chain.phi(a2) - chain.phi(b2))) / (12 * step);
        }
        return true;
      };
      Matrix2 fd;
      if (!differences(h, fd)) continue;
      ++compared;
      double rel = (fd - J).norm() / std::max(J.norm(), 1.0);
      // Next to a thin feature φ bends on a scale not far above h, and the truncation error of
      // the differences (∝ h⁴) alone can pass the limit. A right J is then matched by a smaller
      // step; a wrong one by none (the differences converge to the true derivative).
      for (double shrink : {4.0, 16.0}) {
        if (rel <= 1e-6) break;
        Matrix2 fine;
        if (differences(h / shrink, fine)) rel = std::min(rel, (fine - J).norm() / std::max(J.norm(), 1.0));
      }
      if (rel > worst_rel) {
        worst_rel = rel;
        at = p;
      }
    }
    add("4.det", "sampled free points with det J_phi <= 0 (count)", nonpos, 0,
        nonpos ? "first at " + pt(at_det) : "all " + std::to_string(free_pts.size()) + " positive");
    if (nonpos) rep.metrics.back().where = at_det;
    add("4.fd", "analytic J vs central differences, max relative error", worst_rel, 1e-6,
        std::to_string(compared) + " smooth points compared; worst at " + pt(at));
    rep.metrics.back().where = at;
  }

  // ---- 5. continuity across every cell edge (and random close pairs) ----
  {
    std::vector<std::pair<Point2, Vector2>> probes;  // point on an edge, unit normal
    auto edges_of = [&](const Ring& r) {
      for (std::size_t e = 0; e < r.size(); ++e) {
        const Point2 a = r[e], b = r[(e + 1) % r.size()];
        const Vector2 d = (b - a).normalized();
        for (int k = 0; k < 25; ++k) probes.emplace_back(a + ((k + U(rng)) / 25) * (b - a), Vector2(d.y(), -d.x()));
      }
    };
    for (const auto& s : map.steps) edges_of(s.cell);
    for (const auto& c : map.cells) edges_of(c.ring);
    for (int t = 0; t < 4000; ++t) {
      const double a = 2 * M_PI * U(rng);
      probes.emplace_back(fbox.min + Vector2(U(rng) * fbox.extent().x(), U(rng) * fbox.extent().y()),
                          Vector2(std::cos(a), std::sin(a)));
    }
    const double delta = 1e-7 * diam;
    double worst = 0.0, Lmax = 0.0;
    int tested = 0;
    Point2 at(0, 0);
    for (const auto& [p, nrm] : probes) {
      const Point2 a = p + 0.5 * delta * nrm, b = p - 0.5 * delta * nrm;
      if (!ev.in_free_space(a) || !ev.in_free_space(b)) continue;
      Matrix2 Ja, Jb;
      const Point2 fa = chain.phi(a, &Ja), fb = chain.phi(b, &Jb);
      const double L = 1.5 * std::max(sigma_max(Ja), sigma_max(Jb)) + 1e-3;
      Lmax = std::max(Lmax, L / 1.5);
      const double ratio = (fa - fb).norm() / (L * delta);
      ++tested;
      if (ratio > worst) {
        worst = ratio;
        at = p;
      }
    }
    std::ostringstream d;
    d << tested << " pairs " << delta << " apart; largest local Lipschitz bound L = " << Lmax
      << "; worst ratio at " << pt(at);
    add("5", "continuity: max |phi(p)-phi(q)| / (1.5 L |p-q|) across cell edges", worst, 1.0, d.str());
    rep.metrics.back().where = at;
  }

  // ---- 6. coverage and ∫|det J_phi_inv| = area(F) ----
  {
    int missing = 0;
    std::string first;
    for (std::size_t j = 0; j < target_pts.size(); ++j) {
      const Point2& q = target_pts[j];
      const Point2& p = inv_target[j];
      const bool ok = ev.in_free_space(p) && (back_target[j] - q).norm() <= 1e-9 * diam;
      if (!ok && !missing++) first = pt(q) + " -> " + pt(p);
    }
    add("6.cover", "sampled points of conv(Q)\\K without a preimage in F (count)", missing, 0,
        missing ? "first " + first : "all " + std::to_string(target_pts.size()) + " covered");
    const int m = std::max(16, o.quadrature_n);
    const double dx = qbox.extent().x() / m, dy = qbox.extent().y() / m;
    double integral = 0.0;
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) {
        const Point2 q = qbox.min + Vector2((i + 0.5) * dx, (j + 0.5) * dy);
        // a sample exactly on a collapsed edge (a bay's lid) is refined too, skipping the edge
        Matrix2 Jc;
        chain.phi_inv(q, &Jc);
        const double dc = std::abs(Jc.determinant());
        const int sub = det_subdivision(!std::isfinite(dc) || dc > kDetSingular, std::hypot(dx, dy),
                                        [&](double r) { return nearby.near_k(q, r); });
        integral += det_integral(chain, q, dx, dy, sub, [&](const Point2& s) { return ev.in_target(s); });
      }
    const double area_f = map.stats.area_free;
    const double rel = area_f > 0 ? std::abs(integral - area_f) / area_f : 1.0;
    std::ostringstream d;
    d << "midpoint rule " << m << "x" << m << ": " << integral << " vs area(F) " << area_f;
    add("6.area", "|integral |det J_phi_inv| - area(F)| / area(F), exact maps", rel, 5e-3, d.str());
    double table = 0.0;
    for (double w : map.resample.weight) table += w;
    const double rel_t = area_f > 0 ? std::abs(table - area_f) / area_f : 1.0;
    std::ostringstream dt;
    dt << "sum of the " << map.resample.weight.size() << " resampling weights: " << table;
    add("6.table", "|sum of resampling weights - area(F)| / area(F)", rel_t, 5e-3, dt.str());
  }

  // ---- 7. identity on the boundary ----
  {
    std::vector<Point2> pts;
    edge_samples(map.region, 50, {0.0}, pts);
    double worst = 0.0;
    int tested = 0;
    for (const auto& p : pts) {
      if (runtime::distance_to_ring(map.hull, p) > 1e-12 * diam) continue;  // inside a bay mouth
      ++tested;
      worst = std::max(worst, (chain.phi(p) - p).norm() / diam);
    }
    add("7", "identity on the boundary: max |phi(p) - p| / diam(Q) on the boundary of Q and conv(Q)", worst, 1e-9,
        std::to_string(tested) + " boundary points");
  }

  // ---- 8. cond(J) distribution, beside the puncture estimate ----
  rep.condition = condition_report(map, chain, cond_points, conds);
  add_condition_metrics(rep.condition, add);
  return rep;
}

}  // namespace diffeomap::mapcompiler
