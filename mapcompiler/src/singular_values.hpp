#pragma once
// Singular values of a 2x2 Jacobian in closed form, for the cond(Jφ) scores, the continuity
// check's Lipschitz bound and the verification's blame (one formula, used everywhere).
#include <algorithm>
#include <cmath>
#include <limits>

#include "diffeomap/types.hpp"

namespace diffeomap::mapcompiler {

/// σmax² of J: ½ (‖J‖F² + sqrt(‖J‖F⁴ − 4 det²)).
inline double sigma_max_squared(const Matrix2& J) {
  const double t = J.squaredNorm();
  const double d = J.determinant();
  return 0.5 * (t + std::sqrt(std::max(t * t - 4.0 * d * d, 0.0)));
}

/// σmax of J, the spectral norm.
inline double sigma_max(const Matrix2& J) { return std::sqrt(sigma_max_squared(J)); }

/// cond(J) = σmax/σmin = σmax²/|det J|; infinity when J is singular (or not finite).
inline double condition_number(const Matrix2& J) {
  const double d = std::abs(J.determinant());
  if (!(d > 0.0)) return std::numeric_limits<double>::infinity();
  return sigma_max_squared(J) / d;
}

}  // namespace diffeomap::mapcompiler
