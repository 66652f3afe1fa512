// Helpers shared by the subcommands: the --method option and the progress line on stderr.
#include <unistd.h>

#include <cstdio>
#include <map>

#include "commands.hpp"

namespace diffeomap::app {
namespace {
bool progress_line_open = false;  // a progress line without its newline is on stderr
}  // namespace

CLI::Option* add_method_option(CLI::App* cmd, std::string& method, const std::string& name, const std::string& what) {
  return cmd
      ->add_option(name, method,
                   what +
                       ": auto (default: per obstacle, the first of paper, optimal, approx and\n"
                       "triangulation whose pieces can be collapsed), paper (exactly the paper's method;\n"
                       "fails where it cannot be built), optimal, approx or triangulation")
      ->check(CLI::IsMember({"auto", "paper", "optimal", "approx", "triangulation"}));
}

ProgressLine::ProgressLine(bool forced) : enabled_(forced || ::isatty(2)) {}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::report(const std::string& task, const std::string& stage, double fraction) {
  if (!enabled_) return;
  if (stage != stage_ && progress_line_open) std::fprintf(stderr, "\n");
  stage_ = stage;
  std::fprintf(stderr, "\r%s: %-15s %3.0f%%", task.c_str(), stage.c_str(), 100.0 * fraction);
  std::fflush(stderr);
  progress_line_open = true;
}

void ProgressLine::finish() { end_progress_line(); }

/// The decomposition of every obstacle and bay, for --json: [{"obstacle": i, "method": m}, ...].
nlohmann::json method_list(const formats::DmapFile& m) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& d : m.decompositions) a.push_back({{d.bay ? "bay" : "obstacle", d.polygon}, {"method", d.method}});
  return a;
}

/// "paper x3, triangulation x1 (obstacle 2)": how many polygons each method served, and which
/// ones a method other than the paper's served.
std::string method_summary(const formats::DmapFile& m) {
  std::map<std::string, int> count;
  std::string others;
  for (const auto& d : m.decompositions) {
    ++count[d.method];
    if (d.method != "paper")
      others += std::string(others.empty() ? "" : ", ") + (d.bay ? "bay " : "obstacle ") + std::to_string(d.polygon) +
                " " + d.method;
  }
  if (count.empty()) return "none (no obstacle, convex region)";
  std::string s;
  for (const auto& [method, n] : count) s += (s.empty() ? "" : ", ") + method + " x" + std::to_string(n);
  return others.empty() ? s : s + " (" + others + ")";
}

void end_progress_line() {
  if (!progress_line_open) return;
  std::fprintf(stderr, "\n");
  std::fflush(stderr);
  progress_line_open = false;
}

nlohmann::json crs_json(const formats::GeoFrame& frame) {
  return {{"kind", "lonlat"},
          {"projection", formats::to_string(frame.projection())},
          {"origin", {frame.origin().lon_deg, frame.origin().lat_deg}}};
}

}  // namespace diffeomap::app
