"""diffeomap.env.SearchEnv: the duck-typed spaces, the ParallelEnv API shape, reset determinism,
the reward accounting, and safety: random actions on scenario1 for 10^4 environment steps (5 UAVs,
5 * 10^4 UAV-steps) and a policy that rams the obstacle give 0 incursions, judged by an independent
polygon check as searchsim's referee judges them."""
import json
import math

import numpy as np
import pytest

from diffeomap.env import Box, Dict, SearchEnv
from conftest import SAMPLES

SCENARIO1 = SAMPLES / "scenario1.json"


@pytest.fixture()
def env(scenario1_map):
    return SearchEnv(SCENARIO1, scenario1_map, seed=0)


# ---- an independent referee: segments against the region and obstacle polygons ----

def _inside(p, ring):
    """Even-odd point-in-polygon for points p (M, 2) against an open ring (V, 2)."""
    a, b = ring, np.roll(ring, -1, axis=0)
    x, y = p[:, None, 0], p[:, None, 1]
    crosses = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xs = a[None, :, 0] + (y - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
    return np.count_nonzero(crosses & (x < xs), axis=1) % 2 == 1


def _meets(s0, s1, ring):
    """True where segment s0[k] -> s1[k] meets (crosses or touches) an edge of the ring."""
    a, b = ring[None, :, :], np.roll(ring, -1, axis=0)[None, :, :]
    p, q = s0[:, None, :], s1[:, None, :]

    def orient(u, v, w):
        return np.sign((v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0]))

    return np.any((orient(p, q, a) * orient(p, q, b) <= 0) & (orient(a, b, p) * orient(a, b, q) <= 0), axis=1)


def incursions(m, s0, s1):
    """Segments that leave F: an end outside Q or inside an obstacle, or a boundary met."""
    bad = ~_inside(s0, m.region) | ~_inside(s1, m.region) | _meets(s0, s1, m.region)
    for o in m.obstacles:
        bad |= _inside(s0, o) | _inside(s1, o) | _meets(s0, s1, o)
    return int(np.count_nonzero(bad))


def uniform_action(env, agent, rng):
    """A uniform action from the numpy Generator `rng` (Gymnasium's Box.sample takes no generator)."""
    space = env.action_space(agent)
    return rng.uniform(space.low, space.high)


def fly(env, policy, steps):
    """Runs `steps` environment steps (resetting when an episode ends); returns the segments flown,
    the heading changes and the number of safety-step interventions."""
    s0, s1, turns, safety = [], [], [], 0
    env.reset(seed=1)
    for _ in range(steps):
        if not env.agents:
            env.reset()
        before, head = env.swarm.positions.copy(), env.swarm.headings.copy()
        _, _, _, _, infos = env.step(policy(env))
        s0.append(before), s1.append(env.swarm.positions.copy())
        turns.append(np.abs((env.swarm.headings - head + math.pi) % (2 * math.pi) - math.pi))
        safety += sum(i["safety"] != 0 for i in infos.values())
    return np.concatenate(s0), np.concatenate(s1), np.concatenate(turns), safety


# ---- spaces ----

def test_box_contains_and_sample():
    b = Box(-1.0, 2.0, shape=(3,), seed=4)
    assert b.shape == (3,) and b.dtype == np.float64
    np.testing.assert_array_equal(b.low, [-1, -1, -1])
    x = b.sample()
    assert x.shape == (3,) and x.dtype == np.float64 and b.contains(x)
    assert b.contains([0, 1, 2]) and [0.0, 0.0, 0.0] in b
    assert not b.contains([0, 3, 0]) and not b.contains([0, 0]) and not b.contains("abc")
    assert not b.contains(np.array([1 + 0j, 0, 0]))
    b.seed(4)
    np.testing.assert_array_equal(b.sample(), x)                           # seed() replays
    np.testing.assert_array_equal(b.sample(np.random.default_rng(9)), b.sample(np.random.default_rng(9)))
    i = Box(0, 1, shape=(200,), dtype=np.int8)
    s = i.sample(np.random.default_rng(0))
    assert s.dtype == np.int8 and set(np.unique(s)) == {0, 1} and i.contains(s)
    assert not i.contains(np.full(200, 0.5))                                # float in an int box
    with pytest.raises(ValueError):
        Box(1, 0, shape=(2,))


def test_dict_space_and_env_spaces(env):
    d = Dict({"a": Box(0, 1, shape=(2,)), "b": Box(-1, 1, shape=(1, 1), dtype=np.float32)})
    x = d.sample(np.random.default_rng(1))
    assert d.contains(x) and set(x) == {"a", "b"}
    assert not d.contains({"a": x["a"]}) and not d.contains([1, 2])
    a0 = env.possible_agents[0]
    assert env.possible_agents == [f"uav_{i}" for i in range(5)] and env.agents == []
    assert env.observation_space(a0) is env.observation_space(a0)
    space = env.observation_space(a0)
    assert set(space.keys()) == {"pose", "neighbours", "neighbour_mask", "patch"}
    assert space["neighbours"].shape == (4, 3) and space["patch"].shape == (11, 11)
    act = env.action_space(a0)
    assert act.shape == (2,) and np.all(act.high == 0.1) and np.all(act.low == -0.1)
    assert space.contains(space.sample())


# ---- the API ----

def test_reset_and_step_shapes(env):
    obs, infos = env.reset(seed=2)
    assert env.agents == env.possible_agents and set(obs) == set(infos) == set(env.agents)
    for a, o in obs.items():
        assert env.observation_space(a).contains(o), a
        np.testing.assert_array_equal(o["pose"][:2], env.swarm.positions[env.possible_agents.index(a)])
    # Neighbours: every other UAV within comm range, nearest first, mask 1; padding 0.
    pos = env.swarm.positions
    o = obs["uav_0"]
    d = np.linalg.norm(pos - pos[0], axis=1)
    near = [j for j in np.argsort(d, kind="stable") if j != 0 and d[j] <= env.comm_range]
    assert o["neighbour_mask"].tolist() == [1] * len(near) + [0] * (4 - len(near))
    np.testing.assert_allclose(o["neighbours"][:len(near), :2], pos[near] - pos[0])
    assert np.all(o["neighbours"][len(near):] == 0)
    # The patch: UAV 0's probability map around its cell.
    g = env.swarm.grid
    ix, iy = ((pos[0] - g["origin"]) // g["cell"]).astype(int)
    tp = env.swarm.probability(0)
    assert o["patch"][5, 5] == np.float32(tp[iy, ix])
    assert o["patch"][5, 6] in (np.float32(tp[iy, ix + 1]), -1.0)
    # One step: five dicts over the live agents; a missing agent hovers.
    before = env.swarm.positions.copy()
    out = env.step({"uav_1": [0.05, 0.0]})
    assert len(out) == 5 and all(set(d) == set(env.possible_agents) for d in out)
    np.testing.assert_array_equal(env.swarm.positions[0], before[0])
    assert not any(out[2].values()) and not any(out[3].values())
    with pytest.raises(ValueError):
        env.step({"uav_9": [0, 0]})
    with pytest.raises(ValueError):
        env.step({"uav_0": [0, np.nan]})
    with pytest.raises(ValueError):
        env.step({"uav_0": [0, 0, 0]})
    assert env.swarm.steps == 1                                             # refused steps change nothing
    assert env.render() is None


def test_horizon_truncates(scenario1_map):
    env = SearchEnv(SCENARIO1, scenario1_map, max_steps=3)
    env.reset(seed=1)
    for k in range(3):
        _, _, term, trunc, _ = env.step({})
        assert all(v == (k == 2) for v in trunc.values()) and not any(term.values())
    assert env.agents == []
    with pytest.raises(RuntimeError):
        env.step({})
    assert SearchEnv(SCENARIO1, scenario1_map).max_steps == 500             # time.horizon_s / dt_s
    env.close()


def test_reset_is_deterministic(scenario1_map):
    def run(env, seed):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(3)
        trace = [obs]
        for _ in range(40):
            obs, rew, *_ = env.step({a: uniform_action(env, a, rng) for a in env.agents})
            trace += [obs, rew]
        return trace

    def same(x, y):
        if isinstance(x, list):
            return len(x) == len(y) and all(map(same, x, y))
        if isinstance(x, dict):
            return x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
        return np.array_equal(x, y)

    e1, e2 = SearchEnv(SCENARIO1, scenario1_map), SearchEnv(SCENARIO1, scenario1_map)
    t = run(e1, 5)
    assert same(t, run(e2, 5)) and same(t, run(e1, 5))
    assert not same(t[0], run(e2, 6)[0])                                    # another seed, other starts
    # reset() without a seed draws the run's seed from the env's generator (seed=...).
    a, b = SearchEnv(SCENARIO1, scenario1_map, seed=8), SearchEnv(SCENARIO1, scenario1_map, seed=8)
    assert same(a.reset()[0], b.reset()[0]) and a.run_seed == b.run_seed


# ---- rewards ----

def test_reward_accounting(scenario1_map, tmp_path):
    # Many false alarms (p_a = 0.35) and the paper's declaration rule at P_max = 0.75 (no
    # confirmation looks), so that false declarations happen too. UAV i starts 0.8 km west of
    # target i and sweeps back and forth through it at full speed (its sensor looks ahead).
    s = json.loads(SCENARIO1.read_text())
    s["environment"] = str(SAMPLES / s["environment"])
    s["sensor"].update(false_alarm=0.35, p_max=0.75)
    s["coverage"] = {"confirm_looks": 0}
    means = np.array(s["targets"]["means"][:5], dtype=float)
    s["uavs"]["initial"] = [[x - 0.8, y, 0.0] for x, y in means]
    path = tmp_path / "noisy.json"
    path.write_text(json.dumps(s))
    c = 0.25
    env = SearchEnv(path, scenario1_map, time_cost=c, max_steps=300)
    env.reset(seed=4)
    targets = env.swarm.targets
    sign = np.ones(5)

    def sweep(env):
        pos, acts = env.swarm.positions, {}
        for a in env.agents:
            i = env.possible_agents.index(a)
            if np.linalg.norm(means[i] + [0.6 * sign[i], 0] - pos[i]) < 0.15:
                sign[i] = -sign[i]
            r = means[i] + [0.6 * sign[i], 0] - pos[i]
            acts[a] = 0.1 * r / np.linalg.norm(r)
        return acts

    total = {a: 0.0 for a in env.possible_agents}
    steps = 0
    while env.agents:
        _, rew, term, _, infos = env.step(sweep(env))
        steps += 1
        for a, r in rew.items():
            total[a] += r
    # Independently: +1 per target in each declared cell, -1 per declared cell without one.
    cells = np.array(env.swarm.target_cells)
    expect = {a: -c * steps for a in env.possible_agents}
    true = false = 0
    for _, uav, cell, _, _ in env.swarm.declarations:
        hits = int(np.count_nonzero(cells == cell))
        expect[env.possible_agents[uav]] += hits if hits else -1.0
        true += hits
        false += hits == 0
    assert true > 0 and false > 0, (true, false)                            # both branches exercised
    for a in env.possible_agents:
        assert total[a] == pytest.approx(expect[a])
    info = infos["uav_0"]
    assert info["found"] == true and info["false_declarations"] == false and info["targets"] == len(targets)
    assert any(term.values()) == (true == len(targets))


# ---- safety ----

def test_random_actions_never_enter_an_obstacle(env, scenario1_map):
    rng = np.random.default_rng(11)
    s0, s1, turns, safety = fly(env, lambda e: {a: uniform_action(e, a, rng) for a in e.agents}, 10_000)
    assert len(s0) == 50_000
    assert env.incursions == 0                                               # the env's own count
    assert incursions(scenario1_map, s0, s1) == 0                            # the independent referee
    v, theta = env.v_max * env.dt_s, math.radians(60.0)
    assert np.all(np.linalg.norm(s1 - s0, axis=1) <= v * (1 + 1e-6) + 1e-12)
    assert np.all(turns <= theta + 1e-6)
    assert safety > 0                                                        # walls were met


def test_ramming_the_obstacle_is_stopped(env, scenario1_map):
    centre = scenario1_map.obstacles[0].mean(axis=0)
    ram = lambda e: {a: 5.0 * (centre - e.swarm.positions[e.possible_agents.index(a)]) for a in e.agents}
    # The referee sees a segment through the U's west wall, and one ending inside the U.
    assert incursions(scenario1_map, np.array([[2.5, 5.0], [2.5, 5.0]]), np.array([[3.5, 5.0], [3.2, 5.0]])) == 2
    s0, s1, _, safety = fly(env, ram, 1000)
    assert env.incursions == 0 and incursions(scenario1_map, s0, s1) == 0
    assert safety > 100


def test_moving_targets_are_searched_on_the_predicted_maps(scenario1_map, tmp_path):
    """targets.motion: the env's truth moves, and its observations are the predicted maps."""
    j = json.loads(SCENARIO1.read_text())
    j["environment"] = str(SAMPLES / j["environment"])
    j["targets"]["motion"] = {"drift": [0.01, 0.0], "diffusion": 1e-4}   # 10 m/s east
    moving_path = tmp_path / "scenario1_moving.json"
    moving_path.write_text(json.dumps(j))
    j["coverage"] = {"predict": False}
    unpredicted_path = tmp_path / "scenario1_unpredicted.json"
    unpredicted_path.write_text(json.dumps(j))
    moving, unpredicted = SearchEnv(moving_path, scenario1_map), SearchEnv(unpredicted_path, scenario1_map)
    moving.reset(seed=4)
    unpredicted.reset(seed=4)
    start = np.array(moving.swarm.targets)
    for _ in range(120):
        om, *_ = moving.step({})
        ou, *_ = unpredicted.step({})
    # Both moved the truth alike (same streams); only the predicted maps moved with it.
    np.testing.assert_array_equal(moving.swarm.targets, unpredicted.swarm.targets)
    assert np.abs(np.array(moving.swarm.targets) - start).max() > 0.5            # over a kilometre in 120 s
    assert any(not np.array_equal(om[a]["patch"], ou[a]["patch"]) for a in om)
