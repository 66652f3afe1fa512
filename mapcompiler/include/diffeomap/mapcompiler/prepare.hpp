#pragma once
/// @file prepare.hpp
/// `mapcompiler prepare`: turns what users have (any GDAL/OGR vector file, a ROS map_server
/// occupancy grid) into an environment that `compile` accepts, with no hand edits.
///
/// The pipeline, one function each (prepare.cpp):
///   read (GDAL/OGR or the occupancy grid) → height filter per part → local frame → region →
///   clean (GEOS: make valid, unite, fill holes, simplify outward, close gaps and point touches,
///   fill pockets, keep one free component) → check that every original obstacle is covered →
///   normalise with the compiler's exact predicates.
/// GDAL and GEOS are used here only, inside mapcompiler; the runtime links neither.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "diffeomap/formats/environment.hpp"

namespace diffeomap::mapcompiler {

/// What to do with features whose height is unknown when filtering by height.
enum class UnknownHeight { keep, drop };

/// What unknown cells of an occupancy grid are.
enum class UnknownCells { obstacle, free };

/// A height in metres parsed from an OSM/Overture-style tag value, or why it could not be.
struct ParsedHeight {
  std::optional<double> metres;  ///< set when the value parsed to a height >= 0, metres
  std::string problem;           ///< set when it did not ("not a number", "negative")
};

/// Parses a height tag value: "12", "12.5 m", "12m", "40'", "40 ft", "12'6\"", "12,5" (a decimal
/// comma), "12;15" (several values: the largest). Feet are converted at 0.3048 m.
ParsedHeight parse_height(const std::string& value);

/// Options of the height filter (`--above`). Heights in metres.
struct HeightFilter {
  std::optional<double> above_m;        ///< flight altitude H: keep parts that reach H - margin
  double vertical_margin_m = 10.0;      ///< margin below H that still counts as an obstacle
  std::string height_field;             ///< a field to read instead of the default ones
  double level_height_m = 3.0;          ///< metres per building:levels when no height is given
  UnknownHeight unknown = UnknownHeight::keep;  ///< unknown height is unsafe: kept by default
};

/// Options of `prepare`. Lengths are metres (converted to the file's unit for planar km input).
struct PrepareOptions {
  std::string layer;                           ///< one layer by name; empty: every layer
  std::string where;                           ///< OGR attribute filter, as `ogr2ogr -where`
  std::optional<formats::Units> planar_units;  ///< `--units m|km`: take the coordinates as planar
  std::string region_file;                     ///< `--region FILE`: its first polygon is Q
  std::optional<std::array<double, 4>> bbox;   ///< `--bbox W,S,E,N` (lon/lat, or planar units)
  double region_margin_m = 50.0;               ///< obstacles' bounding box grown by this
  double gap_m = 0.5;                          ///< gaps and necks narrower than this are closed
  std::optional<double> simplify_m;            ///< outward simplification; default 0.1 m, 1 px
  double min_area_m2 = 0.0;                    ///< drop obstacles smaller than this (0: none)
  std::optional<std::array<double, 2>> keep;   ///< keep the free component holding this point
  HeightFilter height;                         ///< `--above` and its options
  std::string no_fly_file;                     ///< polygons that are obstacles at any height
  UnknownCells unknown_cells = UnknownCells::obstacle;  ///< occupancy grids
  bool construction_check = true;  ///< build compile's convex pieces and φ (no tables) and grow
                                   ///< the obstacles it refuses until it accepts them
};

/// One kind of change made while cleaning: how many, how much area, and where the largest is.
struct PrepareChange {
  std::string kind;                  ///< e.g. "gaps and point touches closed"
  int count = 0;                     ///< how many places
  double area_m2 = 0.0;              ///< area added to (or removed from) the obstacles, m²
  double largest_area_m2 = 0.0;      ///< the largest single change, m²
  Point2 largest_at{0.0, 0.0};       ///< a point of the largest change, local frame
  bool unreachable = false;          ///< the area was free space nothing could reach (a
                                     ///< courtyard, a pocket): filled, but not lost to cleaning
};

/// What `prepare` read and changed, for the summary and `--json`.
struct PrepareReport {
  std::string input;                 ///< the input path as given
  std::string source_kind;           ///< "vector (GDAL driver X)" or "occupancy grid"
  std::string region_source;         ///< where the region came from
  int features_read = 0;             ///< features that passed --where (every geometry type)
  int polygons_read = 0;             ///< polygon parts read as obstacles
  int lines_skipped = 0;             ///< features with line geometry
  int points_skipped = 0;            ///< features with point geometry
  int empty_skipped = 0;             ///< features with no geometry
  int no_fly_polygons = 0;           ///< polygons of --no-fly
  int height_known = 0;              ///< parts with a height (tag or levels)
  int height_unknown_kept = 0;       ///< parts without a height, kept
  int height_unknown_dropped = 0;    ///< parts without a height, dropped (--unknown-height drop)
  int height_low_dropped = 0;        ///< parts lower than H - margin, dropped
  int height_bad_values = 0;         ///< values that did not parse ("tall", negative)
  std::vector<std::string> height_bad_examples;  ///< the first few, "feature N: height \"tall\""
  std::vector<PrepareChange> changes;  ///< one per kind of change, in pipeline order
  double free_area_before_m2 = 0.0;  ///< region minus the original obstacles
  double free_area_after_m2 = 0.0;   ///< region minus the prepared obstacles
  double uncovered_area_m2 = 0.0;    ///< area of original obstacles left in the free space (0)
  double unreachable_area_m2 = 0.0;  ///< of the free area lost: courtyards and pockets, which no
                                     ///< path from the main free space reached
  int obstacles_out = 0;             ///< obstacles written (bays are part of the region)
  int vertices_out = 0;              ///< vertices of the region and the obstacles written
  std::optional<double> prepared_for_height_m;  ///< --above
  std::string construction_refusal;  ///< what compile's construction still refuses ("" = none)
};

/// A prepared environment (normalised, as `compile` reads it) and its report.
struct PreparedEnvironment {
  formats::Environment environment;
  PrepareReport report;
};

/// Runs the whole `prepare` pipeline on a file.
/// @param input any GDAL vector file, or a ROS map_server YAML (`.yaml`/`.yml`)
/// @throws diffeomap::Error with one line naming the file and the problem
PreparedEnvironment prepare_environment(const std::string& input, const PrepareOptions& options);

/// The report as text: one line per kind of change, lon/lat where the environment has a frame.
std::string format_report(const PrepareReport& report, const formats::Environment& env);

}  // namespace diffeomap::mapcompiler
