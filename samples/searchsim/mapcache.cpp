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
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/formats/environment.hpp"
#include "diffeomap/formats/io.hpp"
#include "diffeomap/formats/scenario.hpp"
#include "diffeomap/version.hpp"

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

/// What a process printed (stdout and stderr together) and its exit status (−1: it could not
/// be started or did not exit normally).
struct Captured {
  int status = -1;
  std::string output;
};

/// Runs `args` (args[0] looked up on PATH), stdout and stderr into one pipe.
Captured run_captured(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  Captured out;
  int fds[2];
  if (::pipe(fds) != 0) return out;
  pid_t pid = 0;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  posix_spawn_file_actions_addclose(&fa, fds[1]);
  const int rc = posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    return out;
  }
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0) out.output.append(buf, static_cast<size_t>(n));
    else if (n == 0 || errno != EINTR) break;
  }
  ::close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  out.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

/// The generator the compiler `tool` writes into its maps: the line `tool --version` prints, or
/// this build's kCompilerGenerator when the tool cannot be run (a shipped map is then still
/// usable without a compiler).
std::string compiler_generator(const std::string& tool) {
  const Captured v = run_captured({tool, "--version"});
  std::string line = v.output.substr(0, v.output.find('\n'));
  return v.status == 0 && !line.empty() ? line : std::string(diffeomap::kCompilerGenerator);
}

/// Whether the cached `map` is the compile of the environment as it is now by this compiler.
/// Decided by content: the environment's bytes against the map's SOURCE hash, the compiler's
/// generator against the map's; so a shipped map in a read-only folder, older than the compiler,
/// is used when it matches. A map without a hash (compiled before maps had one) is current when
/// it is newer than the environment and the compiler executable, as before.
bool map_is_current(const std::string& map, const std::string& environment_path, const std::string& tool) {
  std::error_code ec;
  if (!fs::exists(map, ec)) return false;
  diffeomap::formats::DmapProvenance p;
  try {
    p = diffeomap::formats::read_dmap_provenance(map);
  } catch (const diffeomap::Error&) {
    return false;  // damaged or of another version: compile it again
  }
  if (!p.source_hash.empty())
    return p.source_hash == diffeomap::formats::content_hash(diffeomap::formats::read_file(environment_path)) &&
           p.generator == compiler_generator(tool);
  if (fs::last_write_time(map, ec) < fs::last_write_time(environment_path, ec)) return false;
  if (tool.find('/') == std::string::npos || !fs::is_regular_file(tool, ec)) return true;
  return !(fs::last_write_time(tool, ec) > fs::last_write_time(map, ec));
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
  if (map_is_current(map, environment_path, tool)) return map;
  // A notice for a person watching (the compile takes seconds); logs and scripts get exactly one
  // line when the compile fails.
  if (!quiet && ::isatty(2)) std::cerr << "searchsim: compiling " << environment_path << " -> " << map << "\n";
  // The compiler's stdout and stderr are collected: its warnings are passed on to stderr (stdout
  // carries searchsim's own, maybe JSON, output), its error becomes searchsim's one-line message.
  const Captured run = run_captured({tool, "compile", environment_path, "-o", map, "-q"});
  if (run.status == -1 && run.output.empty())
    throw diffeomap::Error(tool + ": cannot run the map compiler (set DIFFEOMAP_MAPCOMPILER)");
  if (run.status != 0) {
    const std::string why = compiler_message(run.output);
    throw diffeomap::Error(why.empty() ? file + ": mapcompiler compile failed" : why);
  }
  if (!quiet) {
    std::istringstream lines(run.output);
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
