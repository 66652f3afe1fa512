#pragma once
/// @file contract.hpp
/// The limits of the transformation contract (design notes transformation.md §6; the table in
/// docs/transformation.md §5), named once: `mapcompiler check` measures against them, the
/// compiler's construction aims inside them and the runtime's table lookup keeps them. Lengths
/// are fractions of diam(Q) unless a name says otherwise; a test checks the docs' table against
/// these values (tests/mapcompiler/test_contract_limits.cpp).

namespace diffeomap::contract {

// ---- item 2: exact round trip (revised 2026-12-16) ----
// Next to an obstacle that ends as a puncture cond(Jφ) grows like 1/dist, and φ⁻¹ amplifies the
// rounding of φ(p) by that factor: the bounds ask for what double precision can give.

/// 2a: the backward error |φ(φ⁻¹(q)) − q| is bounded by this fraction of diam(Q) …
inline constexpr double kBackwardLimit = 1e-10;
/// … at sampled q of conv(Q) at least this fraction of diam(Q) from every collapse point.
inline constexpr double kBackwardMinDistance = 1e-6;
/// 2b: the forward round trip |φ⁻¹(φ(p)) − p| is bounded by this fraction of diam(Q) …
inline constexpr double kForwardLimit = 1e-9;
/// … where dist(p, ∂F) is at least this fraction of diam(Q);
inline constexpr double kForwardFarDistance = 1e-4;
/// closer to ∂F, by this fraction of dist(p, ∂F), and φ⁻¹(φ(p)) must lie in F.
inline constexpr double kForwardNearFraction = 0.5;
/// 2b's bound on |φ⁻¹(φ(p)) − p| for a point at `dist_to_boundary` = dist(p, ∂F) (unit) in a
/// map of diameter `diam` (unit).
inline constexpr double forward_bound(double dist_to_boundary, double diam) {
  return dist_to_boundary >= kForwardFarDistance * diam ? kForwardLimit * diam
                                                        : kForwardNearFraction * dist_to_boundary;
}

// ---- item 3: table vs exact, φ and φ⁻¹ alike ----

/// Largest table error |table(x) − exact(x)| / diam(Q) at any sample.
inline constexpr double kTableMaxError = 1e-3;
/// 99th percentile of the table error / diam(Q).
inline constexpr double kTableP99Error = 1e-4;

// ---- item 4: the analytic Jacobian ----

/// Largest relative error ‖J_fd − J‖ / max(‖J‖, 1) of Jφ against central differences.
inline constexpr double kJacobianRelError = 1e-6;

// ---- item 5: continuity ----

/// Largest |φ(p) − φ(q)| / (kContinuitySafety · L · |p − q|) across cell edges (L the larger
/// local Lipschitz bound σmax(Jφ) of the two sides).
inline constexpr double kContinuityRatio = 1.0;
/// The margin on the local Lipschitz bound in item 5.
inline constexpr double kContinuitySafety = 1.5;

// ---- item 6: coverage and area ----

/// |∫|det Jφ⁻¹| − area(F)| / area(F) (midpoint rule on conv(Q)).
inline constexpr double kAreaRelError = 5e-3;
/// |Σ resampling weights − area(F)| / area(F).
inline constexpr double kResampleAreaRelError = 5e-3;

// ---- item 7: identity on the boundary ----

/// Largest |φ(p) − p| / diam(Q) on ∂Q ∩ ∂conv(Q).
inline constexpr double kBoundaryIdentity = 1e-9;

// ---- item 8: conditioning (informational, never fails a map) ----

/// The aim for the 99th percentile of cond(Jφ) over uniform samples of F.
inline constexpr double kConditionP99Aim = 50.0;
/// The aim for cond(Jφ) p99 over the puncture estimate's p99 on every map (≤ 2 is typical).
inline constexpr double kConditionRatioAim = 4.0;

}  // namespace diffeomap::contract
