#pragma once
// The midpoint rule for ∫|det Jφ⁻¹| over one cell of a grid of conv(Q), shared by the resampling
// table (tabulate.cpp) and check's item 6.area (check.cpp). |det Jφ⁻¹| ~ 1/ρ next to a collapse
// point and is unbounded on a collapsed edge (the lid of a bay), so cells there are integrated on
// a sub-grid that skips the collapsed set: finest where the singularity is in or next to the cell,
// coarser a little farther, where the integrand only varies (the graded rule keeps the cost per
// collapse point at a few thousand evaluations, measured in docs/performance.md).

#include <Eigen/LU>
#include <cmath>

#include "diffeomap/runtime/elementary.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::mapcompiler {

/// Sub-grid sides of the graded rule.
inline constexpr int kDetSubdivisionNear = 24;  ///< singular cells and cells within one diagonal of K
inline constexpr int kDetSubdivisionFar = 8;    ///< cells within kDetFarDiagonals diagonals of K
/// How far (in cell diagonals) from a collapse point a cell is still refined.
inline constexpr double kDetFarDiagonals = 2.5;
/// |det Jφ⁻¹| above this is taken as the collapsed set itself and left out of the sum.
inline constexpr double kDetSingular = 1e8;

/// The sub-grid side for a cell: `singular` when |det Jφ⁻¹| at its centre is not finite or above
/// kDetSingular; near(r) tells whether a collapse point lies within r of the centre.
template <class NearK>
int det_subdivision(bool singular, double diagonal, NearK&& near) {
  if (singular || near(diagonal)) return kDetSubdivisionNear;
  if (near(kDetFarDiagonals * diagonal)) return kDetSubdivisionFar;
  return 1;
}

/// ∫|det Jφ⁻¹| over the cell of centre c and sides dx × dy by the midpoint rule on sub × sub
/// points, leaving out those where in_domain is false and the collapsed set. Unit².
template <class InDomain>
double det_integral(const runtime::MapChain& chain, const Point2& c, double dx, double dy, int sub,
                    InDomain&& in_domain) {
  double sum = 0.0;
  for (int b = 0; b < sub; ++b)
    for (int a = 0; a < sub; ++a) {
      const Point2 q = c + Vector2(((a + 0.5) / sub - 0.5) * dx, ((b + 0.5) / sub - 0.5) * dy);
      if (!in_domain(q)) continue;
      Matrix2 J;
      chain.phi_inv(q, &J);
      const double d = std::abs(J.determinant());
      if (std::isfinite(d) && d <= kDetSingular) sum += d;
    }
  return sum / (sub * sub) * dx * dy;
}

}  // namespace diffeomap::mapcompiler
