#pragma once
/// @file load.hpp
/// Reading a scenario with `--set` overrides, loading its world (scenario, map, grids), and the
/// fingerprint of the settings a bench ran with, which shards carry so that `merge` can refuse
/// results that were not run alike.

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "diffeomap/formats/scenario.hpp"
#include "sim.hpp"

namespace searchsim {

/// The scenario file's JSON with `--set PATH=VALUE` overrides applied (VALUE is JSON, or a bare
/// string; PATH is dotted, e.g. coverage.gain), not yet validated.
/// @throws diffeomap::Error when the file cannot be read, is not JSON, or an override is malformed
nlohmann::json scenario_json_with_overrides(const std::string& path, const std::vector<std::string>& sets);

/// Reads and validates a scenario after applying the overrides, so that an override is checked
/// like the file itself.
/// @throws diffeomap::Error naming the file and field
diffeomap::formats::Scenario read_with_overrides(const std::string& path, const std::vector<std::string>& sets);

/// Loads scenario, map and world. `map_opt`: "auto" (cached .dmap, compiled when stale),
/// "identity", or a .dmap path.
/// @throws diffeomap::Error naming the scenario file and its field, or the map file
std::unique_ptr<World> load_world(const std::string& scenario_path, const std::string& map_opt, bool quiet,
                                  const std::vector<std::string>& sets = {});

/// "scenario:crc32=XXXXXXXX:horizon_s=H": CRC-32 of the scenario's JSON after the overrides
/// (canonical: keys sorted, no whitespace; so the file's formatting and the path it is read from
/// do not matter, its content and the overrides do) and the horizon (seconds) the runs fly.
/// @throws diffeomap::Error as scenario_json_with_overrides
std::string settings_fingerprint(const std::string& scenario_path, const std::vector<std::string>& sets,
                                 double horizon_s);

}  // namespace searchsim
