// `mapcompiler check OUT.dmap [--json]`: every property of the contract, pass/fail, exit 1 on a fail.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/mapcompiler/tabulate_check.hpp"

namespace diffeomap::app {
namespace {

struct CheckCmd {
  std::string input;
  bool json = false;
  int samples = 160;
  unsigned seed = 1;
  int threads = 0;  ///< 0: default_threads()
};

/// How many obstacles and elementary maps the text report lists (--json lists them all).
constexpr std::size_t kListedObstacles = 5, kListedContributors = 3;

nlohmann::json quantiles_json(const mapcompiler::Quantiles& q) {
  return {{"p50", q.p50}, {"p99", q.p99}, {"p999", q.p999}, {"max", q.max}, {"samples", q.samples}};
}

nlohmann::json condition_json(const mapcompiler::ConditionReport& c) {
  nlohmann::json j = {{"measured", quantiles_json(c.measured)},
                      {"estimate", quantiles_json(c.estimate)},
                      {"p99_ratio", c.p99_ratio},
                      {"worst_samples", c.worst_samples},
                      {"obstacles", nlohmann::json::array()},
                      {"contributors", nlohmann::json::array()}};
  for (const auto& o : c.obstacles)
    j["obstacles"].push_back({{"obstacle", o.obstacle},
                              {"perimeter", o.perimeter},
                              {"measured", quantiles_json(o.measured)},
                              {"estimate", quantiles_json(o.estimate)},
                              {"p99_ratio", o.p99_ratio}});
  for (const auto& m : c.contributors)
    j["contributors"].push_back({{"step", m.step},
                                 {"obstacle", m.obstacle},
                                 {"bay", m.bay},
                                 {"piece", m.piece_index},
                                 {"worst_samples", m.worst_samples},
                                 {"max_cond", m.max_cond}});
  return j;
}

void print_condition(const mapcompiler::ConditionReport& c) {
  if (!c.obstacles.empty()) std::printf("  cond(J_phi) beside the puncture estimate, obstacles by p99 ratio:\n");
  for (std::size_t k = 0; k < std::min(kListedObstacles, c.obstacles.size()); ++k) {
    const auto& o = c.obstacles[k];
    std::printf("    obstacle %d (perimeter %.4g): cond p50 / p99 / max %.3g / %.3g / %.3g, estimate %.3g / %.3g "
                "/ %.3g, p99 ratio %.2f over %d samples\n",
                o.obstacle, o.perimeter, o.measured.p50, o.measured.p99, o.measured.max, o.estimate.p50,
                o.estimate.p99, o.estimate.max, o.p99_ratio, o.measured.samples);
  }
  if (!c.contributors.empty())
    std::printf("  elementary maps most ill-conditioned at the worst 1 %% of samples (%d):\n", c.worst_samples);
  for (std::size_t k = 0; k < std::min(kListedContributors, c.contributors.size()); ++k) {
    const auto& m = c.contributors[k];
    const std::string owner = m.obstacle >= 0 ? "obstacle " + std::to_string(m.obstacle) : "bay " + std::to_string(m.bay);
    std::printf("    step %d (%s, piece %d): worst at %d samples, its own cond up to %.3g\n", m.step, owner.c_str(),
                m.piece_index, m.worst_samples, m.max_cond);
  }
}

void run_check(const CheckCmd& o) {
  const formats::DmapFile m = formats::read_dmap(o.input);
  mapcompiler::CheckOptions co;
  co.samples_per_side = o.samples;
  co.seed = o.seed;
  co.threads = o.threads > 0 ? o.threads : mapcompiler::default_threads();
  const mapcompiler::CheckReport r = mapcompiler::check_map(m, co);
  int failed = 0;
  std::string failed_ids;
  for (const auto& x : r.metrics)
    if (!x.pass && !x.informational) {
      ++failed;
      failed_ids += (failed_ids.empty() ? "" : ", ") + x.id;
    }
  if (o.json) {
    nlohmann::json j;
    j["file"] = o.input;
    j["passed"] = r.passed();
    j["free_samples"] = r.free_samples;
    j["target_samples"] = r.target_samples;
    j["metrics"] = nlohmann::json::array();
    for (const auto& x : r.metrics) {
      j["metrics"].push_back({{"id", x.id},
                              {"name", x.name},
                              {"value", x.value},
                              {"limit", x.limit},
                              {"status", x.pass ? "pass" : (x.informational ? "warn" : "fail")},
                              {"detail", x.detail}});
    }
    j["condition"] = condition_json(r.condition);
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%s: %d free samples, %d target samples\n", o.input.c_str(), r.free_samples, r.target_samples);
    for (const auto& x : r.metrics) {
      std::printf("  [%s] %-9s %-80s %.3g (limit %.3g)\n", x.pass ? "pass" : (x.informational ? "warn" : "FAIL"),
                  x.id.c_str(), x.name.c_str(), x.value, x.limit);
      if (!x.detail.empty()) std::printf("              %s\n", x.detail.c_str());
    }
    print_condition(r.condition);
    std::printf("%s\n", r.passed() ? "check passed" : "check FAILED");
  }
  std::fflush(stdout);
  if (!r.passed()) throw Error(o.input + ": check failed: " + std::to_string(failed) + " metric(s): " + failed_ids);
}

}  // namespace

void register_check(CLI::App& app) {
  auto o = std::make_shared<CheckCmd>();
  CLI::App* sub = app.add_subcommand(
      "check",
      "Validate a compiled map against the contract of docs/transformation.md: containment,\n"
      "exact round trip, table accuracy, det J > 0 and J vs finite differences, continuity\n"
      "across cell edges, coverage and the area integral, identity on the boundary, cond(J).\n"
      "Exit code 1 when any metric fails.");
  sub->add_option("DMAP", o->input, "compiled map (.dmap)")->required()->check(CLI::ExistingFile);
  sub->add_flag("--json", o->json, "print the report as JSON");
  sub->add_option("--samples", o->samples, "jittered samples per side of the bounding box (default 160)");
  sub->add_option("--seed", o->seed, "seed of the sample jitter (default 1)");
  sub->add_option("--threads", o->threads,
                  "worker threads (default: hardware, at most 8); the report does not depend on it");
  sub->callback([o]() { run_check(*o); });
}

}  // namespace diffeomap::app
