#pragma once
/// @file fusion.hpp
/// How neighbours fuse their maps, synchronously, once a step (FusionRule): the paper's consensus
/// (eq. 19-20) or the sharing of this step's observations (the default: it scales, and finds more
/// targets in the simulator; docs/runtime.md has the numbers).
/// Lengths in the map's unit (km for planar km maps, m for metre and geographic maps).

#include <cstdint>
#include <memory>
#include <vector>

#include "diffeomap/runtime/probability_map.hpp"
#include "diffeomap/runtime/sensor.hpp"

namespace diffeomap::runtime {

/// How neighbours fuse their maps.
/// The default is `observations`: it scales (O(N·k·FoV) a step, against O(N·k·touched cells)) and
/// finds more targets in the simulator (docs/runtime.md has the numbers); `consensus` is the
/// paper's rule, kept for reproducing it.
enum class FusionRule : std::uint8_t {
  consensus,     ///< the paper's eq. 19-20: TP_i ← Σ_j ω_ij TP_j over the cells where the
                 ///< neighbourhood's maps differ (cost O(N·k·cells touched so far))
  observations,  ///< default: each UAV applies its neighbours' sensor outcomes of this step with
                 ///< the same Bayes update (decentralised Bayesian fusion) and merges their
                 ///< found-target lists; cost O(N·k·FoV), independent of how much was searched
};

/// What one exchange sees: per UAV, its neighbours within R_C (positions at the start of the
/// exchange), the cells it looked at this step and their outcomes.
struct Exchange {
  const std::vector<std::vector<int>>& neighbours;
  const std::vector<std::vector<FovCell>>& seen;
  const std::vector<std::vector<std::uint8_t>>& outcomes;
  const SensorParams& sensor;
};

/// A fusion rule. Not thread-safe (it keeps scratch space).
class Fusion {
 public:
  virtual ~Fusion() = default;
  /// Fuses every UAV's map with its neighbours'.
  /// @param maps  per UAV, its probability map
  /// @param found per UAV, the cells it knows to be found (declared by it or passed on to it)
  virtual void fuse(std::vector<ProbabilityMap>& maps, std::vector<std::vector<std::int32_t>>& found,
                    const Exchange& exchange) = 0;
  /// A copy (scratch space included).
  virtual std::shared_ptr<Fusion> clone() const = 0;
};

/// FusionRule::consensus, the paper's eq. 19-20: TP_i ← Σ_j ω_ij TP_j with ω_ii = 1 − |ζ_i|/N and
/// ω_ij = 1/N, over the cells where the neighbourhood's maps differ from the prior, from the maps
/// as they were at the start of the exchange. Cost O(N·k·cells touched so far).
class ConsensusFusion final : public Fusion {
 public:
  void fuse(std::vector<ProbabilityMap>& maps, std::vector<std::vector<std::int32_t>>& found,
            const Exchange& exchange) override;
  std::shared_ptr<Fusion> clone() const override { return std::make_shared<ConsensusFusion>(*this); }

 private:
  struct Pending {
    std::vector<std::int32_t> cell;
    std::vector<double> tp;
    std::vector<std::uint8_t> flags;
  };
  void gather(const std::vector<ProbabilityMap>& maps, int uav, const std::vector<int>& neighbours);
  std::vector<int> stamp_;  // per cell: the mark of the last gather that visited it
  int stamp_counter_ = 0;
  std::vector<Pending> pending_;  // per UAV: the values it takes once every UAV has gathered
};

/// FusionRule::observations: each UAV applies its neighbours' sensor outcomes of this step with
/// the same Bayes update (decentralised Bayesian fusion) and merges their found-target lists.
/// Cost O(N·k·FoV), independent of how much was searched.
class ObservationFusion final : public Fusion {
 public:
  void fuse(std::vector<ProbabilityMap>& maps, std::vector<std::vector<std::int32_t>>& found,
            const Exchange& exchange) override;
  std::shared_ptr<Fusion> clone() const override { return std::make_shared<ObservationFusion>(*this); }
};

}  // namespace diffeomap::runtime
