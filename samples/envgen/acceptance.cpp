// `acceptance`: how many of envgen's random environments the compiler accepts (issue 12). Every
// environment is written as DIR/<tier>-NNN.geojson, loaded and compiled in-process (verify on),
// every accepted map is checked against the contract, and every refusal is classified:
//   input         the message says that features are closer than the clearance or that the
//                 free space is disconnected, and the environment's smallest feature distance
//                 is indeed within the compiler's clearance;
//   construction  anything else (the compiler could not build a map for a sane environment).
// Output: a Markdown summary on stdout (or JSON with --json). Exit 0 whatever the rate (it is a
// measurement), 1 on a tool error (bad option, unwritable directory), 2 on a command-line error.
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
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include <nlohmann/json.hpp>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/io.hpp"
#include "diffeomap/mapcompiler/decomposition.hpp"
#include "diffeomap/mapcompiler/normalize.hpp"
#include "diffeomap/mapcompiler/compile.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"
#include "diffeomap/text.hpp"
#include "envgen/envgen.hpp"

namespace {

namespace fs = std::filesystem;
namespace mc = diffeomap::mapcompiler;
using nlohmann::json;

constexpr const char* kCondMetric = "8";  // check_map's cond(Jφ) 99th percentile (informational)
constexpr const char* kInputClass = "input";
constexpr const char* kConstructionClass = "construction";
// Phrases of the compiler's messages that blame the input rather than the construction.
constexpr const char* kInputPhrases[] = {"less than the clearance", "disconnected"};

/// Command-line options.
struct Options {
  std::string tier = "both";  ///< wide, narrow or both
  int count = 100;            ///< environments per tier
  std::uint64_t seed = 1;     ///< suite seed
  int grid = 512;             ///< table nodes on the longer side
  std::string method;         ///< decomposition method ("" = auto if the compiler has it, else paper)
  std::string compare;        ///< a second method to compile with ("" = none)
  std::string out;            ///< directory for the environments
  bool json = false;          ///< JSON instead of Markdown
  int threads = 2;            ///< environments compiled at once (each with one thread)
};

/// One compilation of one environment with one method.
struct Compilation {
  bool accepted = false;
  std::string reason;            ///< the refusal message (refused only)
  std::string refusal;           ///< kInputClass or kConstructionClass (refused only)
  bool check_passed = false;     ///< every non-informational contract metric passes (accepted only)
  std::string check_failures;    ///< ids of the metrics `check` fails, with values (accepted only)
  std::optional<double> cond_p99;  ///< metric kCondMetric (accepted only, when reported)
  double seconds = 0.0;          ///< wall time of load + compile (with its verification), s
};

/// Everything measured on one environment.
struct Outcome {
  envgen::Tier tier = envgen::Tier::wide;
  int index = 0;
  std::string file;            ///< file name inside the output directory
  int obstacles = 0;           ///< obstacles generated
  double min_gap_km = 0.0;     ///< envgen::min_feature_distance, km
  double clearance_km = 0.0;   ///< the compiler's clearance for this environment, km
  Compilation main;            ///< with Options::method
  std::optional<Compilation> compared;  ///< with Options::compare
};

/// "auto" when the compiler's parse_method knows it, else "paper".
std::string default_method() {
  try {
    mc::parse_method("auto");
    return "auto";
  } catch (const diffeomap::Error&) {
    return "paper";
  }
}

/// The compiler's clearance for a region: TransformOptions::min_clearance × the diagonal of the
/// region's bounding box (as compile_environment measures it), km.
double compiler_clearance_km(const diffeomap::Ring& region) {
  return mc::CompileOptions{}.transform.min_clearance * diffeomap::bounding_box(region).extent().norm();
}

/// kInputClass or kConstructionClass for a refusal (see the file comment).
std::string classify(const std::string& message, double min_gap_km, double clearance_km) {
  if (min_gap_km > clearance_km) return kConstructionClass;
  for (const char* phrase : kInputPhrases)
    if (message.find(phrase) != std::string::npos) return kInputClass;
  return kConstructionClass;
}

/// Loads and compiles the environment file with one method (one thread, verify on); checks an
/// accepted map. A compiler error is a refusal, never a tool error.
Compilation compile_one(const std::string& path, const std::string& method, int grid, double min_gap_km,
                        double clearance_km) {
  Compilation c;
  const auto t0 = std::chrono::steady_clock::now();
  auto refuse = [&](const std::string& why) {
    c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    c.reason = why;
    c.refusal = classify(why, min_gap_km, clearance_km);
  };
  std::optional<diffeomap::formats::DmapFile> map;
  try {
    const diffeomap::formats::Environment env = mc::load_environment(path);
    mc::CompileOptions options;
    options.method = mc::parse_method(method);
    options.tabulate.grid_n = grid;
    options.tabulate.threads = 1;
    options.verify = true;
    map = mc::compile_environment(env, options);
  } catch (const diffeomap::Error& e) {
    refuse(e.what());
    return c;
  } catch (const std::exception& e) {  // a crash of the compiler is a refusal too, named as such
    refuse(std::string("internal error: ") + e.what());
    return c;
  }
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  c.accepted = true;
  const mc::CheckReport report = mc::check_map(*map);
  c.check_passed = report.passed();
  for (const auto& m : report.metrics) {
    if (m.id == kCondMetric) c.cond_p99 = m.value;
    if (!m.pass && !m.informational)
      c.check_failures += (c.check_failures.empty() ? "" : ", ") + m.id + " = " + std::to_string(m.value);
  }
  return c;
}

/// Generates, writes and compiles environment `index` of the tier.
Outcome measure(envgen::Tier tier, int index, const Options& o) {
  const envgen::Environment env = envgen::random_environment(tier, o.seed, index);
  Outcome r;
  r.tier = tier;
  r.index = index;
  r.file = env.name + ".geojson";
  r.obstacles = static_cast<int>(env.obstacles.size());
  r.min_gap_km = env.min_gap_km;
  r.clearance_km = compiler_clearance_km(env.region);
  const std::string path = (fs::path(o.out) / r.file).string();
  diffeomap::formats::write_file_atomically(path, envgen::to_geojson(env));
  r.main = compile_one(path, o.method, o.grid, r.min_gap_km, r.clearance_km);
  if (!o.compare.empty()) r.compared = compile_one(path, o.compare, o.grid, r.min_gap_km, r.clearance_km);
  return r;
}

/// Measures every (tier, index) job on `threads` workers; progress on stderr when it is a tty.
/// @throws diffeomap::Error with the first tool error of any worker
std::vector<Outcome> measure_all(const std::vector<std::pair<envgen::Tier, int>>& jobs, const Options& o) {
  std::vector<Outcome> results(jobs.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::mutex m;
  std::string error;
  const bool tty = ::isatty(2);
  auto worker = [&]() {
    for (std::size_t j; (j = next++) < jobs.size();) {
      try {
        results[j] = measure(jobs[j].first, jobs[j].second, o);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(m);
        if (error.empty()) error = e.what();
        next = jobs.size();
      }
      const int d = ++done;
      if (tty) {
        std::lock_guard<std::mutex> lock(m);
        std::fprintf(stderr, "\racceptance: %d/%zu environments", d, jobs.size());
        std::fflush(stderr);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::min<int>(o.threads, static_cast<int>(jobs.size())); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (tty) std::fprintf(stderr, "\n");
  if (!error.empty()) throw diffeomap::Error(error);
  return results;
}


/// The summary of one method over one tier's outcomes.
struct MethodSummary {
  int total = 0, accepted = 0, input_refusals = 0, construction_refusals = 0, check_passed = 0;
  double cond_p99_median = std::nan("");  ///< over its accepted maps
  double seconds_median = std::nan(""), seconds_max = std::nan("");
};

MethodSummary summarize(const std::vector<const Compilation*>& runs) {
  MethodSummary s;
  std::vector<double> cond, seconds;
  for (const Compilation* c : runs) {
    ++s.total;
    seconds.push_back(c->seconds);
    if (!c->accepted) {
      (c->refusal == kInputClass ? s.input_refusals : s.construction_refusals)++;
      continue;
    }
    ++s.accepted;
    s.check_passed += c->check_passed ? 1 : 0;
    if (c->cond_p99) cond.push_back(*c->cond_p99);
  }
  s.cond_p99_median = envgen::median(cond);
  s.seconds_median = envgen::median(seconds);
  if (!seconds.empty()) s.seconds_max = *std::max_element(seconds.begin(), seconds.end());
  return s;
}

/// cond p99 medians over the maps both methods accept.
struct Comparison {
  int both = 0;  ///< maps both accept (with a cond p99 each)
  double main_median = std::nan(""), compared_median = std::nan("");
  double ratio = std::nan("");  ///< main_median / compared_median
};

Comparison compare(const std::vector<const Outcome*>& outcomes) {
  Comparison c;
  std::vector<double> a, b;
  for (const Outcome* r : outcomes)
    if (r->compared && r->main.cond_p99 && r->compared->cond_p99) {
      a.push_back(*r->main.cond_p99);
      b.push_back(*r->compared->cond_p99);
    }
  c.both = static_cast<int>(a.size());
  c.main_median = envgen::median(a);
  c.compared_median = envgen::median(b);
  c.ratio = c.main_median / c.compared_median;
  return c;
}

/// One tier's outcomes, summarised.
struct TierReport {
  std::string tier;
  std::vector<const Outcome*> outcomes;
  MethodSummary main;
  std::optional<MethodSummary> compared;
  std::optional<Comparison> comparison;
};

TierReport tier_report(envgen::Tier tier, const std::vector<Outcome>& all) {
  TierReport t;
  t.tier = envgen::to_string(tier);
  std::vector<const Compilation*> main, compared;
  for (const Outcome& r : all)
    if (r.tier == tier) {
      t.outcomes.push_back(&r);
      main.push_back(&r.main);
      if (r.compared) compared.push_back(&*r.compared);
    }
  t.main = summarize(main);
  if (!compared.empty()) {
    t.compared = summarize(compared);
    t.comparison = compare(t.outcomes);
  }
  return t;
}

double percent(int part, int whole) { return whole > 0 ? 100.0 * part / whole : 0.0; }

/// A number for Markdown: "n/a" for NaN, else with `digits` decimals.
std::string fmt(double v, int digits = 2) {
  if (std::isnan(v)) return "n/a";
  return diffeomap::printf_string("%.*f", digits, v);
}

/// A message fit for a Markdown table cell.
std::string cell(std::string s) {
  std::string out;
  for (char ch : s) out += ch == '|' ? std::string("\\|") : ch == '\n' ? std::string(" ") : std::string(1, ch);
  return out;
}

void print_refusals(std::ostream& os, const TierReport& t, const std::string& method, bool compared) {
  os << "\n| file | min gap km | class | reason (" << method << ") |\n|---|---|---|---|\n";
  for (const Outcome* r : t.outcomes) {
    const Compilation& c = compared ? *r->compared : r->main;
    if (c.accepted) continue;
    os << "| " << r->file << " | " << fmt(r->min_gap_km, 4) << " | " << c.refusal << " | " << cell(c.reason) << " |\n";
  }
}

void print_markdown(std::ostream& os, const std::vector<TierReport>& tiers, const Options& o) {
  os << "# Compiler acceptance on envgen's random environments\n\n"
     << "method " << o.method << (o.compare.empty() ? "" : ", compared with " + o.compare) << "; suite seed " << o.seed
     << "; grid " << o.grid << "; environments in " << o.out << "\n";
  for (const TierReport& t : tiers) {
    const MethodSummary& s = t.main;
    os << "\n## " << t.tier << ": " << s.accepted << "/" << s.total << " accepted ("
       << fmt(percent(s.accepted, s.total), 1) << " %)\n\n"
       << "- refusals: " << s.total - s.accepted << " (input " << s.input_refusals << ", construction "
       << s.construction_refusals << ")\n"
       << "- accepted maps passing every contract metric: " << s.check_passed << "/" << s.accepted << "\n"
       << "- cond p99 (metric " << kCondMetric << "), median over accepted maps: " << fmt(s.cond_p99_median) << "\n"
       << "- compile time (" << o.method << "): median " << fmt(s.seconds_median) << " s, max " << fmt(s.seconds_max)
       << " s\n";
    if (t.compared) {
      const MethodSummary& p = *t.compared;
      const Comparison& c = *t.comparison;
      os << "- " << o.compare << ": " << p.accepted << "/" << p.total << " accepted ("
         << fmt(percent(p.accepted, p.total), 1) << " %), compile time median " << fmt(p.seconds_median)
         << " s, max " << fmt(p.seconds_max) << " s\n"
         << "- cond p99 median over the " << c.both << " maps both accept: " << o.method << " " << fmt(c.main_median)
         << ", " << o.compare << " " << fmt(c.compared_median) << ", ratio " << fmt(c.ratio, 3) << "\n";
    }
    if (s.check_passed < s.accepted) {
      os << "\nAccepted maps that `check` (default samples) fails:\n\n";
      for (const Outcome* r : t.outcomes)
        if (r->main.accepted && !r->main.check_passed) os << "- " << r->file << ": " << r->main.check_failures << "\n";
    }
    if (s.accepted < s.total) print_refusals(os, t, o.method, false);
    if (t.compared && t.compared->accepted < t.compared->total) print_refusals(os, t, o.compare, true);
  }
}

/// NaN as JSON null.
json number(double v) { return std::isnan(v) ? json(nullptr) : json(v); }

json summary_json(const MethodSummary& s) {
  return {{"total", s.total},
          {"accepted", s.accepted},
          {"accepted_percent", percent(s.accepted, s.total)},
          {"input_refusals", s.input_refusals},
          {"construction_refusals", s.construction_refusals},
          {"check_passed", s.check_passed},
          {"cond_p99_median", number(s.cond_p99_median)},
          {"compile_seconds_median", number(s.seconds_median)},
          {"compile_seconds_max", number(s.seconds_max)}};
}

json compilation_json(const Compilation& c) {
  json j = {{"accepted", c.accepted}, {"seconds", c.seconds}};
  if (c.accepted) {
    j["check_passed"] = c.check_passed;
    if (!c.check_failures.empty()) j["check_failures"] = c.check_failures;
    j["cond_p99"] = c.cond_p99 ? json(*c.cond_p99) : json(nullptr);
  } else {
    j["class"] = c.refusal;
    j["reason"] = c.reason;
  }
  return j;
}

json report_json(const std::vector<TierReport>& tiers, const Options& o) {
  json j = {{"method", o.method}, {"seed", o.seed}, {"grid", o.grid}, {"count", o.count}, {"out", o.out}};
  if (!o.compare.empty()) j["compare"] = o.compare;
  json per_tier = json::object();
  for (const TierReport& t : tiers) {
    json tj = {{"summary", summary_json(t.main)}};
    if (t.compared) {
      tj["compare_summary"] = summary_json(*t.compared);
      tj["comparison"] = {{"both_accepted", t.comparison->both},
                          {"cond_p99_median", number(t.comparison->main_median)},
                          {"compare_cond_p99_median", number(t.comparison->compared_median)},
                          {"ratio", number(t.comparison->ratio)}};
    }
    json envs = json::array();
    for (const Outcome* r : t.outcomes) {
      json e = {{"file", r->file},
                {"index", r->index},
                {"obstacles", r->obstacles},
                {"min_gap_km", r->min_gap_km},
                {"compiler_clearance_km", r->clearance_km},
                {"result", compilation_json(r->main)}};
      if (r->compared) e["compare_result"] = compilation_json(*r->compared);
      envs.push_back(e);
    }
    tj["environments"] = envs;
    per_tier[t.tier] = tj;
  }
  j["tiers"] = per_tier;
  return j;
}

/// The tiers the --tier option names.
std::vector<envgen::Tier> tiers_of(const std::string& name) {
  if (name == "wide") return {envgen::Tier::wide};
  if (name == "narrow") return {envgen::Tier::narrow};
  return {envgen::Tier::wide, envgen::Tier::narrow};
}

void run(Options o) {
  if (o.count < 1) throw diffeomap::Error("--count: " + std::to_string(o.count) + " is below 1");
  if (o.grid < 3 || o.grid > 8192)
    throw diffeomap::Error("--grid: " + std::to_string(o.grid) + " is outside [3, 8192]");
  if (o.threads < 1) throw diffeomap::Error("--threads: " + std::to_string(o.threads) + " is below 1");
  if (o.method.empty()) o.method = default_method();
  mc::parse_method(o.method);  // a bad name is a tool error, not a refusal
  if (!o.compare.empty()) mc::parse_method(o.compare);
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw diffeomap::Error(o.out + ": cannot create the directory (" + ec.message() + ")");
  const std::vector<envgen::Tier> tiers = tiers_of(o.tier);
  std::vector<std::pair<envgen::Tier, int>> jobs;
  for (envgen::Tier t : tiers)
    for (int i = 0; i < o.count; ++i) jobs.emplace_back(t, i);
  const std::vector<Outcome> outcomes = measure_all(jobs, o);
  std::vector<TierReport> reports;
  for (envgen::Tier t : tiers) reports.push_back(tier_report(t, outcomes));
  if (o.json)
    std::cout << report_json(reports, o).dump(2) << "\n";
  else
    print_markdown(std::cout, reports, o);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "acceptance — compiles envgen's random environments (tiers wide and narrow, distributions fixed in\n"
      "envgen.hpp) in-process and reports how many the compiler accepts, why it refuses the others\n"
      "(input or construction), whether accepted maps pass the contract check and their cond p99.\n"
      "A measurement: exit 0 whatever the rate; 1 on a tool error."};
  Options o;
  app.add_option("--tier", o.tier, "wide, narrow or both (default both)")
      ->check(CLI::IsMember({"wide", "narrow", "both"}));
  app.add_option("--count", o.count, "environments per tier (default 100)");
  app.add_option("--seed", o.seed, "suite seed (default 1)");
  app.add_option("--grid", o.grid, "table nodes on the longer side (default 512)");
  app.add_option("--method", o.method, "decomposition method (default auto if the compiler has it, else paper)");
  app.add_option("--compare", o.compare, "also compile with this method (e.g. paper) and compare cond p99");
  app.add_option("--out", o.out, "directory for the environment files")->required();
  app.add_flag("--json", o.json, "print the report as JSON instead of Markdown");
  app.add_option("--threads", o.threads, "environments compiled at once, one thread each (default 2)");
  try {
    app.parse(argc, argv);
    run(o);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::cerr << "acceptance: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
