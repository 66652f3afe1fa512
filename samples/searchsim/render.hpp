#pragma once
/// @file render.hpp
/// Pictures of a run with cairo (PNG): trajectories in the original and the transformed domain
/// (paper Fig. 7, 9), probability-map snapshots (Fig. 8, 10) and targets found against time
/// (Fig. 11), and the frames of a run's animation. Every file is written to a temporary name and
/// renamed into place.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sim.hpp"

namespace searchsim {

/// UAV i's colour in every picture (and the KML's line styles): red, green, blue in [0, 1].
std::array<double, 3> uav_rgb(int i);

/// Trajectories up to time `t_s` in the original domain: obstacles, paths, UAVs, means, targets.
/// @throws diffeomap::Error when the file cannot be written
void draw_trajectories(const World& world, const RunResult& run, double t_s, const std::string& png);

/// The same trajectories mapped by φ into the transformed domain (obstacles collapse).
void draw_transformed(const World& world, const RunResult& run, double t_s, const std::string& png);

/// Probability-map snapshot k of the run's trace (max over UAVs of TP), with the UAVs at that time.
void draw_probability(const World& world, const RunResult& run, size_t k, const std::string& png);

/// One curve of a found-vs-time plot.
struct Curve {
  std::string label;          ///< legend text
  std::vector<double> t_s;    ///< abscissae, seconds
  std::vector<double> found;  ///< ordinates, targets found (mean over runs)
};

/// Targets found against time (Fig. 11), several curves, y axis up to `targets`.
void draw_found_vs_time(const std::vector<Curve>& curves, int targets, const std::string& title,
                        const std::string& png);

/// Draws the frames of a run's animation (`searchsim run --video`): the probability map (max over
/// UAVs, colour ramp scaled to its maximum), obstacles, the paths flown so far, every UAV's field
/// of view, the targets (green once found, red before) and the time in the top-left corner.
class FrameRenderer {
 public:
  /// @param world the run's world (kept by reference); @param side_px frame side, pixels (> 0)
  FrameRenderer(const World& world, int side_px);
  /// Renders one frame. @return side_px² RGB triples, row-major from the top row (valid until
  /// the next call)
  const std::vector<std::uint8_t>& render(const FrameState& frame);
  /// Frame side, pixels.
  int side_px() const { return side_px_; }

 private:
  const World& world_;
  int side_px_;
  std::vector<std::uint8_t> rgb_;
};

}  // namespace searchsim
