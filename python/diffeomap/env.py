"""diffeomap.env: SearchEnv, a multi-agent environment for learning search policies.

SearchEnv is a PettingZoo ParallelEnv: it subclasses PettingZoo's own ``ParallelEnv`` when
PettingZoo is importable, and otherwise ``ParallelEnvBase`` below, which has the same members
(``possible_agents``, ``agents``, ``num_agents``, ``max_num_agents``, ``observation_spaces``,
``action_spaces``, ``observation_space(agent)``, ``action_space(agent)``, ``metadata``,
``render_mode``, ``unwrapped``, ``state()``, ``reset(seed, options)``, ``step(actions)``,
``render()``, ``close()``). Its spaces are Gymnasium's where Gymnasium is importable, else the
small duck-typed ``Box`` and ``Dict`` below with the same names (``shape``, ``dtype``, ``low``,
``high``, ``sample()``, ``contains()``, ``seed()``). ``search_aec()`` gives the turn-based view through PettingZoo's ``parallel_to_aec``. The world is a scenario run of
``diffeomap.Swarm`` (the true sensor, fusion and declarations of ``searchsim run``), in which the
agents' actions replace the Lloyd control: an action is a desired velocity that the runtime
passes through its speed limit, turn limit and safety step, so no policy can fly a UAV into an
obstacle or out of the region. docs/python.md ("SearchEnv") documents the action, observation,
reward and episode end. Lengths are in the map's unit (km for the samples), times in seconds,
angles in radians, all in the map frame.
"""
import json
import math
import os

import numpy as np

from ._core import Map, Swarm

__all__ = ["Box", "Dict", "ParallelEnvBase", "SearchEnv", "search_aec", "HAVE_PETTINGZOO", "HAVE_GYMNASIUM"]


class Box:
    """A box in R^shape: every element x[i] with low[i] <= x[i] <= high[i] (Gymnasium's Box).

    low, high: scalars or arrays broadcast to `shape`; dtype: a numpy dtype. sample() draws
    uniformly (floats) or uniformly among the integers (integer dtypes) from the space's own
    generator (seed() resets it) or from the numpy Generator passed in.
    """

    def __init__(self, low, high, shape=None, dtype=np.float64, seed=None):
        self.dtype = np.dtype(dtype)
        if shape is None:
            shape = np.broadcast(np.asarray(low), np.asarray(high)).shape
        self.shape = tuple(int(n) for n in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low must not exceed high")
        self.np_random = np.random.default_rng(seed)

    def seed(self, seed=None):
        """Reseeds the space's own generator (for sample() without an rng)."""
        self.np_random = np.random.default_rng(seed)

    def sample(self, rng=None):
        """A uniform element of the box, of `dtype` and `shape`."""
        rng = self.np_random if rng is None else rng
        if self.dtype.kind in "iub":
            return rng.integers(self.low, self.high, endpoint=True, size=self.shape).astype(self.dtype)
        return rng.uniform(self.low, self.high, size=self.shape).astype(self.dtype)

    def contains(self, x):
        """True when x (any array-like) has this shape, a dtype of the same kind, and lies in the box."""
        try:
            a = np.asarray(x)
        except (TypeError, ValueError):
            return False
        if a.shape != self.shape or not np.can_cast(a.dtype, self.dtype, casting="same_kind"):
            return False
        return bool(np.all(a >= self.low) and np.all(a <= self.high))

    __contains__ = contains

    def __repr__(self):
        return f"Box(shape={self.shape}, dtype={self.dtype.name})"


class Dict:
    """A product of named spaces (Gymnasium's Dict): an element is a dict with one value per name."""

    def __init__(self, spaces):
        self.spaces = dict(spaces)

    def __getitem__(self, name):
        return self.spaces[name]

    def keys(self):
        return self.spaces.keys()

    def seed(self, seed=None):
        """Reseeds every member, each from its own stream of `seed`."""
        for k, s in enumerate(self.spaces.values()):
            s.seed(None if seed is None else [seed, k])

    def sample(self, rng=None):
        """An element: {name: space.sample(rng)}."""
        return {k: s.sample(rng) for k, s in self.spaces.items()}

    def contains(self, x):
        """True when x is a mapping with exactly these names, each value in its space."""
        try:
            return set(x.keys()) == set(self.spaces) and all(s.contains(x[k]) for k, s in self.spaces.items())
        except AttributeError:
            return False

    __contains__ = contains

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k}: {s!r}" for k, s in self.spaces.items()) + ")"


class ParallelEnvBase:
    """What PettingZoo's ``ParallelEnv`` gives an environment, for machines without PettingZoo:
    the attributes a parallel environment declares, the default ``observation_space`` /
    ``action_space`` (from the dicts), ``num_agents``, ``max_num_agents``, ``unwrapped`` and
    ``str()``. A subclass overrides ``reset``, ``step``, ``render``, ``close`` and ``state``."""

    metadata = {}
    render_mode = None
    possible_agents = []
    agents = []
    observation_spaces = {}
    action_spaces = {}

    def reset(self, seed=None, options=None):
        raise NotImplementedError

    def step(self, actions):
        raise NotImplementedError

    def render(self):
        raise NotImplementedError

    def close(self):
        pass

    def state(self):
        """A global view of the environment (centralised training); not every environment has one."""
        raise NotImplementedError(f"state() is not implemented by {self}")

    def observation_space(self, agent):
        return self.observation_spaces[agent]

    def action_space(self, agent):
        return self.action_spaces[agent]

    @property
    def num_agents(self):
        """Agents live now."""
        return len(self.agents)

    @property
    def max_num_agents(self):
        """Agents an episode can have."""
        return len(self.possible_agents)

    @property
    def unwrapped(self):
        """The environment under any wrappers: itself."""
        return self

    def __str__(self):
        return self.metadata.get("name", type(self).__name__)


try:  # the real base class where PettingZoo is installed (it is not a Debian package)
    from pettingzoo import ParallelEnv as _Base
    HAVE_PETTINGZOO = True
except ImportError:
    _Base = ParallelEnvBase
    HAVE_PETTINGZOO = False

try:  # Gymnasium's spaces where it is installed, which PettingZoo's and SuperSuit's wrappers expect
    import gymnasium.spaces as _gym_spaces
    HAVE_GYMNASIUM = True
except ImportError:
    _gym_spaces = None
    HAVE_GYMNASIUM = False


def _box(low, high, shape=None, dtype=np.float64):
    """A Box space: Gymnasium's where it is installed, else the one above (same arguments)."""
    return (_gym_spaces.Box if HAVE_GYMNASIUM else Box)(low, high, shape=shape, dtype=dtype)


def _dict(spaces):
    """A Dict space: Gymnasium's where it is installed, else the one above."""
    return (_gym_spaces.Dict if HAVE_GYMNASIUM else Dict)(spaces)


def _wrap(angle):
    """Angles (radians) wrapped to [-pi, pi)."""
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


class SearchEnv(_Base):
    """A scenario's cooperative search as a PettingZoo parallel environment.

    scenario: a scenario JSON (docs/scenarios.md). map: its compiled diffeomap.Map or a .dmap path.
    patch: side k (odd) of the probability patch, cells. max_neighbours: neighbours observed at
    the most (default: all the others). time_cost: c, subtracted from every agent's reward every
    step. false_penalty: subtracted from the declaring agent per false declaration. max_steps:
    the horizon, steps (default floor(time.horizon_s / dt_s), as searchsim). seed: seeds the
    generator that picks a run's seed when reset() is given none. render_mode: None (the only
    one: plot env.swarm's views instead).
    """

    metadata = {"name": "diffeomap_search_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, scenario, map, *, patch=11, max_neighbours=None, time_cost=0.01, false_penalty=1.0,
                 max_steps=None, seed=None, render_mode=None):
        if render_mode is not None:
            raise ValueError(f"render_mode: SearchEnv has no renderer (render_modes is empty), got {render_mode!r}")
        self.render_mode = None
        self.scenario = os.fspath(scenario)
        self.map = map if isinstance(map, Map) else Map.load(os.fspath(map))
        if int(patch) < 1 or int(patch) % 2 == 0:
            raise ValueError(f"patch: expected an odd number of cells >= 1, got {patch}")
        self.patch = int(patch)
        self.time_cost = float(time_cost)
        self.false_penalty = float(false_penalty)
        self._seeds = np.random.default_rng(seed)
        probe = Swarm.from_scenario(self.scenario, self.map, seed=1)
        n = probe.size
        params = probe.params
        self.dt_s = params["dt_s"]
        self.v_max = params["v_max"]
        self.comm_range = params["comm_range"]
        if max_steps is None:
            with open(self.scenario) as f:
                horizon = json.load(f).get("time", {}).get("horizon_s", 500.0)
            max_steps = int(math.floor(horizon / self.dt_s + 1e-9))
        self.max_steps = int(max_steps)
        self.max_neighbours = n - 1 if max_neighbours is None else int(max_neighbours)
        if self.max_neighbours < 0:
            raise ValueError("max_neighbours: must be >= 0")
        grid = probe.grid
        self._origin = np.array(grid["origin"])
        self._cell = np.array(grid["cell"])
        self._shape = grid["shape"]
        h = self.patch // 2
        # Blocked cells of the grid and everything outside it: -1 in every patch.
        self._void = np.pad(probe.blocked.astype(bool), h, constant_values=True)

        self.possible_agents = [f"uav_{i}" for i in range(n)]
        self.agents = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        (x0, y0), (x1, y1) = self.map.box
        k = self.max_neighbours
        r = self.comm_range
        self._observation_spaces = {
            a: _dict({
                "pose": _box(np.array([x0, y0, -math.pi]), np.array([x1, y1, math.pi]), dtype=np.float64),
                "neighbours": _box(np.tile([-r, -r, -math.pi], (k, 1)), np.tile([r, r, math.pi], (k, 1)),
                                  shape=(k, 3), dtype=np.float64),
                "neighbour_mask": _box(0, 1, shape=(k,), dtype=np.int8),
                "patch": _box(-1.0, 1.0, shape=(self.patch, self.patch), dtype=np.float32),
            })
            for a in self.possible_agents
        }
        self._action_spaces = {
            a: _box(-self.v_max, self.v_max, shape=(2,), dtype=np.float64) for a in self.possible_agents
        }
        self._state_space = _box(-1.0, 1.0, shape=tuple(self._shape), dtype=np.float32)
        self.swarm = None
        self.run_seed = None
        self.incursions = 0
        self.false_declarations = 0
        self._last = None

    # ---- spaces ----

    def observation_space(self, agent):
        """The observation space of `agent` (the same object at every call)."""
        return self._observation_spaces[agent]

    def action_space(self, agent):
        """The action space of `agent`: a desired velocity (vx, vy), map frame, unit/s."""
        return self._action_spaces[agent]

    @property
    def observation_spaces(self):
        """Every agent's observation space (the objects observation_space returns)."""
        return self._observation_spaces

    @property
    def action_spaces(self):
        """Every agent's action space (the objects action_space returns)."""
        return self._action_spaces

    @property
    def state_space(self):
        """The space of state(): the grid's cells, rows first."""
        return self._state_space

    def state(self):
        """The global state for centralised training: the swarm's fused map, the mean of the UAVs'
        probability maps (what their consensus drives each map to), on the grid's cells (rows =
        y, float32), -1 at blocked cells. Needs a run (reset())."""
        if self.swarm is None:
            raise RuntimeError("SearchEnv.state: no run: call reset()")
        fused = np.mean([self.swarm.probability(i) for i in range(len(self.possible_agents))], axis=0)
        out = fused.astype(np.float32)
        h = self.patch // 2
        out[self._void[h:h + self._shape[0], h:h + self._shape[1]]] = -1.0
        return out

    # ---- episode ----

    def reset(self, seed=None, options=None):
        """Starts a run: `searchsim run SCENARIO --seed SEED`'s truth and start poses (a seed drawn
        from the env's generator when None). Returns (observations, infos), one entry per agent."""
        if seed is None:
            seed = int(self._seeds.integers(0, 2**63))
        self.run_seed = int(seed)
        self.swarm = Swarm.from_scenario(self.scenario, self.map, seed=self.run_seed)
        self.agents = list(self.possible_agents)
        self.incursions = 0
        self.false_declarations = 0
        self._last = None
        self._target_cells = np.array(self.swarm.target_cells)
        self._found = np.zeros(len(self._target_cells), dtype=bool)
        obs = self._observe()
        return obs, {a: self._info(a) for a in self.agents}

    def step(self, actions):
        """Flies every live agent's desired velocity for one step (an agent missing from `actions`
        hovers). Returns (observations, rewards, terminations, truncations, infos), per agent."""
        if not self.agents:
            raise RuntimeError("SearchEnv.step: the episode is over (or not started): call reset()")
        desired = np.zeros((len(self.possible_agents), 2))
        for agent, a in actions.items():
            if agent not in self._index or agent not in self.agents:
                raise ValueError(f"SearchEnv.step: {agent!r} is not a live agent")
            v = np.asarray(a, dtype=np.float64)
            if v.shape != (2,) or not np.all(np.isfinite(v)):
                raise ValueError(f"SearchEnv.step: the action of {agent!r} must be 2 finite numbers, got {a!r}")
            desired[self._index[agent]] = v
        self._target_cells = np.array(self.swarm.target_cells)  # where the targets are sensed (they may move)
        report = self.swarm.step(velocities=desired)

        rewards = {a: -self.time_cost for a in self.agents}
        declared = {a: [] for a in self.agents}
        for d in report["declared"]:
            agent = self.possible_agents[d["uav"]]
            hits = (self._target_cells == d["cell"]) & ~self._found
            self._found |= hits
            true = bool(np.any(self._target_cells == d["cell"]))
            if true:
                rewards[agent] += float(np.count_nonzero(hits))
            else:
                rewards[agent] -= self.false_penalty
                self.false_declarations += 1
            declared[agent].append((d["cell"], true))

        # The referee's question, asked of the map's free space: does the segment flown stay in F?
        a, b = report["moves"][:, 0], report["moves"][:, 1]
        incursion = ~(self.map.contains(b) & (self.map.segment_clearance(a, b) > 0.0))
        self.incursions += int(np.count_nonzero(incursion))
        self._last = {"declared": declared, "safety": report["safety"], "incursion": incursion}

        done = bool(np.all(self._found))
        horizon = self.swarm.steps >= self.max_steps
        terminations = {a: done for a in self.agents}
        truncations = {a: horizon for a in self.agents}
        obs = self._observe()
        infos = {a: self._info(a) for a in self.agents}
        if done or horizon:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def render(self):
        """No renderer (render_modes is empty): returns None. Plot env.swarm's views instead."""
        return None

    def close(self):
        """Releases the run."""
        self.swarm = None
        self.agents = []

    # ---- observations ----

    def _observe(self):
        pos = np.array(self.swarm.positions)
        head = _wrap(self.swarm.headings)
        cells = np.floor((pos - self._origin) / self._cell).astype(int)
        cells = np.clip(cells, 0, [self._shape[1] - 1, self._shape[0] - 1])
        d = pos[None, :, :] - pos[:, None, :]          # d[i, j] = p_j - p_i
        d2 = np.einsum("ijk,ijk->ij", d, d)
        k, h = self.max_neighbours, self.patch // 2
        obs = {}
        for agent in self.agents:
            i = self._index[agent]
            near = [j for j in np.argsort(d2[i], kind="stable")
                    if j != i and d2[i, j] <= self.comm_range ** 2][:k]
            nb = np.zeros((k, 3))
            mask = np.zeros(k, dtype=np.int8)
            nb[:len(near), :2] = d[i, near]
            nb[:len(near), 2] = head[near]
            mask[:len(near)] = 1
            obs[agent] = {
                "pose": np.array([pos[i, 0], pos[i, 1], head[i]]),
                "neighbours": nb,
                "neighbour_mask": mask,
                "patch": self._patch(i, cells[i, 0], cells[i, 1], h),
            }
        return obs

    def _patch(self, i, ix, iy, h):
        """UAV i's probability map on the k x k cells centred on (ix, iy); -1 off the grid or blocked."""
        ny, nx = self._shape
        out = np.full((self.patch, self.patch), -1.0, dtype=np.float32)
        y0, x0 = iy - h, ix - h
        cy0, cy1 = max(y0, 0), min(iy + h + 1, ny)
        cx0, cx1 = max(x0, 0), min(ix + h + 1, nx)
        out[cy0 - y0:cy1 - y0, cx0 - x0:cx1 - x0] = self.swarm.probability(i)[cy0:cy1, cx0:cx1]
        out[self._void[iy:iy + self.patch, ix:ix + self.patch]] = -1.0
        return out

    def _info(self, agent):
        i = self._index[agent]
        last = self._last
        return {
            "step": self.swarm.steps,
            "seed": self.run_seed,
            "found": int(np.count_nonzero(self._found)),
            "targets": len(self._target_cells),
            "false_declarations": self.false_declarations,
            "incursions": self.incursions,
            "declared": last["declared"][agent] if last else [],
            "safety": int(last["safety"][i]) if last else 0,
            "incursion": bool(last["incursion"][i]) if last else False,
        }


def search_aec(scenario, map, **kwargs):
    """The turn-based (AEC) view of SearchEnv(scenario, map, **kwargs), through PettingZoo's
    parallel_to_aec. Raises ImportError naming the package when PettingZoo is not installed."""
    try:
        from pettingzoo.utils.conversions import parallel_to_aec
    except ImportError as e:
        raise ImportError("diffeomap.env.search_aec needs PettingZoo (pip install pettingzoo); "
                          "SearchEnv itself does not") from e
    return parallel_to_aec(SearchEnv(scenario, map, **kwargs))
