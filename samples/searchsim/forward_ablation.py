#!/usr/bin/env python3
"""The forward ablation of docs/results.md: from the literal preset, add one change at a time.

Starts from `coverage.preset = paper` (the literal Algorithm 1) and, each round, benches every
change not yet taken on top of those taken, on every scenario given. The change that gains most is
taken: more successes summed over the scenarios, then more targets found at the horizon, then a
shorter mean time. It stops when the first scenario's success rate reaches --target (the paper's
94 %), or when no change gains any more.

Usage: forward_ablation.py SEARCHSIM SCENARIO.json [SCENARIO.json ...] --out DIR [--runs 50]
Writes DIR/forward_ablation.json (every bench of every round) and DIR/forward_ablation.md (the
table of the steps taken, then the full matrix of rounds), and prints the Markdown.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

# Every change the forward ablation may take: its name, the scenario fields it sets (the engineered
# preset's value), the place of the paper it departs from, and what the paper says there.
CHANGES = [
    {"name": "goal=footprint", "set": ["coverage.goal=footprint"],
     "paper": "eq. 31-33 (the law steers the airframe onto φ⁻¹(C̄))",
     "kind": "silent: eq. 1 puts the field of view 73-273 m ahead, the law never says which point should reach the goal"},
    {"name": "pick=greedy", "set": ["coverage.pick=greedy"],
     "paper": "eq. 30 (the goal is the Voronoi cell's centroid)",
     "kind": "wrong for search: the centroid of truncated Gaussians lies where no target is (search.md)"},
    {"name": "stage_switch=information", "set": ["coverage.stage_switch=information"],
     "paper": "Algorithm 1, T1 → T2 when the UAV has reached its centroid",
     "kind": "ambiguous: no tolerance, and a UAV at v_max with a turn limit cannot stop"},
    {"name": "fusion=observations", "set": ["coverage.fusion=observations"],
     "paper": "eq. 19-20 (consensus of the neighbours' maps)",
     "kind": "not wrong: a replacement (each UAV applies its neighbours' outcomes)"},
    {"name": "route=roadmap", "set": ["coverage.route=roadmap"],
     "paper": "Sec. 4.2 (the law in Q̂ alone avoids the obstacles)",
     "kind": "silent: the discrete step and the turn limit let a wall hold a UAV"},
    {"name": "plan=peaks", "set": ["coverage.plan=peaks", "coverage.peak_share=0.95"],
     "paper": "Algorithm 1 (every UAV's goal from its Voronoi cell, eq. 28-30)",
     "kind": "not wrong: a replacement (the fused belief's peaks on a min-makespan plan)"},
    {"name": "pattern=spiral", "set": ["coverage.pattern=spiral"],
     "paper": "Algorithm 1 (no pattern)",
     "kind": "silent: an addition for UAVs without a planned peak (acts with plan=peaks only)"},
    {"name": "gain=0.3", "set": ["coverage.gain=0.3"],
     "paper": "eq. 31 (gain k)",
     "kind": "silent: k is not given; k·Δt = 1 flies hexagons round the goal"},
    {"name": "confirm_looks=5", "set": ["coverage.confirm_looks=5"],
     "paper": "Sec. 3.2 (a cell past P_max is a target)",
     "kind": "silent on false alarms: with p_a = 0.1 two false looks near a mean declare"},
    {"name": "found_clear_radius=1km", "set": ["coverage.found_clear_radius_km=1"],
     "paper": "Algorithm 1 (what a found target does)",
     "kind": "silent (search.md: say what you do)"},
    {"name": "candidate_tp=P_max", "set": ["coverage.candidate_tp=0.9"],
     "paper": "eq. 7 (γ = −TP ln TP in stage T2)",
     "kind": "wrong for search: a cell past P_max becomes the least attractive"},
]

KEYS = ("success_rate", "mean_time_all_s", "found_at_horizon", "ratio_to_bound", "mean_held_s",
        "false_targets", "incursions")


def bench(searchsim, scenario, sets, runs, extra):
    """One `searchsim bench` of the cooperative search: its summary numbers."""
    cmd = [searchsim, "bench", scenario, "--runs", str(runs), "--threads", "2", "--algorithms",
           "coverage", "--json", "--quiet", "--set", "coverage.preset=paper"] + extra
    for s in sets:
        cmd += ["--set", s]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    d = json.loads(out)
    c = d["algorithms"]["coverage"]
    r = {k: c.get(k) for k in KEYS}
    r["bound_s"] = d["bound_s"]
    return r


def score(results):
    """The order the ablation maximises: successes, then found at the horizon, then −time."""
    success = sum(r["success_rate"] for r in results)
    found = sum(r["found_at_horizon"] for r in results)
    time = sum(r["mean_time_all_s"] or 1e9 for r in results)
    return (round(success, 9), round(found, 9), -time)


def label(scenario):
    return os.path.splitext(os.path.basename(scenario))[0]


def cell(r):
    t = "N/A" if r["mean_time_all_s"] is None else f"{r['mean_time_all_s']:.1f}"
    q = "N/A" if r["ratio_to_bound"] is None else f"{r['ratio_to_bound']:.2f}"
    return f"{100 * r['success_rate']:.0f} % / {t} / {r['found_at_horizon']:.2f} / {q}"


def markdown(scenarios, steps, rounds, runs):
    names = [label(s) for s in scenarios]
    lines = [f"| step ({runs} runs each) | change taken | " + " | ".join(
        f"{n}: success / mean time (s) / found at 500 s / ratio to bound" for n in names)
        + " | departs from | the paper there |",
        "|---|---|" + "---|" * len(names) + "---|---|"]
    for i, st in enumerate(steps):
        ch = st["change"]
        lines.append(f"| {i} | {ch['name'] if ch else 'literal (preset = paper)'} | "
                     + " | ".join(cell(r) for r in st["results"]) + " | "
                     + (f"{ch['paper']} | {ch['kind']} |" if ch else " | |"))
    lines += ["", "Every round (found at 500 s summed over " + " and ".join(names)
              + "; the change taken in bold):", ""]
    all_names = [c["name"] for c in CHANGES]
    lines.append("| change | " + " | ".join(f"round {i + 1}" for i in range(len(rounds))) + " |")
    lines.append("|---|" + "---|" * len(rounds))
    for n in all_names:
        row = []
        for rd in rounds:
            e = next((x for x in rd["tried"] if x["change"] == n), None)
            if e is None:
                row.append("")
                continue
            v = f"{sum(r['found_at_horizon'] for r in e['results']):.2f}"
            row.append(f"**{v}**" if rd.get("taken") == n else v)
        lines.append(f"| {n} | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("searchsim")
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--out", required=True)
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--target", type=float, default=0.94, help="stop at this success on the first scenario")
    ap.add_argument("--map", help="a .dmap for every scenario (default: searchsim's auto)")
    a = ap.parse_args()
    extra = ["--map", a.map] if a.map else []
    taken, sets = [], []
    current = [bench(a.searchsim, s, sets, a.runs, extra) for s in a.scenarios]
    steps = [{"change": None, "results": current}]
    rounds = []
    while current[0]["success_rate"] < a.target:
        tried = []
        for ch in CHANGES:
            if ch["name"] in taken:
                continue
            res = [bench(a.searchsim, s, sets + ch["set"], a.runs, extra) for s in a.scenarios]
            tried.append({"change": ch["name"], "results": res})
            print(f"round {len(rounds) + 1}: {ch['name']:26s} " + "  ".join(cell(r) for r in res),
                  file=sys.stderr, flush=True)
        rd = {"tried": tried}
        rounds.append(rd)
        if not tried:
            break
        best = max(tried, key=lambda e: score(e["results"]))
        if score(best["results"]) <= score(current):
            break
        rd["taken"] = best["change"]
        ch = next(c for c in CHANGES if c["name"] == best["change"])
        taken.append(ch["name"])
        sets += ch["set"]
        current = best["results"]
        steps.append({"change": ch, "results": current})
    os.makedirs(a.out, exist_ok=True)
    doc = {"runs": a.runs, "scenarios": a.scenarios, "taken": taken, "sets": sets,
           "steps": steps, "rounds": rounds}
    for name, text in (("forward_ablation.json", json.dumps(doc, indent=1)),
                       ("forward_ablation.md", markdown(a.scenarios, steps, rounds, a.runs))):
        fd, tmp = tempfile.mkstemp(dir=a.out)
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, os.path.join(a.out, name))
    print(markdown(a.scenarios, steps, rounds, a.runs))


if __name__ == "__main__":
    main()
