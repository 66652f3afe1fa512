"""searchsim benches and studies spread over a Dask cluster (docs/cluster.md).

``run(scenario, runs, algorithms, client)`` is ``searchsim bench`` with its runs cut into shards
that the workers of a ``dask.distributed.Client`` run; ``run_study(manifest, client)`` runs the
jobs of a ``searchsim study`` manifest the same way. Each task runs the searchsim executable on
one shard (``searchsim job MANIFEST INDEX``), and ``searchsim merge`` folds the shards: the
aggregation, the seeds and the checks (same map, same settings, no shard missing) are the CLI's
own, so the result is the CLI's JSON, equal run for run to an unsharded ``searchsim bench``.
The workers need the executable and the study folder at the same paths as the client (a shared
filesystem; on one machine, any LocalCluster). Pure Python: importing it needs no Dask.
"""
import json
import os
import pathlib
import shutil
import subprocess
import tempfile
import time

__all__ = ["run", "run_study", "run_job", "merge", "searchsim_path"]

_ALGORITHMS = ("coverage", "sweep", "random")


def _built_searchsim():
    """The searchsim built beside this package (recorded by CMake in _build_paths.py), if it is there."""
    try:
        from . import _build_paths
    except ImportError:  # a package assembled by hand
        return None
    path = _build_paths.SEARCHSIM
    return path if path and os.access(path, os.X_OK) else None


def searchsim_path(searchsim=None):
    """The searchsim executable: `searchsim`, else $DIFFEOMAP_SEARCHSIM, else the one built beside
    this package (its path recorded when the package was built), else searchsim on PATH."""
    path = searchsim or os.environ.get("DIFFEOMAP_SEARCHSIM") or _built_searchsim() or shutil.which("searchsim")
    if not path:
        raise FileNotFoundError("searchsim: not found: this package was built without it and there is none on PATH "
                                "(pass searchsim=PATH or set DIFFEOMAP_SEARCHSIM)")
    return str(path)


def _searchsim(searchsim, *args):
    """Runs searchsim; its one-line error becomes a RuntimeError."""
    done = subprocess.run([searchsim, *map(str, args)], capture_output=True, text=True)
    if done.returncode != 0:
        message = done.stderr.strip().splitlines()
        raise RuntimeError(message[-1] if message else f"searchsim {args[0]}: exit status {done.returncode}")
    return done.stdout


def run_job(searchsim, manifest, index):
    """Runs job `index` of a study manifest (it writes its shard file); returns `index`.

    The task a Dask worker runs: module-level, so that it pickles by name."""
    _searchsim(searchsim, "job", manifest, index)
    return index


def merge(inputs, searchsim=None, partial=False):
    """``searchsim merge --json`` of shard files and/or manifests, as a dict."""
    args = ["merge", *map(str, inputs), "--json"] + (["--partial"] if partial else [])
    return json.loads(_searchsim(searchsim_path(searchsim), *args))


def run_study(manifest, client=None, searchsim=None):
    """Runs every job of a ``searchsim study`` manifest and merges them.

    client: a dask.distributed.Client (None: the jobs run here, one after the other).
    Returns ``searchsim merge MANIFEST --json``: {"study": NAME, "cells": [bench result per cell]}.
    Raises RuntimeError with searchsim's message when a job fails."""
    exe = searchsim_path(searchsim)
    manifest = str(pathlib.Path(manifest).resolve())
    with open(manifest) as f:
        count = len(json.load(f)["jobs"])
    if client is None:
        for index in range(count):
            run_job(exe, manifest, index)
    else:
        # pure=False: a job is an action (it writes its shard), never a cached value.
        client.gather(client.map(run_job, [exe] * count, [manifest] * count, range(count), pure=False))
    return merge([manifest], exe)


def _default_shards(client, runs):
    """One shard per worker thread of the client (1 without one), at most one per run."""
    if client is None:
        return 1
    threads = sum(client.nthreads().values()) or 1
    return max(1, min(runs, threads))


def run(scenario, runs, algorithms=_ALGORITHMS, client=None, *, shards=None, first_seed=1, map="auto",
        horizon_s=None, overrides=None, searchsim=None, workdir=None):
    """``searchsim bench SCENARIO --runs RUNS --algorithms ...`` spread over a Dask client.

    scenario: scenario JSON path; runs: runs per algorithm (run r has seed first_seed + r, as the
    CLI); algorithms: names among coverage, sweep, random; client: dask.distributed.Client or
    None (run here); shards: jobs (default: the client's worker threads); map: "auto", "identity"
    or a .dmap path; horizon_s: horizon override in seconds; overrides: {"coverage.gain": 0.5,
    ...} as ``--set``; workdir: folder for the manifest and shards, which every worker must see
    (default: a temporary folder, removed afterwards).
    Returns the dict ``searchsim bench --json`` prints (scenario, runs, algorithms with per-run
    records and 95 % intervals, horizon_s, dt_s, targets, first_seed, map_fingerprint, settings),
    with elapsed_s (wall seconds, here) and shards."""
    started = time.monotonic()
    exe = searchsim_path(searchsim)
    if shards is None:
        shards = _default_shards(client, runs)
    spec = {"name": "bench", "scenarios": [str(pathlib.Path(scenario).resolve())], "algorithms": list(algorithms),
            "runs": int(runs), "shards": int(shards), "first_seed": int(first_seed),
            "map": map if map in ("auto", "identity") else str(pathlib.Path(map).resolve())}
    if horizon_s is not None:
        spec["horizon_s"] = float(horizon_s)
    if overrides:
        spec["grid"] = {path: [value] for path, value in overrides.items()}  # one cell
    folder = pathlib.Path(workdir) if workdir else pathlib.Path(tempfile.mkdtemp(prefix="diffeomap-bench-"))
    try:
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "spec.json").write_text(json.dumps(spec))
        _searchsim(exe, "study", folder / "spec.json", "--dir", folder)
        result = run_study(folder / "manifest.json", client, exe)["cells"][0]
    finally:
        if not workdir:
            shutil.rmtree(folder, ignore_errors=True)
    for key in ("cell", "label", "study"):
        result.pop(key, None)
    result["elapsed_s"] = time.monotonic() - started
    result["shards"] = int(shards)
    return result
