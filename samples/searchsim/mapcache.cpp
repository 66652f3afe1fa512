// Compiled-map cache and loading (see mapcache.hpp).
#include "mapcache.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <vector>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/environment.hpp"
#include "diffeomap/formats/scenario.hpp"

#if __has_include("diffeomap/runtime/map.hpp")
#include "diffeomap/runtime/map.hpp"
#define SEARCHSIM_HAVE_RUNTIME_MAP 1
#endif

extern char** environ;

namespace searchsim {

namespace fs = std::filesystem;
namespace rt = diffeomap::runtime;

std::string cached_map_path(const std::string& environment_path) {
  fs::path p(environment_path);
  p.replace_extension(".dmap");
  return p.string();
}

std::string mapcompiler_path() {
  if (const char* e = std::getenv("DIFFEOMAP_MAPCOMPILER"); e && *e) return e;
#ifdef SEARCHSIM_MAPCOMPILER
  if (fs::exists(SEARCHSIM_MAPCOMPILER)) return SEARCHSIM_MAPCOMPILER;
#endif
  return "mapcompiler";
}

namespace {

/// The message of a failed `mapcompiler` run: its last "mapcompiler: " line without that prefix
/// (it names the environment file, the place and the problem), else its last line.
std::string compiler_message(const std::string& output) {
  std::string last, last_tagged;
  size_t start = 0;
  while (start < output.size()) {
    size_t end = output.find('\n', start);
    if (end == std::string::npos) end = output.size();
    std::string line = output.substr(start, end - start);
    const size_t cr = line.find_last_of('\r');  // progress lines are redrawn with \r
    if (cr != std::string::npos) line = line.substr(cr + 1);
    if (!line.empty()) {
      last = line;
      if (line.rfind("mapcompiler: ", 0) == 0) last_tagged = line.substr(13);
    }
    start = end + 1;
  }
  return last_tagged.empty() ? last : last_tagged;
}

/// Whether the compiler executable `tool` (a path; a bare name looked up on PATH is not checked)
/// was written after `map`: a new compiler may build other maps (its defaults change), so a
/// cached map older than it is compiled again.
bool compiler_is_newer(const std::string& tool, const std::string& map) {
  std::error_code ec;
  if (tool.find('/') == std::string::npos || !fs::is_regular_file(tool, ec)) return false;
  const auto compiled = fs::last_write_time(tool, ec);
  return !ec && compiled > fs::last_write_time(map, ec);
}

}  // namespace

std::string ensure_map(const std::string& environment_path, bool quiet) {
  const std::string map = cached_map_path(environment_path);
  const std::string file = fs::path(environment_path).filename().string();
  std::error_code ec;
  if (!fs::exists(environment_path, ec))
    throw diffeomap::Error(file + ": environment file not found (" + environment_path + ")");
  if (!fs::is_regular_file(environment_path, ec))
    throw diffeomap::Error(file + ": environment is not a regular file (" + environment_path + ")");
  const std::string tool = mapcompiler_path();
  if (fs::exists(map, ec) && fs::last_write_time(map, ec) >= fs::last_write_time(environment_path, ec) &&
      !compiler_is_newer(tool, map))
    return map;
  // A notice for a person watching (the compile takes seconds); logs and scripts get exactly one
  // line when the compile fails.
  if (!quiet && ::isatty(2)) std::cerr << "searchsim: compiling " << environment_path << " -> " << map << "\n";
  std::vector<std::string> args{tool, "compile", environment_path, "-o", map, "-q"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // The compiler's stdout and stderr are collected: its warnings are passed on to stderr (stdout
  // carries searchsim's own, maybe JSON, output), its error becomes searchsim's one-line message.
  int fds[2];
  if (::pipe(fds) != 0) throw diffeomap::Error(file + ": cannot run the map compiler (pipe failed)");
  pid_t pid = 0;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  posix_spawn_file_actions_addclose(&fa, fds[1]);
  const int rc = posix_spawnp(&pid, tool.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    throw diffeomap::Error(tool + ": cannot run the map compiler (set DIFFEOMAP_MAPCOMPILER)");
  }
  std::string output;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0) output.append(buf, static_cast<size_t>(n));
    else if (n == 0 || errno != EINTR) break;
  }
  ::close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string why = compiler_message(output);
    throw diffeomap::Error(why.empty() ? file + ": mapcompiler compile failed" : why);
  }
  if (!quiet) {
    std::istringstream lines(output);
    for (std::string line; std::getline(lines, line);)
      if (line.rfind("warning: ", 0) == 0 || line.rfind("note: ", 0) == 0) std::cerr << line << "\n";
  }
  return map;
}

std::shared_ptr<const rt::Transform> load_transform(const std::string& what, const std::string& environment_path) {
  if (what == "identity") {
    const auto raw = diffeomap::formats::read_environment(environment_path);
    std::vector<diffeomap::Ring> obstacles;
    for (const auto& o : raw.obstacles) obstacles.push_back(o.points);
    return std::make_shared<rt::IdentityTransform>(raw.region.points, obstacles);
  }
#ifdef SEARCHSIM_HAVE_RUNTIME_MAP
  return rt::Map::load(what);
#else
  throw diffeomap::Error(what + ": this build of searchsim has no .dmap loader (runtime::Map missing); use --map identity");
#endif
}

/// A geographic scenario's positions were projected into its environment's frame: the map must
/// have been compiled in that same frame (a planar map with lon/lat positions, or the reverse,
/// would put every target somewhere else).
void check_same_frame(const diffeomap::formats::Scenario& s, const diffeomap::runtime::Transform& transform,
                      const std::string& scenario_path) {
#ifdef SEARCHSIM_HAVE_RUNTIME_MAP
  const auto* map = dynamic_cast<const diffeomap::runtime::Map*>(&transform);
  if (!map) return;
  const auto& g = map->geo();
  const bool same = g.has_value() == s.geo.has_value() &&
                    (!g || (g->origin().lon_deg == s.geo->origin().lon_deg && g->origin().lat_deg == s.geo->origin().lat_deg));
  if (!same)
    throw diffeomap::Error(fs::path(scenario_path).filename().string() + ": the map's frame (" +
                           (g ? "lon/lat around " + diffeomap::formats::format_lonlat(g->origin()) : std::string("planar")) +
                           ") is not the environment's (" +
                           (s.geo ? "lon/lat around " + diffeomap::formats::format_lonlat(s.geo->origin()) : std::string("planar")) +
                           "): recompile the map from the scenario's environment");
#else
  (void)s, (void)transform, (void)scenario_path;
#endif
}

}  // namespace searchsim
