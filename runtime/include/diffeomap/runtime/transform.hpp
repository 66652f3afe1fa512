#pragma once
/// @file transform.hpp
/// The abstraction the search runs on: a homeomorphism φ from the free space F onto the convex
/// transformed domain Q̂ (minus collapse points), its inverse, the Jacobian, the free-space
/// polygons for the safety step, and the Lloyd-step resampling table (paper eq. 29).
/// runtime::Map implements it from a compiled .dmap; IdentityTransform is the trivial case
/// (convex region, no obstacle) used in tests and as a reference.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "diffeomap/runtime/free_space.hpp"
#include "diffeomap/runtime/grid.hpp"
#include "diffeomap/types.hpp"

namespace diffeomap::runtime {

/// The Lloyd-step gather table for one pair (probability-map grid, density grid over Q̂).
/// Density node n is the centre ω_n of cell n of `nodes`; `source[n]` is the probability-map cell
/// that contains φ⁻¹(ω_n) (−1 when ω_n has no preimage in F or falls on a blocked cell) and
/// `weight[n]` = |det Jφ⁻¹(ω_n)|·ΔA (unit², 0 when source is −1). Then for a density γ on the
/// probability-map cells, ∫_V γ(φ⁻¹(ω))|det Jφ⁻¹(ω)| dω ≈ Σ_{n: ω_n ∈ V} γ[source[n]]·weight[n].
struct ResamplingTable {
  CellGrid nodes;                  ///< density grid over the bounding box of Q̂
  std::vector<std::int32_t> source;///< probability-map cell of φ⁻¹(ω_n), or −1
  std::vector<double> weight;      ///< |det Jφ⁻¹(ω_n)|·ΔA, unit²

  /// Σ weight: ≈ area(F) (paper: the Jacobian-weighted mass of Q̂).
  double total_weight() const;
};

/// A transformation φ : F → Q̂ with everything the search needs. Implementations are immutable
/// after construction: every const member may be called concurrently from several threads.
/// Lengths in the map's unit (km for the samples).
class Transform {
 public:
  virtual ~Transform() = default;

  /// The free space F (region and obstacle polygons) used by the safety step.
  virtual const FreeSpace& free_space() const = 0;
  /// Bounding box of the transformed domain Q̂ = φ(F) (its closure, a convex polygon).
  virtual Box2 image_box() const = 0;
  /// φ(p), or std::nullopt when p is not in F (outside Q or inside an obstacle).
  virtual std::optional<Point2> phi(const Point2& p) const = 0;
  /// φ⁻¹(q), or std::nullopt when q is outside Q̂ (or a collapse point with no preimage).
  virtual std::optional<Point2> phi_inv(const Point2& q) const = 0;
  /// Jφ(p) = [[du/dx, du/dy], [dv/dx, dv/dy]], or std::nullopt when p is not in F.
  virtual std::optional<Matrix2> jacobian(const Point2& p) const = 0;
  /// |det Jφ⁻¹(q)|, or std::nullopt when q is outside Q̂ (0 may be returned at collapse points).
  virtual std::optional<double> det_jacobian_inv(const Point2& q) const = 0;
  /// An identifier of the map (e.g. the .dmap checksum) stored in checkpoints so that a state is
  /// never restored onto a different map.
  virtual std::string fingerprint() const = 0;

  /// Builds the gather table for a probability-map grid and a density grid over Q̂ with
  /// `side` × `side` cells (both in the map's unit). The default implementation evaluates φ⁻¹ and
  /// |det Jφ⁻¹| once per density node; it is run once per Swarm, never per step.
  /// @param cells probability-map grid (over the bounding box of Q)
  /// @param blocked per cell of `cells`, nonzero when the cell is not searchable (obstacle);
  ///        may be empty
  /// @param side  density cells along each side of image_box() (≥ 1)
  virtual ResamplingTable resampling_table(const CellGrid& cells,
                                           const std::vector<std::uint8_t>& blocked,
                                           int side) const;
};

/// φ = identity on a region with no obstacle inside (F = Q = Q̂). The safety step still sees the
/// obstacles passed in, which lets tests exercise it without a compiled map (the transform is then
/// not a homeomorphism of F, which is fine for control-law and safety tests).
class IdentityTransform final : public Transform {
 public:
  /// @param region    Q (and Q̂), a convex polygon for a meaningful Lloyd step
  /// @param obstacles polygons seen only by the safety step and the blocked-cell mask
  explicit IdentityTransform(Ring region, std::vector<Ring> obstacles = {});
  /// The axis-aligned square [0, side]² (unit) without obstacles.
  static IdentityTransform square(double side);

  const FreeSpace& free_space() const override { return free_; }
  Box2 image_box() const override { return free_.box(); }
  std::optional<Point2> phi(const Point2& p) const override;
  std::optional<Point2> phi_inv(const Point2& q) const override;
  std::optional<Matrix2> jacobian(const Point2& p) const override;
  std::optional<double> det_jacobian_inv(const Point2& q) const override;
  std::string fingerprint() const override { return fingerprint_; }

 private:
  FreeSpace free_;
  std::string fingerprint_;
};

}  // namespace diffeomap::runtime
