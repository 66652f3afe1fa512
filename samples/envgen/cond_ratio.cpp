// `cond_ratio`: how close the compiled φ comes to the puncture estimate (issue 20 item 2). Compiles
// a fixed list of environments — the files given on the command line plus the first --count
// environments of each acceptance tier (envgen, --seed) — in-process with verify on, checks every
// accepted map against the contract and prints, per map, cond(Jφ) p99, the estimate p99, their
// ratio (check's 8.ratio), the contract verdict and the compile time; then the median and the
// largest ratio over the accepted maps. Markdown on stdout; exit 0 whatever the numbers (it is a
// measurement), 1 on a tool error, 2 on a command-line error.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/io.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "envgen/envgen.hpp"

namespace {

namespace fs = std::filesystem;
namespace mc = diffeomap::mapcompiler;

/// Command-line options.
struct Options {
  std::vector<std::string> files;     ///< environment files measured first
  int count = 20;                     ///< environments per acceptance tier
  std::uint64_t seed = 1;             ///< acceptance suite seed
  int grid = 512;                     ///< table nodes on the longer side
  std::string point_profile = mc::to_string(mc::TransformOptions{}.point_profile);  ///< compile's default
  std::string edge_score = mc::to_string(mc::TransformOptions{}.edge_score);        ///< compile's default
  bool linear_profiles = false;          ///< composed: TransformOptions::max_concentration = 0
  std::string out;                    ///< directory for the generated environments
  int threads = 2;                    ///< environments compiled at once (each with one thread)
};

/// One environment to measure.
struct Job {
  std::string name;  ///< shown in the table
  std::string path;  ///< environment file
};

/// What was measured on one environment.
struct Row {
  bool accepted = false;
  std::string reason;       ///< refusal message (refused only)
  double cond_p99 = 0.0, estimate_p99 = 0.0, ratio = 0.0;
  double cond_p999 = 0.0;   ///< cond(Jφ) p99.9: the thin layers next to the pieces a p99 misses
  bool check_passed = false;
  std::string failures;     ///< ids of the failed contract metrics
  double seconds = 0.0;     ///< load + compile (with its verification), s
  std::string edge_score;   ///< the build stage the map was built with (compile's fallback may change it)
};

/// The build stage a compile ended with, as compile's notes describe it without "--edge-score "
/// ("composed with linear profiles", "box --point-profile linear"): the last one its notes say
/// it built the map again with, else the one asked for.
std::string built_with(const std::vector<std::string>& notes, const std::string& asked) {
  static const std::string kAgain = "built again with --edge-score ";
  std::string stage = asked;
  for (const std::string& n : notes)
    if (const auto at = n.rfind(kAgain); at != std::string::npos) stage = n.substr(at + kAgain.size());
  return stage;
}

Row measure(const Job& job, const Options& o) {
  Row r;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const diffeomap::formats::Environment env = mc::load_environment(job.path);
    mc::CompileOptions options;
    options.tabulate.grid_n = o.grid;
    options.tabulate.threads = 1;
    options.transform.point_profile = mc::parse_point_profile(o.point_profile);
    options.transform.edge_score = mc::parse_edge_score(o.edge_score);
    if (o.linear_profiles) options.transform.max_concentration = 0.0;
    std::vector<std::string> notes;
    const diffeomap::formats::DmapFile map = mc::compile_environment(env, options, &notes);
    r.edge_score = built_with(notes, o.edge_score + (o.linear_profiles && o.edge_score == "composed" ? " with linear profiles" : ""));
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const mc::CheckReport report = mc::check_map(map);
    r.accepted = true;
    r.check_passed = report.passed();
    for (const auto& m : report.metrics)
      if (!m.pass && !m.informational) r.failures += (r.failures.empty() ? "" : " ") + m.id;
    r.cond_p99 = report.condition.measured.p99;
    r.cond_p999 = report.condition.measured.p999;
    r.estimate_p99 = report.condition.estimate.p99;
    r.ratio = report.condition.p99_ratio;
  } catch (const std::exception& e) {  // a refusal (or a crash of the compiler) is a result
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.reason = e.what();
  }
  return r;
}

std::vector<Row> measure_all(const std::vector<Job>& jobs, const Options& o) {
  std::vector<Row> rows(jobs.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    for (std::size_t j; (j = next++) < jobs.size();) rows[j] = measure(jobs[j], o);
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, std::min<int>(o.threads, static_cast<int>(jobs.size()))); ++t)
    pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  return rows;
}


/// The jobs: the files, then the tiers' environments written into o.out.
std::vector<Job> make_jobs(const Options& o) {
  std::vector<Job> jobs;
  for (const std::string& f : o.files) jobs.push_back({fs::path(f).stem().string(), f});
  if (o.count > 0) fs::create_directories(o.out);
  for (envgen::Tier tier : {envgen::Tier::wide, envgen::Tier::narrow})
    for (int i = 0; i < o.count; ++i) {
      const envgen::Environment env = envgen::random_environment(tier, o.seed, i);
      const std::string path = (fs::path(o.out) / (env.name + ".geojson")).string();
      diffeomap::formats::write_file_atomically(path, envgen::to_geojson(env));
      jobs.push_back({env.name, path});
    }
  return jobs;
}

void print(const std::vector<Job>& jobs, const std::vector<Row>& rows, const Options& o) {
  std::printf("point profile %s, edge score %s, grid %d, seed %llu, %d per tier\n\n",
              o.point_profile.c_str(), o.edge_score.c_str(), o.grid,
              static_cast<unsigned long long>(o.seed), o.count);
  std::printf("| map | cond p99 | estimate p99 | ratio | cond p99.9 | contract | built with | compile s |\n"
              "|---|---|---|---|---|---|---|---|\n");
  std::vector<double> ratios;
  int passed = 0, refused = 0;
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    const Row& r = rows[j];
    if (!r.accepted) {
      ++refused;
      std::string why = r.reason.substr(0, 120);
      std::replace(why.begin(), why.end(), '|', '/');
      std::printf("| %s | refused | | | | %s | | %.1f |\n", jobs[j].name.c_str(), why.c_str(), r.seconds);
      continue;
    }
    ratios.push_back(r.ratio);
    passed += r.check_passed ? 1 : 0;
    std::printf("| %s | %.1f | %.1f | %.2f | %.1f | %s | %s | %.1f |\n", jobs[j].name.c_str(), r.cond_p99,
                r.estimate_p99, r.ratio, r.cond_p999, r.check_passed ? "pass" : ("FAIL " + r.failures).c_str(), r.edge_score.c_str(), r.seconds);
  }
  const double largest = ratios.empty() ? std::nan("") : *std::max_element(ratios.begin(), ratios.end());
  std::printf("\nmaps %zu, accepted %zu, refused %d, contract passes %d; ratio median %.2f, max %.2f\n",
              jobs.size(), ratios.size(), refused, passed, envgen::median(ratios), largest);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Compiles fixed environments and reports cond(Jphi) p99 against the puncture estimate"};
  Options o;
  app.add_option("ENV", o.files, "environment files measured first (e.g. the samples)");
  app.add_option("--count", o.count, "environments per acceptance tier (default 20)");
  app.add_option("--seed", o.seed, "acceptance suite seed (default 1)");
  app.add_option("--grid", o.grid, "table nodes on the longer side (default 512)");
  app.add_option("--point-profile", o.point_profile, "root (default, as compile's) or linear")
      ->check(CLI::IsMember({"linear", "root"}));
  app.add_option("--edge-score", o.edge_score, "composed (default, as compile's), box or band")
      ->check(CLI::IsMember({"box", "band", "composed"}));
  app.add_flag("--linear-profiles", o.linear_profiles,
               "composed: keep eq. 24's linear profile on every back collapse (no concentrated ones)");
  app.add_option("--out", o.out, "directory for the generated environments")->required();
  app.add_option("--threads", o.threads, "environments compiled at once (default 2)");
  CLI11_PARSE(app, argc, argv);
  try {
    const std::vector<Job> jobs = make_jobs(o);
    print(jobs, measure_all(jobs, o), o);
  } catch (const std::exception& e) {
    std::cerr << "cond_ratio: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
