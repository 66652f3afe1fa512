"""SearchEnv against PettingZoo's ParallelEnv contract.

Where PettingZoo (and Gymnasium) are importable, its own parallel_api_test and
parallel_seed_test run on SearchEnv. They are not Debian packages, so each of their checks is
also mirrored below by a test named after it, which runs everywhere.
"""
import numpy as np
import pytest

from diffeomap.env import HAVE_PETTINGZOO, ParallelEnvBase, SearchEnv, search_aec
from conftest import SAMPLES

SCENARIO1 = SAMPLES / "scenario1.json"
CYCLES = 50


@pytest.fixture()
def make_env(scenario1_map):
    return lambda **kw: SearchEnv(SCENARIO1, scenario1_map, **kw)


def same(a, b):
    """Gymnasium's data_equivalence, for the types SearchEnv returns: dicts, sequences, arrays."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    return a == b


# ---- PettingZoo's own tests, where it is installed ----

@pytest.mark.skipif(not HAVE_PETTINGZOO, reason="PettingZoo is not installed (not a Debian package): "
                                                "the mirrored checks below cover its parallel tests")
def test_pettingzoo_parallel_api_test(make_env):
    from pettingzoo.test import parallel_api_test
    parallel_api_test(make_env(), num_cycles=CYCLES)


@pytest.mark.skipif(not HAVE_PETTINGZOO, reason="PettingZoo is not installed (not a Debian package)")
def test_pettingzoo_parallel_seed_test(make_env):
    from pettingzoo.test import parallel_seed_test
    parallel_seed_test(make_env, num_cycles=CYCLES)


# ---- the members PettingZoo's ParallelEnv gives ----

def test_parallel_env_members(make_env):
    env = make_env()
    assert isinstance(env, ParallelEnvBase) or HAVE_PETTINGZOO
    assert env.unwrapped is env
    assert env.metadata["name"] == "diffeomap_search_v0" and str(env) == "diffeomap_search_v0"
    assert env.metadata["render_modes"] == [] and env.metadata["is_parallelizable"] is True
    assert env.render_mode is None
    with pytest.raises(ValueError, match="render_mode"):
        make_env(render_mode="human")
    assert env.max_num_agents == len(env.possible_agents) == 5 and env.num_agents == 0
    env.reset(seed=3)
    assert env.num_agents == 5
    for a in env.possible_agents:
        assert env.observation_spaces[a] is env.observation_space(a)
        assert env.action_spaces[a] is env.action_space(a)


def test_state_is_the_fused_map(make_env):
    env = make_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.state()
    env.reset(seed=4)
    for _ in range(5):
        env.step({a: env.action_space(a).sample() for a in env.agents})
    s = env.state()
    assert s.shape == env.state_space.shape and s.dtype == np.float32
    assert env.state_space.contains(s)
    probs = np.mean([env.swarm.probability(i) for i in range(5)], axis=0)
    free = s >= 0
    np.testing.assert_allclose(s[free], probs[free].astype(np.float32))
    assert np.all(s[~free] == -1.0) and np.count_nonzero(free) > 0


def test_search_aec_names_what_it_needs(scenario1_map):
    if HAVE_PETTINGZOO:
        aec = search_aec(SCENARIO1, scenario1_map)
        aec.reset(seed=0)
        assert aec.agents == aec.possible_agents
    else:
        with pytest.raises(ImportError, match="PettingZoo"):
            search_aec(SCENARIO1, scenario1_map)


# ---- parallel_api_test's checks, mirrored ----

def sample_actions(env):
    return {a: env.action_space(a).sample() for a in env.agents}


def test_api_unwrapped_is_no_wrapper(make_env):
    # parallel_api_test: `par_env.unwrapped` is none of PettingZoo's wrappers
    env = make_env()
    assert type(env.unwrapped) is SearchEnv


def test_api_reset_takes_seed_and_options(make_env):
    # parallel_api_test: reset(seed=0, options={...}); every observation in its space
    env = make_env()
    obs, infos = env.reset(seed=0, options={"options": 1})
    assert isinstance(obs, dict) and isinstance(infos, dict)
    for a in env.agents:
        assert env.observation_space(a).contains(obs[a]), a


def test_api_cycles_keep_the_contract(make_env):
    # parallel_api_test's loop: 2 resets x CYCLES steps of sampled actions; the five dicts name the
    # live agents; observations in their spaces; the spaces the same objects; no agent revives;
    # agents a subset of possible_agents; an empty agent list only when every agent ended.
    env = make_env(max_steps=CYCLES // 2)
    for _ in range(2):
        obs, infos = env.reset()
        assert set(env.agents) <= set(obs) and set(env.agents) <= set(infos)
        live, finished = set(env.agents), set()
        for _ in range(CYCLES):
            obs, rew, term, trunc, info = env.step(sample_actions(env))
            for d in (obs, rew, term, trunc, info):
                assert isinstance(d, dict) and set(d) == live
            assert not (set(env.agents) & finished), "agent cannot be revived once dead"
            assert set(env.agents) <= set(env.possible_agents)
            finished |= {a for a in live if term[a] or trunc[a]}
            if not env.agents:
                assert finished == set(env.possible_agents)
            for a in env.agents:
                assert env.observation_space(a).contains(obs[a]), a
                assert env.observation_space(a) is env.observation_space(a)
                assert env.action_space(a) is env.action_space(a)
            live -= {a for a in live if term[a] or trunc[a]}
            assert set(env.agents) == live
            if not live:
                break
        assert not live, "the horizon ends the episode"


# ---- parallel_seed_test's check, mirrored ----

def test_seed_two_environments_run_alike(make_env):
    # check_environment_deterministic_parallel: two envs reset with seed 42 and action spaces
    # seeded 42 + i sample the same actions and return the same five dicts at every step
    env1, env2 = make_env(), make_env()
    for env in (env1, env2):
        env.reset(seed=42)
        for i, a in enumerate(env.agents):
            env.action_space(a).seed(42 + i)
            env.observation_space(a).seed(42 + i)
    steps = 0
    while env1.agents and steps < CYCLES:
        a1, a2 = sample_actions(env1), sample_actions(env2)
        assert same(a1, a2), "Incorrect action seeding"
        out1, out2 = env1.step(a1), env2.step(a2)
        for name, x, y in zip(("observations", "rewards", "terminations", "truncations", "infos"), out1, out2):
            assert same(x, y), f"Incorrect {name}"
        steps += 1
    assert steps == CYCLES
    env1.close()
    env2.close()
