#!/usr/bin/env python3
"""Real-data acceptance: prepare, compile and check every place of places.json with default options.

usage: acceptance.py --data DIR --mapcompiler BIN [--out DIR] [--split tune|measure|all]
                     [--only NAME ...] [--grid N] [--unseen-seed S] [--json]

DIR holds the files named in places.json (samples/real/README.md says where each comes from).
Prints a Markdown table per place: vertices, obstacles, prepare and compile time, peak memory,
check verdict. Exit 1 when a place fails. Each child's peak memory comes from wait4's rusage.

Compile verifies its map on check's default samples (seed 1), so passing check there is partly
fitted to them. A map that passes is checked again at --unseen-seed, a seed no step of compile
draws from, and that verdict is reported beside the first (it does not set the exit code).
"""
import argparse
import json
import os
import subprocess
import sys
import time


TIMEOUT = 0


def run(cmd, log):
    """Runs cmd (under coreutils timeout when --timeout is set); returns (exit code, seconds, peak
    RSS MB, stdout). Exit code 124 means the time ran out."""
    if TIMEOUT:
        cmd = ["timeout", str(TIMEOUT)] + cmd
    t0 = time.monotonic()
    with open(log, "w") as err:
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err, text=True)
        out = p.stdout.read()
        _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, time.monotonic() - t0, usage.ru_maxrss / 1024.0, out


def last_line(path):
    """The first line of the error (a message's first line names the problem)."""
    with open(path) as f:
        lines = [l.rstrip() for l in f if l.strip()]
    errors = [l for l in lines if l.startswith("mapcompiler:")]
    return (errors[0] if errors else lines[-1] if lines else "no output (time out?)").strip()


def failed_items(report, log):
    """The ids of the items a check report (its stdout) says failed, e.g. "2.backward, 6.cover";
    else the error line of its log."""
    ids = [l.split()[1] for l in report.splitlines() if l.strip().startswith("[FAIL]")]
    return ", ".join(ids) if ids else last_line(log)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", required=True, help="folder with the places' files")
    ap.add_argument("--mapcompiler", required=True)
    ap.add_argument("--places", default=os.path.join(here, "places.json"))
    ap.add_argument("--out", default="out/acceptance-real")
    ap.add_argument("--split", default="all", choices=["tune", "measure", "all"])
    ap.add_argument("--only", nargs="*", default=[])
    ap.add_argument("--grid", type=int, default=0, help="compile grid (0: compile's default)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--timeout", type=int, default=0, help="seconds per command (0: none); a place over it fails")
    ap.add_argument("--unseen-seed", type=int, default=2027,
                    help="check a passing map again at this seed, which compile never draws from (0: skip)")
    a = ap.parse_args()
    global TIMEOUT
    TIMEOUT = a.timeout
    os.makedirs(a.out, exist_ok=True)
    places = json.load(open(a.places))
    # The cost bound of issue 31 is relative: 15 x scenario 2's compile, measured in this run,
    # per 1000 obstacles (at least 15 x for every place).
    s2 = os.path.join(here, "..", "scenario2.geojson")
    grid = ["--grid", str(a.grid)] if a.grid else []
    _, s2_secs, _, _ = run([a.mapcompiler, "compile", s2, "-o", os.path.join(a.out, "scenario2.dmap")] + grid,
                           os.path.join(a.out, "scenario2.compile.log"))
    print(f"scenario 2 compiles in {s2_secs:.2f} s", file=sys.stderr, flush=True)
    rows, failed = [], 0
    for p in places:
        if a.split != "all" and p["split"] != a.split:
            continue
        if a.only and p["name"] not in a.only:
            continue
        src = os.path.join(a.data, p["file"])
        if not os.path.exists(src):
            print(f"skip {p['name']}: {src} is missing", file=sys.stderr)
            continue
        base = os.path.join(a.out, p["name"])
        row = {"name": p["name"], "kind": p["kind"], "split": p["split"]}
        code, secs, mb, out = run([a.mapcompiler, "prepare", src, "-o", base + ".geojson", "--json"] + p["prepare_args"],
                                  base + ".prepare.log")
        row.update(prepare_s=round(secs, 2), prepare_mb=round(mb))
        if code != 0:
            row["result"] = "prepare failed: " + last_line(base + ".prepare.log")
        else:
            rep = json.loads(out)
            row.update(obstacles=rep["obstacles"], vertices=rep["vertices"],
                       lost_pct=round(100 * rep["free_area_lost_fraction"], 2))
            code, secs, mb, _ = run([a.mapcompiler, "compile", base + ".geojson", "-o", base + ".dmap"] + grid,
                                    base + ".compile.log")
            bound = 15 * s2_secs * max(1.0, rep["obstacles"] / 1000)
            row.update(compile_s=round(secs, 1), compile_mb=round(mb), bound_s=round(bound, 1),
                       within_bound=secs <= bound)
            if code != 0:
                row["result"] = "compile failed: " + last_line(base + ".compile.log")
            else:
                code, _, _, _ = run([a.mapcompiler, "check", base + ".dmap"], base + ".check.log")
                row["result"] = "ok" if code == 0 else "check failed: " + last_line(base + ".check.log")
                if code == 0 and a.unseen_seed:
                    log = base + ".check-unseen.log"
                    code, _, _, report = run([a.mapcompiler, "check", base + ".dmap", "--seed", str(a.unseen_seed)], log)
                    row["unseen_seed_result"] = "ok" if code == 0 else failed_items(report, log)
        failed += row["result"] != "ok"
        rows.append(row)
        print(f"{p['name']}: {row['result']}", file=sys.stderr, flush=True)
    if a.json:
        print(json.dumps(rows, indent=1))
    else:
        print(f"scenario 2: {s2_secs:.2f} s\n")
        print("| place | split | obstacles | vertices | free lost % | prepare s | compile s | bound s | compile MB | result "
              f"| check at seed {a.unseen_seed} |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['name']} | {r['split']} | {r.get('obstacles', '')} | {r.get('vertices', '')} | "
                  f"{r.get('lost_pct', '')} | {r['prepare_s']} | {r.get('compile_s', '')} | {r.get('bound_s', '')} | "
                  f"{r.get('compile_mb', '')} | {r['result'][:160]} | {r.get('unseen_seed_result', '')} |")
        ok = sum(r["result"] == "ok" for r in rows)
        print(f"\n{ok} of {len(rows)} places prepared, compiled and passed check")
        if a.unseen_seed:
            unseen = sum(r.get("unseen_seed_result") == "ok" for r in rows)
            print(f"{unseen} of {ok} passed check again at the unseen seed {a.unseen_seed}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
