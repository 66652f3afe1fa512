#!/usr/bin/env python3
"""Targets that move, measured: prediction on against off, the sweep and the oracle.

Usage: moving_targets.py SEARCHSIM SET_DIR [--runs 20] [--setting paper|sar] [--out DIR]
For every scenario of a frozen set (SET_DIR/*.json but set.json; `searchsim scenarios
generate`), two kinds of motion: walking (1 m/s, D = 1 m²/s) and drifting (0.5 m/s,
D = 5 m²/s), all targets of a scenario in one direction drawn from the scenario's name (the maps
predict with the mean drift, so a common direction is what they can know). Each is benched with
the cooperative search (prediction on, the default, and `coverage.predict = false`), the sweep
and the oracle. Prints a Markdown table per kind and writes DIR/moving_targets.json.

Two settings (docs/results.md, "Targets that move"):
  paper  the scenarios as generated: 100 m/s UAVs, sigma = 1 km, targets at their means, 500 s;
         the search ends before a target has moved one cell, so prediction has nothing to win.
  sar    a search-and-rescue setting: 15 m/s multicopters, a last known position known to
         sigma = 300 m, targets drawn from the prior (mass prior), 1200 s of flight; a walker
         moves 4 sigma before the horizon.
"""
import argparse
import hashlib
import json
import math
import os
import subprocess
import sys
import tempfile

KINDS = {"walking": (1.0, 1.0), "drifting": (0.5, 5.0)}  # speed m/s, D m²/s
# Overrides per setting (the `_km` keys are kilometres whatever the scenario's unit).
SETTINGS = {
    "paper": [],
    "sar": ["uavs.speed_km_s=0.015", "targets.sigma_km=0.3", "targets.truth=sampled", "targets.prior=mass",
            "time.horizon_s=1200"],
}


def unit_per_m(scenario):
    """The scenario's length unit per metre (km scenarios: 0.001)."""
    with open(scenario) as f:
        units = json.load(f).get("units", "km")
    return 0.001 if units == "km" else 1.0


def direction(name):
    h = int(hashlib.sha256(name.encode()).hexdigest()[:8], 16)
    return 2.0 * math.pi * h / 0x100000000


def overrides(setting, scenario, kind):
    """The `--set` overrides of one scenario and kind of motion in a setting: the setting's, then
    the targets' motion in the direction drawn from the scenario's name. results.sh draws its
    pictures with these too."""
    name = os.path.splitext(os.path.basename(scenario))[0]
    u = unit_per_m(scenario)
    speed, diffusion = KINDS[kind]
    th = direction(name)
    motion = {"drift": [speed * u * math.cos(th), speed * u * math.sin(th)], "diffusion": diffusion * u * u}
    return SETTINGS[setting] + ["targets.motion=" + json.dumps(motion)]


def bench(searchsim, scenario, runs, algorithms, sets):
    cmd = [searchsim, "bench", scenario, "--runs", str(runs), "--threads", "2", "--algorithms", algorithms,
           "--json", "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    d = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return {a: {k: v.get(k) for k in ("found_at_horizon", "success_rate", "incursions", "target_incursions")}
            for a, v in d["algorithms"].items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("searchsim")
    ap.add_argument("set_dir")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--setting", choices=sorted(SETTINGS), default="paper")
    ap.add_argument("--out", default="out/moving_targets")
    a = ap.parse_args()
    scenarios = sorted(os.path.join(a.set_dir, f) for f in os.listdir(a.set_dir)
                       if f.endswith(".json") and f != "set.json")
    rows = {k: [] for k in KINDS}
    for scenario in scenarios:
        name = os.path.splitext(os.path.basename(scenario))[0]
        for kind in KINDS:
            sets = overrides(a.setting, scenario, kind)
            on = bench(a.searchsim, scenario, a.runs, "coverage,sweep,oracle", sets)
            off = bench(a.searchsim, scenario, a.runs, "coverage", sets + ["coverage.predict=false"])
            row = {"scenario": name, "on": on["coverage"], "off": off["coverage"], "sweep": on["sweep"],
                   "oracle": on["oracle"]}
            rows[kind].append(row)
            print(f"{kind:8s} {name}: found on {on['coverage']['found_at_horizon']:.2f} off "
                  f"{off['coverage']['found_at_horizon']:.2f} sweep {on['sweep']['found_at_horizon']:.2f} "
                  f"oracle {on['oracle']['found_at_horizon']:.2f}", file=sys.stderr, flush=True)
    os.makedirs(a.out, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=a.out)
    with os.fdopen(fd, "w") as f:
        json.dump({"runs": a.runs, "set": a.set_dir, "setting": a.setting, "overrides": SETTINGS[a.setting],
                   "kinds": KINDS, "rows": rows}, f, indent=1)
    os.replace(tmp, os.path.join(a.out, "moving_targets.json"))
    print(f"| {len(scenarios)} scenarios × {a.runs} runs | found at horizon, prediction on | off | on / off "
          "| sweep | on / sweep | oracle | success on / off | UAV incursions | target incursions |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for kind, rs in rows.items():
        mean = lambda alg, key="found_at_horizon": sum(r[alg][key] for r in rs) / len(rs)
        inc = sum(r[alg]["incursions"] for r in rs for alg in ("on", "off", "sweep", "oracle"))
        tinc = sum(r[alg]["target_incursions"] or 0 for r in rs for alg in ("on", "off", "sweep", "oracle"))
        on, off, sweep = mean("on"), mean("off"), mean("sweep")
        print(f"| {kind} | {on:.2f} | {off:.2f} | {on / off if off else float('nan'):.2f} | {sweep:.2f} | "
              f"{on / sweep if sweep else float('nan'):.2f} | {mean('oracle'):.2f} | "
              f"{100 * mean('on', 'success_rate'):.0f} % / {100 * mean('off', 'success_rate'):.0f} % | {inc} | {tinc} |")


if __name__ == "__main__":
    main()
