// `check`: every property of the contract (transformation.md §6), measured on fixed-seed samples.
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "diffeomap/geometry.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/runtime/elementary.hpp"
#include "diffeomap/runtime/free_space.hpp"
#include "check_condition.hpp"
#include "check_internal.hpp"
#include "det_integral.hpp"
#include "map_domain.hpp"
#include "parallel.hpp"
#include "singular_values.hpp"

namespace diffeomap::mapcompiler {
namespace check_detail {

bool finite(const Point2& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

/// Appends a failing point while CheckMetric::failing has room.
void add_failing(std::vector<Point2>& failing, const Point2& p) {
  if (failing.size() < kMaxFailingPoints) failing.push_back(p);
}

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

/// A measured property: `value` against `limit` (value ≤ limit passes).
CheckMetric metric(std::string id, std::string name, double value, double limit, std::string detail,
                   bool informational = false) {
  CheckMetric m;
  m.id = std::move(id);
  m.name = std::move(name);
  m.value = value;
  m.limit = limit;
  m.pass = value <= limit;
  m.informational = informational;
  m.detail = std::move(detail);
  return m;
}

/// out[i] = f(in[i]) for every i, on `threads` threads.
template <class F>
std::vector<Point2> images(const std::vector<Point2>& in, int threads, F f) {
  std::vector<Point2> out(in.size(), Point2(0.0, 0.0));
  parallel_for(static_cast<int>(in.size()), threads, [&](int i) {
    out[static_cast<std::size_t>(i)] = f(in[static_cast<std::size_t>(i)]);
  });
  return out;
}

/// Target samples on circles around collapse point k, where φ⁻¹ blows up (appended to s.target).
void collapse_samples(const Measured& m, int k, std::mt19937& rng, Samples& s) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Point2& centre = m.map.collapse_points[static_cast<std::size_t>(k)];
  for (double r : kCollapseRadii)
    for (int a = 0; a < kCollapseCirclePoints; ++a) {
      const double t = 2 * kPi * (a + U(rng)) / kCollapseCirclePoints;
      const Point2 q = centre + r * m.diam * Vector2(std::cos(t), std::sin(t));
      if (!m.ev.in_target(q)) continue;
      s.target.push_back(q);
      s.target_collapse.push_back(k);
    }
}

/// Jittered uniform samples of bbox(F) ∩ F and bbox(conv(Q)) ∩ conv(Q) \ K (n × n each), then
/// samples close to every obstacle, where the maps stretch most, and around every collapse
/// point, where φ⁻¹ blows up; with their exact images.
Samples draw_samples(const Measured& m, int per_side, std::mt19937& rng, int threads) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Box2 fbox = bounding_box(m.map.region), qbox = bounding_box(m.map.hull);
  const double diam = m.diam;
  Samples s;
  const int n = grid_side(per_side);  // kGridDraws draws a cell, below
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Point2 p = fbox.min + Vector2((i + U(rng)) / n * fbox.extent().x(), (j + U(rng)) / n * fbox.extent().y());
      if (m.ev.in_free_space(p)) s.free.push_back(p);
      const Point2 q = qbox.min + Vector2((i + U(rng)) / n * qbox.extent().x(), (j + U(rng)) / n * qbox.extent().y());
      if (m.ev.in_target(q)) s.target.push_back(q);
    }
  s.uniform_free = s.free.size();
  std::vector<Point2> near;
  for (const auto& ob : m.map.obstacles) edge_samples(ob, 40, {1e-7 * diam, 1e-4 * diam, 1e-2 * diam}, near);
  // A sample offset from one obstacle can land on the boundary of another (a gap of exactly
  // that offset). The boundary of an obstacle is not in the open free space: φ collapses it
  // with the obstacle, so it has no round trip and no Jacobian there. Such samples are left out.
  for (const auto& p : near)
    if (m.ev.in_free_space(p) && !m.domain.on_obstacle_boundary(p, 1e-12 * diam)) s.free.push_back(p);
  s.target_collapse.assign(s.target.size(), -1);
  for (std::size_t k = 0; k < m.map.collapse_points.size(); ++k) collapse_samples(m, static_cast<int>(k), rng, s);
  // The exact images every item below needs, evaluated once: φ of the free samples and φ⁻¹ of
  // the target samples, and their round trips.
  const auto phi = [&m](const Point2& p) { return m.chain.phi(p); };
  const auto phi_inv = [&m](const Point2& q) { return m.chain.phi_inv(q); };
  const runtime::FreeSpace free_space(m.map.region, m.map.obstacles);
  s.clearance.resize(s.free.size());
  parallel_for(static_cast<int>(s.free.size()), threads, [&](int i) {
    s.clearance[static_cast<std::size_t>(i)] = free_space.clearance(s.free[static_cast<std::size_t>(i)]);
  });
  s.phi_free = images(s.free, threads, phi);
  s.inv_target = images(s.target, threads, phi_inv);
  s.back_free = images(s.phi_free, threads, phi_inv);
  s.back_target = images(s.inv_target, threads, phi);
  return s;
}

/// Item 1: φ(F) ⊂ conv(Q), φ⁻¹(conv(Q) \ K) ⊂ F.
CheckMetric containment(const Measured& m, const Samples& s, FailedSamples* failed) {
  const double diam = m.diam;
  int bad_fwd = 0, bad_inv = 0;
  std::string worst;
  std::optional<Point2> where;  // the first bad sample of F, or the first bad preimage
  std::vector<Point2> failing;
  for (std::size_t i = 0; i < s.free.size(); ++i) {
    const Point2& p = s.free[i];
    const Point2& q = s.phi_free[i];
    if (!(point_in_ring(q, m.map.hull) || runtime::distance_to_ring(m.map.hull, q) <= 1e-9 * diam)) {
      if (!bad_fwd++) {
        worst = "phi" + pt(p) + " = " + pt(q) + " outside conv(Q)";
        where = p;
      }
      add_failing(failing, p);
      if (failed) failed->free[i] = 1;
    }
  }
  for (std::size_t j = 0; j < s.target.size(); ++j) {
    const Point2& q = s.target[j];
    const Point2& p = s.inv_target[j];
    bool ok = point_in_ring(p, m.map.region) || runtime::distance_to_ring(m.map.region, p) <= 1e-9 * diam;
    if (m.domain.deep_in_obstacle(p, 1e-9 * diam)) ok = false;
    if (ok) continue;
    if (failed) failed->target[j] = 1;
    if (!bad_inv++ && !bad_fwd) {
      worst = "phi_inv" + pt(q) + " = " + pt(p) + " not in F";
      if (finite(p)) where = p;
    }
    if (finite(p)) add_failing(failing, p);
  }
  CheckMetric out =
      metric("1", "samples mapped outside the codomain / preimages outside F (count)", bad_fwd + bad_inv, 0,
             worst.empty() ? "phi(F) in conv(Q): all " + std::to_string(s.free.size()) +
                                 "; phi_inv(conv(Q)\\K) in F: all " + std::to_string(s.target.size())
                           : worst);
  out.where = where;
  out.failing = std::move(failing);
  return out;
}

/// Item 2a: backward error |φ(φ⁻¹(q)) − q| at sampled q of conv(Q) at least
/// kBackwardMinDistance·diam from K: φ⁻¹ may amplify rounding next to a puncture, φ then lands
/// back on q.
CheckMetric backward_round_trip(const Measured& m, const Samples& s, FailedSamples* failed) {
  const double diam = m.diam;
  double worst_back = 0.0;
  Point2 at_back(0, 0), preimage(0, 0);
  std::vector<Point2> failing;  // preimages of the samples over the limit
  int tested_back = 0;
  for (std::size_t j = 0; j < s.target.size(); ++j) {
    const Point2& q = s.target[j];
    if (m.domain.near_k(q, kBackwardMinDistance * diam)) continue;
    ++tested_back;
    const double e = (s.back_target[j] - q).norm() / diam;
    if (!(e <= kBackwardLimit) && failed) failed->target[j] = 1;
    if (!(e <= kBackwardLimit) && finite(s.inv_target[j])) add_failing(failing, s.inv_target[j]);
    if (!(e <= worst_back)) {
      worst_back = std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
      at_back = q;
      preimage = s.inv_target[j];
    }
  }
  CheckMetric out =
      metric("2.backward", "backward error |phi(phi_inv(q)) - q| / diam(Q), exact maps", worst_back, kBackwardLimit,
             std::to_string(tested_back) + " samples of conv(Q) at least " + num(kBackwardMinDistance) +
                 "·diam from K; worst at " + pt(at_back));
  // The worst sample's preimage in F: where the maps along its path are to blame.
  if (finite(preimage)) out.where = preimage;
  out.failing = std::move(failing);
  return out;
}

/// Item 2b: forward round trip |φ⁻¹(φ(p)) − p|: ≤ kForwardLimit·diam where c(p) = dist(p, ∂F) is
/// at least kForwardFarDistance·diam; closer to ∂F, ≤ kForwardNearFraction·c(p) and back in F.
/// The ratio to the allowed error is what is reported (≤ 1 passes).
CheckMetric forward_round_trip(const Measured& m, const Samples& s, FailedSamples* failed) {
  const double diam = m.diam;
  double worst_ratio = 0.0, worst_far = 0.0;
  Point2 at(0, 0);
  int near = 0, outside = 0;
  std::vector<Point2> failing;
  for (std::size_t i = 0; i < s.free.size(); ++i) {
    const Point2& p = s.free[i];
    const Point2& back = s.back_free[i];
    const double e = (back - p).norm();
    const double c = s.clearance[i];
    const bool far = c >= kForwardFarDistance * diam;
    const double allowed = contract::forward_bound(c, diam);
    const bool lost = !far && !m.ev.in_free_space(back);  // near ∂F, the round trip must stay in F
    if (!far) {
      ++near;
      if (lost) ++outside;
    } else if (std::isfinite(e)) {
      worst_far = std::max(worst_far, e / diam);
    }
    const double ratio = std::isfinite(e) ? (lost ? std::max(1.5, e / allowed) : e / allowed)
                                          : std::numeric_limits<double>::infinity();
    if (!(ratio <= 1.0)) {
      add_failing(failing, p);
      if (failed) failed->free[i] = 1;
    }
    if (!(ratio <= worst_ratio)) {
      worst_ratio = ratio;
      at = p;
    }
  }
  std::ostringstream d;
  d << "error over its bound (" << kForwardLimit << "·diam where dist(p, dF) >= " << kForwardFarDistance
    << "·diam, else " << kForwardNearFraction << "·dist(p, dF) and back in F); " << s.free.size()
    << " samples, " << near << " near dF (" << outside << " back outside F); worst far error "
    << worst_far << "·diam; worst at " << pt(at);
  CheckMetric out =
      metric("2.forward", "forward round trip |phi_inv(phi(p)) - p| over its bound, exact maps", worst_ratio, 1.0, d.str());
  out.where = at;
  out.failing = std::move(failing);
  return out;
}

/// Item 3: the tables against the exact maps, φ at the free samples and φ⁻¹ at the target ones.
std::vector<CheckMetric> table_accuracy(const Measured& m, const Samples& s) {
  const double diam = m.diam;
  std::vector<double> ef, ei;
  std::vector<Point2> failing_phi, failing_inv;  // points of F whose table error is over the p99 limit
  ef.reserve(s.free.size());
  for (std::size_t i = 0; i < s.free.size(); ++i) {
    const auto t = m.ev.phi(s.free[i], false);
    ef.push_back(t ? (*t - s.phi_free[i]).norm() / diam : std::numeric_limits<double>::infinity());
    if (!(ef.back() <= contract::kTableP99Error)) add_failing(failing_phi, s.free[i]);
  }
  for (std::size_t j = 0; j < s.target.size(); ++j) {
    const auto t = m.ev.phi_inv(s.target[j], false);
    ei.push_back(t ? (*t - s.inv_target[j]).norm() / diam : std::numeric_limits<double>::infinity());
    if (!(ei.back() <= contract::kTableP99Error) && finite(s.inv_target[j])) add_failing(failing_inv, s.inv_target[j]);
  }
  const auto worst = [](const std::vector<double>& e, const std::vector<Point2>& at) {
    const auto it = std::max_element(e.begin(), e.end());
    return std::pair{it == e.end() ? 0.0 : *it, it == e.end() ? std::optional<Point2>{} : std::optional{at[static_cast<std::size_t>(it - e.begin())]}};
  };
  const auto [mf, at_f] = worst(ef, s.free);
  const auto [mi, at_i] = worst(ei, s.inv_target);
  std::vector<CheckMetric> out = {
      metric("3.phi.max", "table vs exact, phi, max error / diam(Q)", mf, contract::kTableMaxError,
             at_f ? "worst at " + pt(*at_f) : ""),
      metric("3.phi.p99", "table vs exact, phi, 99th percentile / diam(Q)", quantile(ef, 0.99), contract::kTableP99Error, ""),
      metric("3.inv.max", "table vs exact, phi_inv, max error / diam(Q)", mi, contract::kTableMaxError,
             at_i ? "worst at the preimage " + pt(*at_i) : ""),
      metric("3.inv.p99", "table vs exact, phi_inv, 99th percentile / diam(Q)", quantile(ei, 0.99),
             contract::kTableP99Error, "")};
  // Where a table misses, the maps are steep: the failing samples (and their preimages) blame them.
  for (int k : {0, 1}) {
    out[static_cast<std::size_t>(k)].failing = failing_phi;
    out[static_cast<std::size_t>(k)].where = at_f;
    out[static_cast<std::size_t>(k) + 2].failing = failing_inv;
    out[static_cast<std::size_t>(k) + 2].where = at_i && finite(*at_i) ? at_i : std::nullopt;
  }
  return out;
}

/// Item 4's metrics, and cond(Jφ) at the uniform samples where det J > 0 (for item 8).
struct JacobianCheck {
  std::vector<CheckMetric> metrics;
  std::vector<double> conds;        ///< cond(Jφ) …
  std::vector<Point2> cond_points;  ///< … at these uniform samples
  std::vector<Point2> nonpositive;  ///< samples with det Jφ ≤ 0 (CheckMetric::failing)
};

/// Fourth-order central differences of φ at p with step `step` (unit) into `fd`; false when a
/// stencil point leaves F or the piece of the chain that p lies in (signature `sig`).
bool central_differences(const Measured& m, const Point2& p, std::uint64_t sig, double step, Matrix2& fd) {
  for (int k = 0; k < 2; ++k) {
    Vector2 e = Vector2::Zero();
    e[k] = step;
    const Point2 a = p + e, b = p - e, a2 = p + 2 * e, b2 = p - 2 * e;
    for (const Point2* s : {&a, &b, &a2, &b2})
      if (!m.ev.in_free_space(*s) || m.chain.signature(*s) != sig) return false;
    fd.col(k) = (8.0 * (m.chain.phi(a) - m.chain.phi(b)) - (m.chain.phi(a2) - m.chain.phi(b2))) / (12 * step);
  }
  return true;
}

/// Item 4.fd's steps: 1e-6·diam(Q) (where the round-off of the five-point differences is about
/// 1e-10 relative) and that step divided by these factors (round-off at most 16× more, still 300×
/// under the limit; truncation 4⁸ = 65536× less).
constexpr double kDifferenceStep = 1e-6;
constexpr double kDifferenceShrinks[] = {4.0, 16.0};

/// Item 4 at one sample: Jφ, and the closest relative match of the differences to it.
struct JacobianSample {
  Matrix2 J = Matrix2::Zero();
  double det = 0.0;
  bool compared = false;  ///< the differences could be taken (no kink or ∂F within the stencil)
  double rel = 0.0;       ///< |fd − J| / max(|J|, 1), the closest of the three steps
};

JacobianSample jacobian_sample(const Measured& m, const Point2& p, double h) {
  JacobianSample out;
  m.chain.phi(p, &out.J);
  out.det = out.J.determinant();
  if (!(out.det > 0.0)) return out;
  const std::uint64_t sig = m.chain.signature(p);
  Matrix2 fd;
  if (!central_differences(m, p, sig, h, fd)) return out;
  out.compared = true;
  // The differences' own error is (h/ℓ)⁴ truncation, ℓ the scale on which φ bends (down to the
  // distance to a collapsed obstacle), plus ε·|φ|/h round-off. At one fixed step the truncation
  // near thin features reaches the limit by itself; shrinking the step only where the limit is
  // passed made the reported maximum the largest error left just under the limit. Every point is
  // measured at the three steps, and the closest match counts: a right J is matched at one of
  // them, a wrong one at none (the differences converge to the true derivative).
  const double scale = std::max(out.J.norm(), 1.0);
  out.rel = (fd - out.J).norm() / scale;
  for (double shrink : kDifferenceShrinks) {
    Matrix2 fine;
    if (central_differences(m, p, sig, h / shrink, fine)) out.rel = std::min(out.rel, (fine - out.J).norm() / scale);
  }
  return out;
}

/// Item 4: det Jφ > 0; the analytic Jφ against central differences away from kinks. The samples
/// are measured on `threads` threads and reduced in sample order.
JacobianCheck jacobian_check(const Measured& m, const Samples& s, int threads) {
  const double h = kDifferenceStep * m.diam;
  std::vector<JacobianSample> measured(s.free.size());
  parallel_for(static_cast<int>(s.free.size()), threads, [&](int k) {
    measured[static_cast<std::size_t>(k)] = jacobian_sample(m, s.free[static_cast<std::size_t>(k)], h);
  });
  JacobianCheck out;
  int nonpos = 0, compared = 0;
  double worst_rel = 0.0;
  Point2 at(0, 0), at_det(0, 0);
  for (std::size_t k = 0; k < s.free.size(); ++k) {
    const Point2& p = s.free[k];
    const JacobianSample& x = measured[k];
    if (!(x.det > 0.0)) {
      if (!nonpos++) at_det = p;
      add_failing(out.nonpositive, p);
      continue;
    }
    if (k < s.uniform_free) {
      out.conds.push_back(condition_number(x.J));
      out.cond_points.push_back(p);
    }
    if (!x.compared) continue;
    ++compared;
    if (x.rel > worst_rel) {
      worst_rel = x.rel;
      at = p;
    }
  }
  CheckMetric det = metric("4.det", "sampled free points with det J_phi <= 0 (count)", nonpos, 0,
                           nonpos ? "first at " + pt(at_det) : "all " + std::to_string(s.free.size()) + " positive");
  if (nonpos) det.where = at_det;
  det.failing = std::move(out.nonpositive);
  CheckMetric fd = metric("4.fd", "analytic J vs central differences, max relative error", worst_rel,
                          contract::kJacobianRelError,
                          std::to_string(compared) + " smooth points compared; worst at " + pt(at));
  fd.where = at;
  out.metrics = {std::move(det), std::move(fd)};
  return out;
}

/// Item 5's probes per edge of a cell, and at random in bbox(Q).
constexpr int kProbesPerEdge = 25;
constexpr int kRandomProbes = 4000;

/// Probes along the edges of a ring, jittered from `rng` (appended to `out`).
void edge_probes(const Ring& r, std::mt19937& rng, std::vector<Probe>& out) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (std::size_t e = 0; e < r.size(); ++e) {
    const Point2 a = r[e], b = r[(e + 1) % r.size()];
    const Vector2 d = (b - a).normalized();
    for (int k = 0; k < kProbesPerEdge; ++k) {
      Probe p;
      p.at = a + ((k + U(rng)) / kProbesPerEdge) * (b - a);
      p.normal = Vector2(d.y(), -d.x());
      out.push_back(p);
    }
  }
}

/// Item 5's probes: across every edge of every elementary map's cell and of the partition's
/// cells, and at random. Draws from `rng`.
std::vector<Probe> draw_probes(const Measured& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Box2 fbox = bounding_box(m.map.region);
  std::vector<Probe> probes;
  std::size_t edges = 0;
  for (const auto& step : m.map.steps) edges += step.cell.size();
  for (const auto& c : m.map.cells) edges += c.ring.size();
  probes.reserve(edges * kProbesPerEdge + kRandomProbes);
  for (const auto& step : m.map.steps) edge_probes(step.cell, rng, probes);
  for (const auto& c : m.map.cells) edge_probes(c.ring, rng, probes);
  for (int t = 0; t < kRandomProbes; ++t) {
    const double a = 2 * kPi * U(rng);
    Probe p;
    p.at = fbox.min + Vector2(U(rng) * fbox.extent().x(), U(rng) * fbox.extent().y());
    p.normal = Vector2(std::cos(a), std::sin(a));
    probes.push_back(p);
  }
  return probes;
}

/// Measures one probe (its `tested`, `ratio` and `lipschitz`).
void measure_probe(const Measured& m, Probe& probe) {
  const double delta = kContinuityGap * m.diam;
  const Point2 a = probe.at + 0.5 * delta * probe.normal, b = probe.at - 0.5 * delta * probe.normal;
  probe.tested = m.ev.in_free_space(a) && m.ev.in_free_space(b);
  if (!probe.tested) return;
  Matrix2 Ja, Jb;
  const Point2 fa = m.chain.phi(a, &Ja), fb = m.chain.phi(b, &Jb);
  probe.lipschitz = std::max(sigma_max(Ja), sigma_max(Jb));
  probe.ratio = (fa - fb).norm() / ((contract::kContinuitySafety * probe.lipschitz + kLipschitzFloor) * delta);
}

/// Measures the probes `which` (indices into probes) on `threads` threads.
void measure_probes(const Measured& m, std::vector<Probe>& probes, const std::vector<std::size_t>& which, int threads) {
  parallel_for(static_cast<int>(which.size()), threads,
               [&](int k) { measure_probe(m, probes[which[static_cast<std::size_t>(k)]]); });
}

/// Item 5: continuity across every cell edge (and random close pairs), from measured probes.
CheckMetric continuity(const Measured& m, const std::vector<Probe>& probes) {
  double worst = 0.0, Lmax = 0.0;
  int tested = 0;
  Point2 at(0, 0);
  for (const Probe& p : probes) {
    if (!p.tested) continue;
    ++tested;
    Lmax = std::max(Lmax, (contract::kContinuitySafety * p.lipschitz + kLipschitzFloor) / contract::kContinuitySafety);
    if (p.ratio > worst) {
      worst = p.ratio;
      at = p.at;
    }
  }
  std::ostringstream d;
  d << tested << " pairs " << kContinuityGap * m.diam << " apart; largest local Lipschitz bound L = " << Lmax
    << "; worst ratio at " << pt(at);
  CheckMetric out = metric("5", "continuity: max |phi(p)-phi(q)| / (1.5 L |p-q|) across cell edges", worst,
                           contract::kContinuityRatio, d.str());
  out.where = at;
  return out;
}

/// Item 5 in full: draws the probes from `rng` and measures every one.
CheckMetric continuity(const Measured& m, std::mt19937& rng, int threads, std::vector<Probe>& probes) {
  probes = draw_probes(m, rng);
  std::vector<std::size_t> all(probes.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  measure_probes(m, probes, all, threads);
  return continuity(m, probes);
}

/// Item 6, coverage: sampled points of conv(Q) \ K whose preimage is not in F or does not map back.
CheckMetric coverage(const Measured& m, const Samples& s, FailedSamples* failed) {
  int missing = 0;
  std::string first;
  std::optional<Point2> where;  // the first finite preimage of an uncovered sample
  std::vector<Point2> failing;  // the uncovered samples' finite preimages: the maps on their paths are to blame
  for (std::size_t j = 0; j < s.target.size(); ++j) {
    const Point2& q = s.target[j];
    const Point2& p = s.inv_target[j];
    const bool ok = m.ev.in_free_space(p) && (s.back_target[j] - q).norm() <= 1e-9 * m.diam;
    if (ok) continue;
    if (failed) failed->target[j] = 1;
    if (!missing++) first = pt(q) + " -> " + pt(p);
    if (!finite(p)) continue;
    if (!where) where = p;
    add_failing(failing, p);
  }
  CheckMetric out = metric("6.cover", "sampled points of conv(Q)\\K without a preimage in F (count)", missing, 0,
                           missing ? "first " + first : "all " + std::to_string(s.target.size()) + " covered");
  out.where = where;
  out.failing = std::move(failing);
  return out;
}

/// Item 6, area: ∫|det Jφ⁻¹| over conv(Q) (midpoint rule on quadrature_n² cells, refined next to
/// K) against area(F).
CheckMetric area_integral(const Measured& m, int quadrature_n, int threads) {
  const Box2 qbox = bounding_box(m.map.hull);
  const int n = std::max(16, quadrature_n);
  const double dx = qbox.extent().x() / n, dy = qbox.extent().y() / n;
  // Each quadrature cell on its own, then summed in row order: the same sum on any thread count.
  std::vector<double> cells(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0.0);
  parallel_for(n, threads, [&](int j) {
    for (int i = 0; i < n; ++i) {
      const Point2 q = qbox.min + Vector2((i + 0.5) * dx, (j + 0.5) * dy);
      // a sample exactly on a collapsed edge (a bay's lid) is refined too, skipping the edge
      Matrix2 Jc;
      m.chain.phi_inv(q, &Jc);
      const double dc = std::abs(Jc.determinant());
      const int sub = det_subdivision(!std::isfinite(dc) || dc > kDetSingular, std::hypot(dx, dy),
                                      [&](double r) { return m.domain.near_k(q, r); });
      cells[static_cast<std::size_t>(j) * static_cast<std::size_t>(n) + static_cast<std::size_t>(i)] =
          det_integral(m.chain, q, dx, dy, sub, [&](const Point2& s) { return m.ev.in_target(s); });
    }
  });
  double integral = 0.0;
  for (const double c : cells) integral += c;
  const double area_f = m.map.stats.area_free;
  const double rel = area_f > 0 ? std::abs(integral - area_f) / area_f : 1.0;
  std::ostringstream d;
  d << "midpoint rule " << n << "x" << n << ": " << integral << " vs area(F) " << area_f;
  return metric("6.area", "|integral |det J_phi_inv| - area(F)| / area(F), exact maps", rel,
                contract::kAreaRelError, d.str());
}

/// Item 6, the resampling table: its weights sum to area(F).
CheckMetric resampling_area(const formats::DmapFile& map) {
  double table = 0.0;
  for (double w : map.resample.weight) table += w;
  const double area_f = map.stats.area_free;
  const double rel_t = area_f > 0 ? std::abs(table - area_f) / area_f : 1.0;
  std::ostringstream dt;
  dt << "sum of the " << map.resample.weight.size() << " resampling weights: " << table;
  return metric("6.table", "|sum of resampling weights - area(F)| / area(F)", rel_t,
                contract::kResampleAreaRelError, dt.str());
}

/// Item 7: φ is the identity on ∂Q ∩ ∂conv(Q).
CheckMetric boundary_identity(const Measured& m) {
  std::vector<Point2> pts;
  edge_samples(m.map.region, 50, {0.0}, pts);
  double worst = 0.0;
  int tested = 0;
  for (const auto& p : pts) {
    if (runtime::distance_to_ring(m.map.hull, p) > 1e-12 * m.diam) continue;  // inside a bay mouth
    ++tested;
    worst = std::max(worst, (m.chain.phi(p) - p).norm() / m.diam);
  }
  return metric("7", "identity on the boundary: max |phi(p) - p| / diam(Q) on the boundary of Q and conv(Q)", worst,
                contract::kBoundaryIdentity, std::to_string(tested) + " boundary points");
}

/// Contract item 8's metrics: cond(Jφ) p99 and its ratio to the puncture estimate's p99.
std::vector<CheckMetric> condition_metrics(const ConditionReport& c) {
  std::ostringstream d;
  d << "median " << c.measured.p50 << ", p99 " << c.measured.p99 << ", p99.9 " << c.measured.p999 << ", max " << c.measured.max << " over "
    << c.measured.samples << " uniform samples (cond grows like r0/d next to a point-collapsed piece)";
  std::ostringstream e;
  e << "puncture estimate max(1, L/(4 pi d)): median " << c.estimate.p50 << ", p99 " << c.estimate.p99 << ", max "
    << c.estimate.max;
  return {metric("8", "cond(J_phi) 99th percentile (aim <= 50; informational)", c.measured.p99,
                 contract::kConditionP99Aim, d.str(), true),
          metric("8.ratio",
                 "cond(J_phi) p99 / puncture-estimate p99 (aim: <= 2 typical, <= 4 every map; informational)",
                 c.p99_ratio, contract::kConditionRatioAim, e.str(), true)};
}

void append(std::vector<CheckMetric>& to, std::vector<CheckMetric> more) {
  for (auto& x : more) to.push_back(std::move(x));
}

/// Whether one of the exact maps' items 1 and 2 in `rep` fails (the table items do not count).
bool exact_items_fail(const CheckReport& rep) {
  return std::any_of(rep.metrics.begin(), rep.metrics.end(), [](const CheckMetric& x) {
    return !x.pass && !x.informational && !is_table_item(x.id);
  });
}

/// The exact maps' items 1 and 2 of the samples, in contract order.
void round_trip_items(const Measured& m, const Samples& s, CheckReport& rep, FailedSamples* failed) {
  rep.metrics.push_back(containment(m, s, failed));
  rep.metrics.push_back(backward_round_trip(m, s, failed));
  rep.metrics.push_back(forward_round_trip(m, s, failed));
}

double map_diameter(const formats::DmapFile& map) {
  return map.stats.diameter > 0 ? map.stats.diameter : bounding_box(map.hull).extent().norm();
}

CheckReport check_map_remembering(const formats::DmapFile& map, const CheckOptions& o, CheckMemory* memory) {
  const MapEvaluator ev(map);
  const MapDomain domain(map);
  const Measured m{map, ev, ev.chain(), domain, map_diameter(map)};
  std::mt19937 rng(o.seed);  // the samples draw first, then item 5's probes
  Samples s = draw_samples(m, o.samples_per_side, rng, o.threads);
  CheckReport rep;
  rep.free_samples = static_cast<int>(s.free.size());
  rep.target_samples = static_cast<int>(s.target.size());
  const bool exact = o.scope != CheckScope::tables, tables = o.scope != CheckScope::exact;
  if (exact) round_trip_items(m, s, rep);
  if (tables) append(rep.metrics, table_accuracy(m, s));
  if (!exact) {
    rep.metrics.push_back(resampling_area(map));
    return rep;
  }
  // Item 5 draws its probes from rng after the samples, and item 4 draws none: measured first,
  // it is the same, and a failure of it can spare the costly items.
  std::vector<Probe> probes;
  CheckMetric continuous = continuity(m, rng, o.threads, probes);
  if (o.skip_costly_after_failure && (!continuous.pass || exact_items_fail(rep))) {
    rep.metrics.push_back(std::move(continuous));
    rep.metrics.push_back(coverage(m, s));
    rep.metrics.push_back(boundary_identity(m));
  } else {
    JacobianCheck jacobian = jacobian_check(m, s, o.threads);
    append(rep.metrics, std::move(jacobian.metrics));
    rep.metrics.push_back(std::move(continuous));
    rep.metrics.push_back(coverage(m, s));
    rep.metrics.push_back(area_integral(m, o.quadrature_n, o.threads));
    if (tables) rep.metrics.push_back(resampling_area(map));
    rep.metrics.push_back(boundary_identity(m));
    rep.condition = condition_report(map, m.chain, jacobian.cond_points, jacobian.conds);
    append(rep.metrics, condition_metrics(rep.condition));
  }
  if (memory) remember(map, o, std::move(s), std::move(probes), *memory);
  return rep;
}

}  // namespace check_detail

using namespace check_detail;

CheckReport check_map(const formats::DmapFile& map, const CheckOptions& o) {
  return check_map_remembering(map, o, nullptr);
}

CheckReport check_map(const formats::DmapFile& map, const CheckOptions& o, CheckMemory& memory) {
  if (o.scope == CheckScope::tables) return check_map(map, o);
  return check_map_remembering(map, o, &memory);
}

}  // namespace diffeomap::mapcompiler
