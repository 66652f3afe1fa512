"""diffeomap.Swarm: from_scenario against `searchsim run`, views, sensor callbacks, checkpoints,
pickling and the error paths."""
import json
import pickle
import shutil
import subprocess

import numpy as np
import pytest

import diffeomap
from conftest import SAMPLES, SOURCE, tool

SCENARIO1 = SAMPLES / "scenario1.json"
SAMPLED = SAMPLES / "searchsim" / "scenarios" / "scenario1_sampled.json"


def searchsim_log(scenario, dmap, seed, out, horizon=None):
    """The per-step log of `searchsim run SCENARIO --seed S --map DMAP --out OUT`."""
    args = [tool("searchsim"), "run", str(scenario), "--seed", str(seed), "--map", str(dmap), "--out", str(out)]
    if horizon is not None:
        args += ["--horizon", str(horizon)]
    subprocess.run(args, check=True, capture_output=True)
    name = json.loads((scenario).read_text())["name"]
    return json.loads((out / f"{name}_coverage_log.json").read_text())


def moving_scenario(tmp_path):
    """scenario1 with walking targets (10 m/s east, D = 100 m²/s), written beside the test's output."""
    j = json.loads(SCENARIO1.read_text())
    j["environment"] = str(SAMPLES / j["environment"])
    j["targets"]["motion"] = {"drift": [0.01, 0.0], "diffusion": 1e-4}
    path = tmp_path / "scenario1_moving.json"
    path.write_text(json.dumps(j))
    return path


@pytest.mark.parametrize("scenario,seed,horizon", [(SCENARIO1, 1, None), (SAMPLED, 2, 60), ("moving", 3, 120)])
def test_from_scenario_reproduces_searchsim_run(scenario1_map, scenario1_dmap, tmp_path, scenario, seed, horizon):
    if scenario == "moving":  # targets that move: the truth, and so every look, must move alike
        scenario = moving_scenario(tmp_path)
    log = searchsim_log(scenario, scenario1_dmap, seed, tmp_path, horizon)
    s = diffeomap.Swarm.from_scenario(scenario, scenario1_map, seed=seed)
    np.testing.assert_array_equal(s.targets, np.array(log["targets"]))
    for k, entry in enumerate(log["steps"]):
        uavs = np.array(entry["uavs"])
        np.testing.assert_array_equal(s.positions, uavs[:, :2], err_msg=f"step {k}")
        np.testing.assert_allclose(np.degrees(s.headings), uavs[:, 2], rtol=0, atol=1e-9)
        s.step()
    assert s.steps == len(log["steps"])
    moved = not np.array_equal(s.targets, np.array(log["targets"]))
    assert moved == ("moving" in str(scenario))  # the moving truth moved (and the others did not)
    before = s.targets
    s.step(lambda uav, cells, p: np.zeros(len(cells), bool))      # a caller's sensor: the truth moves on
    assert np.array_equal(s.targets, before) == ("moving" not in str(scenario))


def test_from_scenario_accepts_a_path_and_checks_files(scenario1_dmap, tmp_path):
    s = diffeomap.Swarm.from_scenario(str(SCENARIO1), str(scenario1_dmap), seed=3)
    assert len(s) == s.size == 5 and s.map.path == str(scenario1_dmap.resolve())
    for bad in sorted((SOURCE / "tests" / "data" / "bad" / "scenario").glob("*.json"))[:6]:
        with pytest.raises(diffeomap.Error) as e:
            diffeomap.Swarm.from_scenario(bad, scenario1_dmap)
        msg = str(e.value)
        assert msg.startswith(bad.name + ": ") and "\n" not in msg
        cli = subprocess.run([tool("searchsim"), "run", str(bad), "--map", str(scenario1_dmap)],
                             capture_output=True, text=True)
        assert cli.stderr == "searchsim: " + msg + "\n"
    with pytest.raises(diffeomap.Error):
        diffeomap.Swarm.from_scenario(tmp_path / "missing.json", scenario1_dmap)
    with pytest.raises(diffeomap.Error):
        diffeomap.Swarm.from_scenario(SCENARIO1, tmp_path / "missing.dmap")
    with pytest.raises(TypeError, match="^map: expected a diffeomap.Map"):
        diffeomap.Swarm.from_scenario(SCENARIO1, 42)


def test_views_are_views(scenario1_map):
    s = diffeomap.Swarm.from_scenario(SCENARIO1, scenario1_map, seed=1)
    pos, head, tp = s.positions, s.headings, s.probability(0)
    before = (pos.copy(), tp.copy())
    assert pos.shape == (5, 2) and head.shape == (5,) and tp.shape == s.grid["shape"]
    assert not pos.flags.writeable and not tp.flags.writeable
    with pytest.raises(ValueError):
        pos[0, 0] = 1.0
    with pytest.raises(ValueError):
        tp[0, 0] = 1.0
    for _ in range(5):
        s.step()
    assert np.shares_memory(pos, s.positions) and np.shares_memory(head, s.headings)
    assert np.shares_memory(tp, s.probability(0))
    assert not np.array_equal(pos, before[0]) and not np.array_equal(tp, before[1])  # they followed
    np.testing.assert_array_equal(s.probability(-1), s.probability(4))
    assert s.density(0).dtype == np.float32 and s.flags(0).dtype == np.uint8 and s.blocked.dtype == np.uint8
    with pytest.raises(IndexError):
        s.probability(5)
    del s  # the views keep the swarm alive
    assert np.isfinite(pos).all() and np.isfinite(tp).all()


def keyword_swarm(m, seed=4):
    return diffeomap.Swarm(m, positions=[[1.0, 5.0], [9.0, 5.0], [5.0, 1.0]], headings=[0.0, np.pi, 1.0],
                           means=[[1.5, 1.5], [8.5, 8.5]], targets=[[1.5, 1.5], [8.5, 8.5]], seed=seed,
                           cell_size=0.1, comm_range=5.0, gain=0.3)


def run_poses(s, steps):
    out = []
    for _ in range(steps):
        s.step()
        out.append(s.positions.copy())
    return np.array(out)


@pytest.mark.parametrize("kind", ["scenario", "keyword"])
def test_checkpoint_and_pickle_round_trip(scenario1_map, kind):
    make = (lambda: diffeomap.Swarm.from_scenario(SCENARIO1, scenario1_map, seed=5)) if kind == "scenario" \
        else (lambda: keyword_swarm(scenario1_map))
    s = make()
    run_poses(s, 20)
    data = s.checkpoint()
    pickled = pickle.dumps(s)
    assert isinstance(data, bytes) and len(pickled) < len(data) + 1000  # no tables inside
    ahead = run_poses(s, 25)
    again = diffeomap.Swarm.restore(scenario1_map, data)
    assert again.steps == 20
    np.testing.assert_array_equal(run_poses(again, 25), ahead)
    np.testing.assert_array_equal(again.probability(1), s.probability(1))
    unpickled = pickle.loads(pickled)
    np.testing.assert_array_equal(run_poses(unpickled, 25), ahead)
    assert unpickled.declarations == s.declarations


def test_damaged_checkpoints_raise(scenario1_map, tmp_path):
    s = keyword_swarm(scenario1_map)
    s.step()
    data = s.checkpoint()
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0x55
    for bad in [b"", b"garbage", data[:10], data[:len(data) // 2], data + b"x", bytes(flipped),
                b"DMPYSW01\x07" + data[9:]]:
        with pytest.raises(diffeomap.Error):
            diffeomap.Swarm.restore(scenario1_map, bad)
    # A map compiled differently has another fingerprint: restoring onto it is refused.
    other = tmp_path / "coarse.dmap"
    subprocess.run([tool("mapcompiler"), "compile", str(SAMPLES / "scenario1.geojson"), "-o", str(other),
                    "--grid", "64", "-q"], check=True, capture_output=True)
    with pytest.raises(diffeomap.Error):
        diffeomap.Swarm.restore(diffeomap.Map.load(str(other)), data)


def test_checkpoint_is_the_runtime_one(scenario1_map):
    # Issue 32, item 6: one versioned, checksummed format; the run's extras are inside it.
    s = keyword_swarm(scenario1_map)
    s.step()
    data = s.checkpoint()
    assert data[:8] == b"DMCKPT01"
    assert int.from_bytes(data[8:12], "little") >= 7  # the version with the run's extras
    again = diffeomap.Swarm.restore(scenario1_map, data)
    np.testing.assert_array_equal(again.targets, s.targets)
    run = diffeomap.Swarm.from_scenario(SCENARIO1, scenario1_map, seed=5)
    run.step()
    assert run.checkpoint()[:8] == b"DMCKPT01"
    np.testing.assert_array_equal(diffeomap.Swarm.restore(scenario1_map, run.checkpoint()).targets, run.targets)


def test_an_old_python_checkpoint_is_refused_with_one_line(scenario1_map):
    old = b"DMPYSW01\x00" + bytes(64)  # the layout of the container before the runtime's
    with pytest.raises(diffeomap.Error) as e:
        diffeomap.Swarm.restore(scenario1_map, old)
    message = str(e.value)
    assert "\n" not in message and "old diffeomap.Swarm checkpoint (DMPYSW01)" in message


def test_unpickling_onto_a_changed_map_raises(scenario1_dmap, tmp_path):
    path = tmp_path / "moving.dmap"
    shutil.copy(scenario1_dmap, path)
    s = keyword_swarm(diffeomap.Map.load(str(path)))
    s.step()
    pickled = pickle.dumps(s)
    subprocess.run([tool("mapcompiler"), "compile", str(SAMPLES / "scenario1.geojson"), "-o", str(path),
                    "--grid", "64", "-q"], check=True, capture_output=True)
    with pytest.raises(diffeomap.Error, match="the map changed since the swarm was pickled"):
        pickle.loads(pickled)
    path.unlink()
    with pytest.raises(diffeomap.Error):
        pickle.loads(pickled)


def test_sensor_callback(scenario1_map):
    s = keyword_swarm(scenario1_map)
    seen = []

    def sensor(uav, cells, p_detect):
        expect = s.view(uav)
        np.testing.assert_array_equal(cells, expect[0])
        np.testing.assert_array_equal(p_detect, expect[1])
        assert cells.dtype == np.int32 and p_detect.dtype == np.float64
        seen.append(uav)
        return np.isin(cells, s.target_cells)  # a perfect detector

    report = s.step(sensor)
    assert seen == [0, 1, 2] and report["step"] == 0 and report["moves"].shape == (3, 2, 2)
    assert report["neighbours"].shape == (3,) and len(report["safety"]) == 3
    steps, pos = s.steps, s.positions.copy()

    def broken(uav, cells, p_detect):
        if uav == 2:
            raise RuntimeError("sensor offline")
        return np.zeros(len(cells), dtype=bool)

    with pytest.raises(RuntimeError, match="sensor offline"):
        s.step(broken)
    assert s.steps == steps and np.array_equal(s.positions, pos)  # untouched
    with pytest.raises(ValueError, match="^sensor: UAV 0 sees"):
        s.step(lambda uav, cells, p: [0, 1, 0][: max(0, len(cells) - 1)])
    with pytest.raises(TypeError, match="^sensor: must return booleans"):
        s.step(lambda uav, cells, p: np.array(["x"] * len(cells)))
    assert s.steps == steps
    s.step(lambda uav, cells, p: [0] * len(cells))
    assert s.steps == steps + 1


def test_keyword_errors(scenario1_map):
    with pytest.raises(TypeError, match="unknown parameter 'speed'"):
        diffeomap.Swarm(scenario1_map, positions=[[1.0, 5.0]], speed=3)
    with pytest.raises(TypeError, match="parameter 'cell_km' was renamed 'cell_size'"):
        diffeomap.Swarm(scenario1_map, positions=[[1.0, 5.0]], cell_km=0.1)
    with pytest.raises(TypeError, match="^gain: expected a number"):
        diffeomap.Swarm(scenario1_map, positions=[[1.0, 5.0]], gain="fast")
    with pytest.raises(diffeomap.Error, match=r"^Swarm: UAV 0 starts at \(-5, 5\), which is not in the free space"):
        diffeomap.Swarm(scenario1_map, positions=[[-5.0, 5.0]])
    with pytest.raises(diffeomap.Error, match="^Swarm: no UAVs"):
        diffeomap.Swarm(scenario1_map, positions=np.zeros((0, 2)))
    with pytest.raises(ValueError, match=r"^positions: expected shape"):
        diffeomap.Swarm(scenario1_map, positions=[[1.0, 5.0, 0.0]])
    with pytest.raises(ValueError, match=r"^headings: expected shape \(1,\)"):
        diffeomap.Swarm(scenario1_map, positions=[[1.0, 5.0]], headings=[0.0, 1.0])
    with pytest.raises(diffeomap.Error, match=r"^Swarm: cell_size = 0\.0001 gives .* cells"):
        diffeomap.Swarm(scenario1_map, positions=[[1.0, 5.0]], cell_size=1e-4)
    with pytest.raises(TypeError, match="^means: expected real numbers"):
        diffeomap.Swarm(scenario1_map, positions=[[1.0, 5.0]], means=[["a", "b"]])


def test_step_with_velocities(scenario1_map):
    """step(velocities=...): the caller flies the UAVs through the runtime's limits and safety step."""
    s = diffeomap.Swarm(scenario1_map, [[1, 5], [9, 5]], headings=[0, 0], targets=[[1.5, 1.5]], seed=2)
    r = s.step(velocities=[[0.05, 0], [1.0, 0]])                            # 1 km/s: saturated to v_max
    np.testing.assert_allclose(r["moves"][:, 1] - r["moves"][:, 0], [[0.05, 0], [0.1, 0]], atol=1e-12)
    r = s.step(velocities=[[0, 0.1], [0, 0]])                               # a right angle: 60 degrees
    np.testing.assert_allclose(s.headings[0], np.pi / 3)
    np.testing.assert_array_equal(r["moves"][1, 0], r["moves"][1, 1])       # zero: hover
    seen = []
    s.step(lambda uav, cells, p: seen.append(uav) or np.zeros(len(cells), bool), velocities=np.zeros((2, 2)))
    assert seen == [0, 1] and s.steps == 3
    for bad, err in [(np.zeros((3, 2)), ValueError), ([[0, np.inf], [0, 0]], diffeomap.Error),
                     ("x", (ValueError, TypeError))]:
        with pytest.raises(err):
            s.step(velocities=bad)
    assert s.steps == 3


@pytest.mark.parametrize("key,value,message", [
    ("cell_size", 0.0, r"cell_size = 0: must be a finite number > 0"),
    ("cell_size", float("nan"), r"cell_size = nan: must be a finite number > 0"),
    ("dt_s", -1.0, r"dt_s = -1: must be a finite number > 0"),
    ("v_max", 0.0, r"v_max = 0: must be a finite number > 0"),
    ("max_turn_deg", -0.5, r"max_turn_rad = -0\.00872665: must be a finite number >= 0"),
    ("clearance", float("inf"), r"clearance = inf: must be a finite number >= 0"),
])
def test_the_runtime_rejects_bad_parameters(scenario1_map, key, value, message):
    # Issue 32: the runtime checks what an embedder gives it; Python only converts and passes it on.
    with pytest.raises(diffeomap.Error, match="^Swarm: " + message + "$"):
        diffeomap.Swarm(scenario1_map, positions=[[1.0, 5.0]], **{key: value})


def test_the_runtime_rejects_a_bad_start(scenario1_map):
    with pytest.raises(diffeomap.Error, match=r"^Swarm: UAV 1 starts at \(4, 4\), which is not in the free space$"):
        diffeomap.Swarm(scenario1_map, positions=[[1.0, 5.0], [4.0, 4.0]])
    with pytest.raises(diffeomap.Error, match=r"^Swarm: UAV 0: heading_rad = nan: must be finite$"):
        diffeomap.Swarm(scenario1_map, positions=[[1.0, 5.0]], headings=[float("nan")])
    assert issubclass(diffeomap.Error, ValueError)  # bad input, as Python's own conversions say it


def test_targets_that_move_move_the_maps(scenario1_map):
    """drift/diffusion keywords: the prior's peak follows the drift where no UAV looks; predict=False keeps it."""
    kw = dict(positions=[[9.0, 1.0]], headings=[0.0], means=[[1.5, 9.0]], cell_size=0.25)  # clear of the U
    moving = diffeomap.Swarm(scenario1_map, drift=(0.02, 0.0), diffusion=1e-4, **kw)
    still = diffeomap.Swarm(scenario1_map, drift=(0.02, 0.0), diffusion=1e-4, predict=False, **kw)
    for _ in range(101):
        moving.step(velocities=[[0.0, 0.0]])
        still.step(velocities=[[0.0, 0.0]])
    def peak(s):  # the centre of the cells within 5 % of the top (the mean sits on a cell corner)
        tp = np.asarray(s.probability(0))
        j, i = np.nonzero(tp >= 0.95 * tp.max())
        return i.mean(), j.mean()
    (i1, j1), (i0, j0) = peak(moving), peak(still)
    assert abs(i1 - i0 - 8) <= 0.5 and abs(j1 - j0) <= 0.5  # 2 units east in 100 s: 8 cells of 0.25
    with pytest.raises(ValueError, match=r"^drift: expected \(vx, vy\)"):
        diffeomap.Swarm(scenario1_map, drift=(1.0,), **kw)
    with pytest.raises(diffeomap.Error, match=r"^Swarm: prediction.every_steps = 0"):
        diffeomap.Swarm(scenario1_map, drift=(0.02, 0.0), predict_every=0, **kw)
