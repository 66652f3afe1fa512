// Scenario with overrides, world, settings fingerprint (see load.hpp).
#include "load.hpp"

#include <iostream>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/text.hpp"
#include "mapcache.hpp"

namespace searchsim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw diffeomap::Error(fs::path(path).filename().string() + ": cannot open (" + path + ")");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

/// Applies one `PATH=VALUE` override to the scenario JSON.
void apply_override(json& j, const std::string& set) {
  const auto eq = set.find('=');
  if (eq == std::string::npos || eq == 0) throw diffeomap::Error("--set " + set + ": must be PATH=VALUE");
  const std::string key = set.substr(0, eq), text = set.substr(eq + 1);
  json value;
  try {
    value = json::parse(text);
  } catch (const json::exception&) {
    value = text;
  }
  json* node = &j;
  std::istringstream ks(key);
  std::string part;
  std::vector<std::string> parts;
  while (std::getline(ks, part, '.')) parts.push_back(part);
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!node->is_object()) throw diffeomap::Error("--set " + set + ": " + parts[i] + " is not an object");
    node = &(*node)[parts[i]];
    if (node->is_null()) *node = json::object();
  }
  if (!node->is_object()) throw diffeomap::Error("--set " + set + ": parent is not an object");
  (*node)[parts.back()] = value;
}

}  // namespace

json scenario_json_with_overrides(const std::string& path, const std::vector<std::string>& sets) {
  const std::string text = file_text(path);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception&) {
    diffeomap::formats::parse_scenario(text, path);  // reports the syntax error with its place
    throw diffeomap::Error(fs::path(path).filename().string() + ": not valid JSON");
  }
  for (const std::string& set : sets) apply_override(j, set);
  return j;
}

diffeomap::formats::Scenario read_with_overrides(const std::string& path, const std::vector<std::string>& sets) {
  if (sets.empty()) return diffeomap::formats::read_scenario(path);
  return diffeomap::formats::parse_scenario(scenario_json_with_overrides(path, sets).dump(), path);
}

std::unique_ptr<World> load_world(const std::string& scenario_path, const std::string& map_opt, bool quiet,
                                  const std::vector<std::string>& sets) {
  const auto scenario = read_with_overrides(scenario_path, sets);
  if (!quiet)
    for (const auto& w : scenario.warnings) std::cerr << "warning: " << w << "\n";
  {
    // Named here, with the scenario file and its field, before any map is looked for.
    std::error_code ec;
    const std::string file = fs::path(scenario_path).filename().string();
    if (!fs::exists(scenario.environment_path, ec))
      throw diffeomap::Error(file + ": environment: file not found (" + scenario.environment_path + ")");
    if (!fs::is_regular_file(scenario.environment_path, ec))
      throw diffeomap::Error(file + ": environment: not a regular file (" + scenario.environment_path + ")");
  }
  std::string map_path = map_opt;
  std::shared_ptr<const diffeomap::runtime::Transform> transform;
  try {
    if (map_opt == "auto") map_path = ensure_map(scenario.environment_path, quiet);
    if (map_path == "identity") transform = load_transform(map_path, scenario.environment_path);
  } catch (const diffeomap::Error& e) {
    // The environment's own message (file, place, problem), said to belong to this scenario.
    throw diffeomap::Error(fs::path(scenario_path).filename().string() + ": environment: " + e.what());
  }
  if (!transform) transform = load_transform(map_path, scenario.environment_path);
  check_same_frame(scenario, *transform, scenario_path);
  return make_world(scenario, transform, map_path == "identity" ? "" : map_path);
}

std::string settings_fingerprint(const std::string& scenario_path, const std::vector<std::string>& sets,
                                 double horizon_s) {
  const std::string canonical = scenario_json_with_overrides(scenario_path, sets).dump();
  return diffeomap::printf_string("scenario:crc32=%08x:horizon_s=%.17g",
                                  diffeomap::formats::crc32(canonical.data(), canonical.size()), horizon_s);
}

}  // namespace searchsim
