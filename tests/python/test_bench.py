"""diffeomap.bench on a Dask LocalCluster of 2 worker processes: the result equals the CLI's
unsharded `searchsim bench` with the same seeds, run for run (tests/cluster/same_results.py),
and the shards ran on both workers."""
import json
import subprocess
import sys

import pytest

from conftest import SAMPLES, SOURCE, tool

sys.path.insert(0, str(SOURCE / "tests" / "cluster"))
from same_results import comparable, first_difference  # noqa: E402

# scenario1 on the golden map (nothing to compile), 6 runs, 150 s: about a second of runs.
SCENARIO = SAMPLES / "scenario1.json"
MAP = SOURCE / "tests" / "golden" / "scenario1-v1.dmap"
ALGORITHMS = ["coverage", "sweep"]


def cli_bench(searchsim, runs, *extra):
    out = subprocess.run([searchsim, "bench", str(SCENARIO), "--runs", str(runs), "--horizon", "150", "--map",
                          str(MAP), "--algorithms", ",".join(ALGORITHMS), "--threads", "1", "--quiet", "--json",
                          *extra], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def test_dask_bench_equals_the_cli_run_for_run(tmp_path):
    distributed = pytest.importorskip("distributed")
    import diffeomap.bench

    searchsim = tool("searchsim")
    expected = cli_bench(searchsim, 6)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40, local_directory=str(tmp_path / "dask")) as cluster, \
            distributed.Client(cluster) as client:
        with distributed.get_task_stream(client) as stream:
            got = diffeomap.bench.run(SCENARIO, 6, ALGORITHMS, client, map=MAP, horizon_s=150, searchsim=searchsim,
                                      workdir=tmp_path / "study")
        workers = {task["worker"] for task in stream.data}
    assert got["shards"] == 2
    assert len(workers) == 2, f"the shards ran on {workers}"
    assert first_difference(comparable(expected), comparable(got)) is None
    assert sorted(r["seed"] for r in got["algorithms"]["coverage"]["per_run"]) == list(range(1, 7))
    # What the shards wrote stays for inspection, one file per shard.
    assert len(list((tmp_path / "study" / "shards").glob("*.json"))) == 2


def test_without_a_client_the_overrides_and_seeds_are_the_cli_ones(tmp_path):
    import diffeomap.bench

    searchsim = tool("searchsim")
    expected = cli_bench(searchsim, 3, "--seed", "5", "--set", "coverage.gain=0.6")
    got = diffeomap.bench.run(SCENARIO, 3, ALGORITHMS, map=MAP, horizon_s=150, first_seed=5,
                              overrides={"coverage.gain": 0.6}, searchsim=searchsim, shards=3)
    assert first_difference(comparable(expected), comparable(got)) is None
    assert got["overrides"] == ["coverage.gain=0.6"]


def test_a_failing_job_raises_searchsim_s_message(tmp_path):
    import diffeomap.bench

    with pytest.raises(RuntimeError, match="sensor.p0"):
        diffeomap.bench.run(SCENARIO, 2, ALGORITHMS, map=MAP, overrides={"sensor.p0": 2}, searchsim=tool("searchsim"))


def test_the_docs_example_runs_as_written_from_the_build_tree(tmp_path):
    # docs/cluster.md's Dask example, from the source tree with the build tree's package and no
    # searchsim named anywhere: the one built beside the package runs (issue 32, item 4).
    pytest.importorskip("distributed")
    import os
    import re
    text = (SOURCE / "docs" / "cluster.md").read_text()
    example = re.search(r"```python\n(.*?)```", text[text.index("## 3. Dask"):], re.S).group(1)
    (tmp_path / "bench_dask.py").write_text(example)
    env = {k: v for k, v in os.environ.items() if k != "DIFFEOMAP_SEARCHSIM"}
    env["PATH"] = "/usr/bin:/bin"
    done = subprocess.run([sys.executable, str(tmp_path / "bench_dask.py")], cwd=SOURCE, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert 0.0 <= float(done.stdout.split()[0]) <= 1.0  # coverage's success rate, then its interval
