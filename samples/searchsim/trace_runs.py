#!/usr/bin/env python3
"""Why a preset finds what it finds: `searchsim run --explain` over several seeds, summed up.

Usage: trace_runs.py SEARCHSIM SCENARIO.json [SCENARIO.json ...] [--seeds 1-10] [--set K=V ...]
Prints one Markdown row per scenario: targets found, where the goals went (mean distance from a
UAV's goal to the nearest undeclared target, and the share of time its goal's cell was in its
field of view), goal switches per UAV and minute, UAV·s held by the safety step, and how many
targets never had their cell in any field of view while undeclared, and false targets.
"""
import argparse
import json
import os
import subprocess


def run(searchsim, scenario, seed, sets):
    cmd = [searchsim, "run", scenario, "--seed", str(seed), "--explain", "--json"]
    for s in sets:
        cmd += ["--set", s]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


def summary(runs):
    uavs = [u for r in runs for u in r["explanation"]["uavs"]]
    targets = [t for r in runs for t in r["explanation"]["targets"]]
    steps = sum(u["goal_steps"] for u in uavs)
    dist = sum(u["mean_goal_to_target"] * u["goal_steps"] for u in uavs if u["goal_steps"]) / max(steps, 1)
    seconds = sum(r["steps"] * r["dt_s"] for r in runs) * len(uavs) / max(len(runs), 1)
    undeclared = [t for t in targets if t["declared_s"] is None]
    return {
        "found": sum(r["found"] for r in runs) / len(runs),
        "false": sum(r["false_targets"] for r in runs) / len(runs),
        "targets": runs[0]["targets"],
        "goal_to_target": dist,
        "goal_in_view": sum(u["goal_in_view_s"] for u in uavs) / max(steps * runs[0]["dt_s"], 1e-9),
        "switches_per_min": 60 * sum(u["goal_switches"] for u in uavs) / max(seconds, 1e-9),
        "held_uav_s": sum(u["held_steps"] for u in uavs) * runs[0]["dt_s"] / len(runs),
        "never_in_view": sum(1 for t in undeclared if t["looks_undeclared"] == 0) / len(runs),
        "in_view_undeclared": sum(1 for t in undeclared if t["looks_undeclared"] > 0) / len(runs),
        "closest_undeclared": sum(t["closest_undeclared"] or 0 for t in undeclared) / max(len(undeclared), 1),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("searchsim")
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--seeds", default="1-10", help="first-last")
    ap.add_argument("--set", action="append", default=[], help="a scenario override (repeatable)")
    a = ap.parse_args()
    first, last = (int(x) for x in a.seeds.split("-"))
    print(f"| {a.seeds.replace('-', '…')} seeds | found | goal to nearest undeclared target | goal's cell in view "
          "| goal switches per UAV·min | UAV·s held by the safety step | undeclared targets never in view "
          "| undeclared targets in view | their closest approach | false targets |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for scenario in a.scenarios:
        runs = []
        for seed in range(first, last + 1):
            r = run(a.searchsim, scenario, seed, a.set)
            m = r.get("metrics", r)
            runs.append({"found": m["found"], "false_targets": m["false_targets"], "targets": m["targets"], "steps": m["steps"],
                         "dt_s": r.get("dt_s", 1.0), "explanation": r["explanation"]})
        s = summary(runs)
        name = os.path.splitext(os.path.basename(scenario))[0]
        print(f"| {name} | {s['found']:.2f} of {s['targets']} | {s['goal_to_target']:.2f} | "
              f"{100 * s['goal_in_view']:.1f} % | {s['switches_per_min']:.1f} | {s['held_uav_s']:.1f} | "
              f"{s['never_in_view']:.2f} | {s['in_view_undeclared']:.2f} | {s['closest_undeclared']:.2f} | {s['false']:.2f} |")


if __name__ == "__main__":
    main()
