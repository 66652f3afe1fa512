"""diffeomap.compiler: a separate extension (the GPL compiler is never loaded by `import
diffeomap`), the same maps and messages as `mapcompiler compile`."""
import subprocess
import sys

import numpy as np
import pytest

import diffeomap
from conftest import SAMPLES, SOURCE, tool

MAPPED = """
import sys
def gpl():
    with open("/proc/self/maps") as f:
        return sorted({l.split()[-1] for l in f if any(k in l for k in ("libgmp", "libmpfr", "CGAL", "_compiler"))})
import diffeomap
m = diffeomap.Map.load(sys.argv[1])
s = diffeomap.Swarm.from_scenario(sys.argv[2], m, seed=1)
for _ in range(20):
    s.step()
m.phi(m.region)
print("after search:", gpl())
import diffeomap.compiler
print("after compiler:", gpl())
"""


def test_import_diffeomap_maps_no_gpl_library(scenario1_dmap):
    out = subprocess.run([sys.executable, "-c", MAPPED, str(scenario1_dmap), str(SAMPLES / "scenario1.json")],
                         capture_output=True, text=True, check=True).stdout.splitlines()
    assert out[0] == "after search: []"
    # the control: the compiler module does map them (else the check above would prove nothing)
    assert "libgmp" in out[1] and "libmpfr" in out[1]


def test_compile_matches_the_cli(tmp_path):
    import diffeomap.compiler
    env = SAMPLES / "scenario1.geojson"
    ours, theirs = tmp_path / "py.dmap", tmp_path / "cli.dmap"
    summary = diffeomap.compiler.compile(env, ours, grid=96)
    assert summary["output"] == str(ours) and summary["bytes"] == ours.stat().st_size
    assert summary["steps"] == summary["point_collapses"] + summary["edge_collapses"] > 0
    subprocess.run([tool("mapcompiler"), "compile", str(env), "-o", str(theirs), "--grid", "96", "-q"],
                   check=True, capture_output=True)
    a, b = diffeomap.Map.load(str(ours)), diffeomap.Map.load(str(theirs))
    pts = np.random.default_rng(3).uniform(a.box[0], a.box[1], size=(500, 2))
    np.testing.assert_array_equal(a.phi(pts), b.phi(pts))
    np.testing.assert_array_equal(a.phi_inv(a.phi(pts)), b.phi_inv(b.phi(pts)))


def test_compile_errors(tmp_path):
    import diffeomap.compiler
    env = SAMPLES / "scenario1.geojson"
    with pytest.raises(ValueError, match=r"^grid: 2 is outside \[3, 8192\]"):
        diffeomap.compiler.compile(env, tmp_path / "x.dmap", grid=2)
    with pytest.raises(ValueError, match="^method: "):
        diffeomap.compiler.compile(env, tmp_path / "x.dmap", method="bogus")
    with pytest.raises(TypeError):
        diffeomap.compiler.compile(env, tmp_path / "x.dmap", grid="fine")
    bad = sorted((SOURCE / "tests" / "data" / "bad" / "env").glob("*.geojson"))[:4] + [tmp_path / "missing.geojson"]
    for path in bad:
        with pytest.raises(diffeomap.Error) as e:
            diffeomap.compiler.compile(path, tmp_path / "x.dmap", grid=32)
        msg = str(e.value)
        assert "\n" not in msg and not msg.startswith("mapcompiler")
        cli = subprocess.run([tool("mapcompiler"), "compile", str(path), "-o", str(tmp_path / "y.dmap"), "--grid", "32"],
                             capture_output=True, text=True)
        if path.exists():
            assert cli.stderr.endswith("mapcompiler: " + msg + "\n")
    assert not (tmp_path / "x.dmap").exists()
