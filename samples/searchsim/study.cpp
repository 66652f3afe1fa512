// Study grid expansion, manifest, jobs (see study.hpp).
#include "study.hpp"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>

#include "diffeomap/error.hpp"
#include "diffeomap/text.hpp"
#include "load.hpp"
#include "report.hpp"

namespace searchsim {

namespace fs = std::filesystem;
using diffeomap::printf_string;
using nlohmann::json;

namespace {

/// The spec's field, checked for its type, or the default when absent.
template <typename T>
T spec_field(const json& spec, const char* key, const T& fallback, const std::string& file, bool required = false) {
  if (!spec.contains(key)) {
    if (required) throw diffeomap::Error(file + ": " + key + ": missing");
    return fallback;
  }
  try {
    return spec.at(key).get<T>();
  } catch (const json::exception&) {
    throw diffeomap::Error(file + ": " + key + ": wrong type (" + spec.at(key).dump() + ")");
  }
}

/// VALUE of `--set PATH=VALUE` for a grid value: a string bare when --set reads it back as that
/// string (centroid), quoted when it would read as something else ("5", "true").
std::string override_value(const json& v) {
  if (!v.is_string() || json::accept(v.get<std::string>())) return v.dump();
  return v.get<std::string>();
}

/// The cartesian product of the grid's value lists, as `--set` lists (keys in sorted order).
std::vector<std::vector<std::string>> override_sets(const json& grid, const std::string& file) {
  std::vector<std::vector<std::string>> sets{{}};
  if (!grid.is_object()) throw diffeomap::Error(file + ": grid: must be an object {\"PATH\": [values...]}");
  for (auto it = grid.begin(); it != grid.end(); ++it) {
    if (!it.value().is_array() || it.value().empty())
      throw diffeomap::Error(file + ": grid." + it.key() + ": must be a non-empty array of values");
    std::vector<std::vector<std::string>> next;
    for (const auto& partial : sets)
      for (const json& v : it.value()) {
        auto s = partial;
        s.push_back(it.key() + "=" + override_value(v));
        next.push_back(std::move(s));
      }
    sets = std::move(next);
  }
  return sets;
}

json cell_json(const StudyCell& c) {
  return {{"id", c.id},           {"label", c.label},         {"scenario", c.scenario},
          {"overrides", c.overrides}, {"algorithms", c.algorithms}, {"runs", c.runs},
          {"shards", c.shards},   {"first_seed", c.first_seed}, {"horizon_s", c.horizon_s},
          {"map", c.map},         {"map_fingerprint", c.map_fingerprint}, {"settings", c.settings}};
}

StudyCell cell_from_json(const json& j) {
  StudyCell c;
  c.id = j.at("id").get<std::string>();
  c.label = j.at("label").get<std::string>();
  c.scenario = j.at("scenario").get<std::string>();
  c.overrides = j.at("overrides").get<std::vector<std::string>>();
  c.algorithms = j.at("algorithms").get<std::vector<std::string>>();
  c.runs = j.at("runs").get<int>();
  c.shards = j.at("shards").get<int>();
  c.first_seed = j.at("first_seed").get<std::uint64_t>();
  c.horizon_s = j.at("horizon_s").get<double>();
  c.map = j.at("map").get<std::string>();
  c.map_fingerprint = j.at("map_fingerprint").get<std::string>();
  c.settings = j.at("settings").get<std::string>();
  return c;
}

std::string job_line(const std::string& exe, const std::string& manifest, int index) {
  return exe + " job " + manifest + " " + std::to_string(index);
}

}  // namespace

const StudyCell& Manifest::cell(const std::string& id) const {
  for (const StudyCell& c : cells)
    if (c.id == id) return c;
  throw diffeomap::Error("manifest: no cell " + id);
}

Manifest expand_study(const std::string& spec_path, const std::string& dir) {
  const std::string file = fs::path(spec_path).filename().string();
  const json spec = read_json_file(spec_path);
  if (!spec.is_object()) throw diffeomap::Error(file + ": must be a JSON object");
  static const std::set<std::string> known{"name", "comment", "scenarios", "grid", "algorithms", "runs",
                                           "first_seed", "shards", "horizon_s", "map"};
  for (auto it = spec.begin(); it != spec.end(); ++it)
    if (!known.count(it.key())) throw diffeomap::Error(file + ": " + it.key() + ": unknown field");
  const fs::path base = fs::absolute(spec_path).parent_path();
  Manifest m;
  m.study = spec_field<std::string>(spec, "name", fs::path(spec_path).stem().string(), file);
  m.dir = fs::absolute(dir).lexically_normal().string();
  const auto scenarios = spec_field<std::vector<std::string>>(spec, "scenarios", {}, file, true);
  if (scenarios.empty()) throw diffeomap::Error(file + ": scenarios: must list at least one scenario");
  const auto algorithms =
      spec_field<std::vector<std::string>>(spec, "algorithms", {"coverage", "sweep", "random"}, file);
  for (const auto& a : algorithms)
    if (!parse_algorithm(a)) throw diffeomap::Error(file + ": algorithms: unknown algorithm \"" + a + "\"");
  const int runs = spec_field<int>(spec, "runs", 0, file, true);
  if (runs < 1) throw diffeomap::Error(file + ": runs: must be at least 1");
  const int shards = spec_field<int>(spec, "shards", 1, file);
  if (shards < 1 || shards > runs) throw diffeomap::Error(file + ": shards: must be in 1..runs (" + std::to_string(runs) + ")");
  const auto first_seed = spec_field<std::uint64_t>(spec, "first_seed", 1, file);
  const double horizon = spec_field<double>(spec, "horizon_s", -1.0, file);
  if (spec.contains("horizon_s") && !(horizon > 0)) throw diffeomap::Error(file + ": horizon_s: must be > 0");
  std::string map = spec_field<std::string>(spec, "map", "auto", file);
  if (map != "auto" && map != "identity") map = (base / map).lexically_normal().string();
  const auto sets = override_sets(spec.value("grid", json::object()), file);
  for (const std::string& scenario_name : scenarios) {
    const std::string scenario = (base / scenario_name).lexically_normal().string();
    if (!fs::is_regular_file(scenario))
      throw diffeomap::Error(file + ": scenarios: " + scenario_name + ": file not found (" + scenario + ")");
    for (const auto& overrides : sets) {
      StudyCell c;
      c.id = printf_string("c%03zu", m.cells.size());
      const auto world = load_world(scenario, map, true, overrides);
      c.label = world->scenario.name;
      for (const auto& o : overrides) c.label += " " + o;
      c.scenario = scenario;
      c.overrides = overrides;
      c.algorithms = algorithms;
      c.runs = runs;
      c.shards = shards;
      c.first_seed = first_seed;
      c.horizon_s = horizon > 0 ? horizon : world->scenario.horizon_s;
      c.map = world->map_path.empty() ? "identity" : fs::absolute(world->map_path).lexically_normal().string();
      c.map_fingerprint = world->map->fingerprint();
      c.settings = settings_fingerprint(scenario, overrides, c.horizon_s);
      for (int s = 0; s < shards; ++s)
        m.jobs.push_back({c.id, s, printf_string("shards/%s-s%03d.json", c.id.c_str(), s)});
      m.cells.push_back(std::move(c));
    }
  }
  return m;
}

json manifest_json(const Manifest& m) {
  json cells = json::array(), jobs = json::array();
  for (const StudyCell& c : m.cells) cells.push_back(cell_json(c));
  for (const StudyJob& j : m.jobs) jobs.push_back({{"cell", j.cell}, {"shard", j.shard}, {"output", j.output}});
  return {{"study", m.study}, {"cells", cells}, {"jobs", jobs}};
}

bool is_manifest(const json& j) { return j.is_object() && j.contains("cells") && j.contains("jobs"); }

Manifest manifest_from_json(const json& j, const std::string& path) {
  const std::string file = fs::path(path).filename().string();
  Manifest m;
  m.dir = fs::absolute(path).parent_path().string();
  try {
    m.study = j.at("study").get<std::string>();
    for (const json& c : j.at("cells")) m.cells.push_back(cell_from_json(c));
    for (const json& job : j.at("jobs"))
      m.jobs.push_back({job.at("cell").get<std::string>(), job.at("shard").get<int>(), job.at("output").get<std::string>()});
  } catch (const json::exception& e) {
    throw diffeomap::Error(file + ": not a searchsim study manifest (" + std::string(e.what()) + ")");
  }
  for (const StudyJob& job : m.jobs) {
    const StudyCell* cell = nullptr;
    for (const StudyCell& c : m.cells)
      if (c.id == job.cell) cell = &c;
    if (!cell || job.shard < 0 || job.shard >= cell->shards)
      throw diffeomap::Error(file + ": job " + job.output + ": no such cell or shard (" + job.cell + " " +
                             std::to_string(job.shard) + ")");
  }
  return m;
}

BenchArgs job_bench_args(const StudyCell& cell, int shard, int threads) {
  BenchArgs a;
  a.scenario = cell.scenario;
  a.runs = cell.runs;
  a.threads = threads;
  a.shard = std::to_string(shard) + "/" + std::to_string(cell.shards);
  a.seed = cell.first_seed;
  a.map = cell.map;
  a.algorithms = cell.algorithms;
  a.horizon = cell.horizon_s;
  a.sets = cell.overrides;
  a.quiet = true;
  return a;
}

void study_command(const std::string& spec_path, const std::string& dir, const std::string& searchsim_exe) {
  const Manifest m = expand_study(spec_path, dir);
  // Shards of an earlier study in the same folder would be taken for this one's (or refused by
  // merge with a puzzling message): refused here, before anything is written.
  const fs::path shards = fs::path(m.dir) / "shards";
  std::error_code ec;
  if (fs::is_directory(shards, ec) && !fs::is_empty(shards, ec))
    throw diffeomap::Error(shards.string() + ": not empty (shards of an earlier study): remove it or choose another --dir");
  fs::create_directories(shards);
  const std::string manifest = (fs::path(m.dir) / "manifest.json").string();
  std::string lines;
  for (size_t k = 0; k < m.jobs.size(); ++k) lines += job_line(searchsim_exe, manifest, static_cast<int>(k)) + "\n";
  write_text_atomically(manifest, manifest_json(m).dump(2) + "\n");
  write_text_atomically((fs::path(m.dir) / "jobs.txt").string(), lines);
  std::cout << m.study << ": " << m.cells.size() << " cells x " << m.cells.front().shards << " shards = "
            << m.jobs.size() << " jobs (" << m.cells.front().runs << " runs x " << m.cells.front().algorithms.size()
            << " algorithms per cell)\n";
  for (const StudyCell& c : m.cells) std::cout << "  " << c.id << "  " << c.label << "\n";
  std::cout << "manifest: " << manifest << "\njobs:     " << (fs::path(m.dir) / "jobs.txt").string()
            << "\nrun them:  parallel < " << (fs::path(m.dir) / "jobs.txt").string()
            << "\nthen:      searchsim merge " << manifest << "\n";
}

void job_command(const std::string& manifest_path, int index, int threads) {
  const Manifest m = manifest_from_json(read_json_file(manifest_path), manifest_path);
  const std::string file = fs::path(manifest_path).filename().string();
  if (index < 0 || index >= static_cast<int>(m.jobs.size()))
    throw diffeomap::Error(file + ": no job " + std::to_string(index) + " (jobs 0.." +
                           std::to_string(m.jobs.size() - 1) + ")");
  const StudyJob& job = m.jobs[index];
  const StudyCell& cell = m.cell(job.cell);
  // Refused before any run: the scenario file was edited after the study was made.
  const std::string settings = settings_fingerprint(cell.scenario, cell.overrides, cell.horizon_s);
  if (settings != cell.settings)
    throw diffeomap::Error(file + ": job " + std::to_string(index) + ": " + cell.scenario + " now gives settings " +
                           settings + ", the study was made with " + cell.settings + ": run the study again");
  json b = bench_result(job_bench_args(cell, job.shard, threads));
  if (b["map_fingerprint"].get<std::string>() != cell.map_fingerprint)
    throw diffeomap::Error(file + ": job " + std::to_string(index) + ": map " + cell.map + " is now " +
                           b["map_fingerprint"].get<std::string>() + ", the study was made with " +
                           cell.map_fingerprint + ": run the study again");
  b["study"] = m.study;
  b["cell"] = cell.id;
  b["label"] = cell.label;
  const fs::path out = fs::path(m.dir) / job.output;
  fs::create_directories(out.parent_path());
  write_text_atomically(out.string(), b.dump(2) + "\n");
}

}  // namespace searchsim
