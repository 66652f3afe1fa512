#pragma once
/// @file commands.hpp
/// The mapcompiler subcommands. Each lives in app/cmd_<name>.cpp and registers itself on the
/// CLI11 app; its callback throws diffeomap::Error on bad input, which main() reports.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "diffeomap/formats/dmap.hpp"

#include "diffeomap/formats/io.hpp"

namespace diffeomap::app {

/// `validate ENV [--json]`: reads, validates and normalises an environment and prints it.
void register_validate(CLI::App& app);

/// `prepare INPUT -o ENV.geojson`: any GDAL vector file or ROS map to an environment compile accepts.
void register_prepare(CLI::App& app);

/// `compile ENV -o OUT.dmap [--grid N]`: compiles an environment into a .dmap file.
void register_compile(CLI::App& app);
/// `inspect OUT.dmap [--json]`: prints a .dmap file's header, cells, maps and grids.
void register_inspect(CLI::App& app);
/// `check OUT.dmap [--json]`: validates a .dmap file against the contract; exit 1 on a fail.
void register_check(CLI::App& app);
/// `query OUT.dmap --fn phi|phi-inv|jacobian [--exact]`: evaluates a map on stdin points.
void register_query(CLI::App& app);

/// `decompose ENV [--json] [--method auto|paper|optimal|approx|triangulation]`: convex pieces, cells, Situations.
void register_decompose(CLI::App& app);
/// `render ENV -o FILE.svg|FILE.png [--layers ...] [--method M]`: draws the partition.
void register_render(CLI::App& app);
/// `diff A B -o FILE.png`: overlays two decompositions and prints how they differ.
void register_diff(CLI::App& app);

/// Thrown by a subcommand whose exit status says more than pass or fail (diff: 1 when the two
/// differ, 2 on an error); main() returns `code` after the subcommand printed what it had to.
struct ExitStatus {
  int code = 0;  ///< the process exit status
};

/// What `--method auto` shows in decompose, render and diff (look.hpp), for their --help.
inline constexpr char kQuickLookHelp[] =
    "With --method auto an environment shows what `compile` chose for the same file bytes\n"
    "when it compiled them last (remembered by content hash in $DIFFEOMAP_CACHE_DIR, else\n"
    "$XDG_CACHE_HOME/diffeomap or ~/.cache/diffeomap), else a prediction at about the cost of\n"
    "--method paper: per polygon the first decomposition whose pieces can be collapsed, as\n"
    "compile's first build stage decides. compile's verification can still move a polygon to\n"
    "another decomposition (1 of 120 generated environments); a compiled .dmap shows its own.";

/// Adds `--method` (the obstacle decomposition, default auto) to a subcommand, checked against
/// the names parse_method accepts. @param what what the option sets, for the help text
CLI::Option* add_method_option(CLI::App* cmd, std::string& method, const std::string& name = "--method",
                               const std::string& what = "obstacle decomposition");

/// A progress line on stderr ("\rTASK: stage NN%"), drawn only when stderr is a terminal or
/// when forced (--progress). Errors and notes start on a line of their own: end_progress_line().
class ProgressLine {
 public:
  /// @param forced draw even when stderr is not a terminal
  explicit ProgressLine(bool forced);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  /// Redraws the line; a new stage starts a new line. @param fraction of the stage done, 0..1
  void report(const std::string& task, const std::string& stage, double fraction);
  /// Ends the line (newline) if one is open.
  void finish();

 private:
  bool enabled_;
  std::string stage_;
};

/// Ends an open progress line, so that what follows on stderr starts on its own line.
void end_progress_line();

/// The decomposition of every obstacle and bay of a map, for --json:
/// [{"obstacle": i, "method": m}, {"bay": j, "method": m}, ...] (empty for files without METHODS).
nlohmann::json method_list(const formats::DmapFile& map);

/// The "crs" member of `validate --json` and `inspect --json` for a geographic environment or
/// map: {"kind": "lonlat", "projection": "transverse_mercator", "origin": [lon, lat]}.
nlohmann::json crs_json(const formats::GeoFrame& frame);
/// One line: how many polygons each method served, and which ones a method other than the
/// paper's served, e.g. "approx x1, paper x3 (obstacle 2 approx)".
std::string method_summary(const formats::DmapFile& map);

/// Atomic file writes for every subcommand (temporary file, then rename).
using formats::write_file_atomically;

}  // namespace diffeomap::app
