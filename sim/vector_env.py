"""Native vector environments: N robots advanced by one batched numpy step (no sub-env loop)."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from sim.core import SIGNALS
from sim.env import NavEnv, build_core
from sim.reward import GroupedReward, RewardFunction


class NavVectorEnv(VectorEnv):
    """``num_envs`` robots on one map, as :class:`sim.env.NavEnv` describes (same arguments).

    Sub-env i reset with ``seed=s`` is seeded ``s + i`` (as ``SyncVectorEnv`` does) and then
    behaves exactly like a single env reset with that seed. ``reset(seed=[s0, None, ...],
    options={"reset_mask": mask})`` resets only the masked sub-envs, each with its own seed,
    as gymnasium 1.x's ``SyncVectorEnv`` does (see :meth:`reset`). Autoreset: next step (a finished
    sub-env is reset by the following ``step`` call, which ignores its action and returns reward
    0). ``infos`` are dicts of arrays [N] (``pose`` [N, 3], ``signals`` a dict of arrays) with
    the ``_key`` masks ``SyncVectorEnv`` would give. The reward is one kernel call per step.
    Episode length: ``episode_steps``, else ``max_episode_steps`` (which ``make_vec`` fills from
    the registration, 1000). ``rulebooks=[r0, r1, ...]`` splits the robots into equal consecutive
    groups, group g rewarded by rulebook g (a population of agents, one rulebook each).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}
    task = "avoid"

    def __init__(
        self,
        num_envs: int = 1,
        map="simple",
        rulebook=None,
        reward_output=None,
        rulebooks=None,
        lidar_beams=7,
        lidar_fov=3 * np.pi / 4,
        lidar_range=12.0,
        lidar_noise=0.1,
        lidar_scaling="linear",
        body_radius=0.0,
        goal_tolerance=0.5,
        episode_steps=None,
        max_episode_steps=1000,
        render_mode=None,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.core = build_core(
            self.num_envs,
            self.task,
            map,
            lidar_beams,
            lidar_fov,
            lidar_range,
            lidar_noise,
            lidar_scaling,
            body_radius,
            episode_steps or max_episode_steps,
            goal_tolerance,
        )
        if rulebooks is not None:  # a population: robots in equal groups, group g rewarded by rulebooks[g]
            if rulebook is not None:
                raise ValueError("pass either rulebook= or rulebooks=, not both")
            self.reward_function = GroupedReward(rulebooks, self.num_envs, tuple(SIGNALS), reward_output)
        else:
            self.reward_function = RewardFunction(rulebook, tuple(SIGNALS), reward_output)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.single_observation_space = spaces.Box(-1.0, 1.0, (self.core.observation_size,), np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._all = np.arange(self.num_envs)
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        self._mask = np.ones(self.num_envs, dtype=bool)
        self._mask.setflags(write=False)
        self._renderer = None

    def reset(self, *, seed=None, options=None):
        """Reset every sub-env, or with ``options={"reset_mask": mask}`` (a bool array [N]) only
        the masked ones, as gymnasium 1.x's ``SyncVectorEnv`` does: ``seed`` is None, an int
        (sub-env i gets ``seed + i``) or a list of N seeds (None: keep that sub-env's generator);
        seeds of unmasked sub-envs are ignored. The observation is that of every sub-env (the
        unmasked ones' unchanged, a finished one still autoresets on the next step); the infos
        are those of the masked sub-envs, with ``_key`` masks False (and values 0) elsewhere."""
        super().reset(seed=seed if seed is None or isinstance(seed, int) else None)
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"got {len(seeds)} seeds for {self.num_envs} envs")
        mask = None if options is None else options.get("reset_mask")
        if mask is None:
            ids = self._all
        else:
            _check_reset_mask(mask, self.num_envs)
            ids = np.flatnonzero(mask)
        # A seed makes a new generator; None keeps the sub-env's own (as a single env's reset does).
        rngs = [
            seeding.np_random(seeds[i])[0] if seeds[i] is not None or self.core.rngs[i] is None else self.core.rngs[i]
            for i in ids
        ]
        self.core.reset(ids, rngs)
        self._needs_reset[ids] = False
        if mask is None:
            return self.core.observation(), self._infos()
        return self.core.observation(), self._infos(np.array(mask, dtype=bool))

    def step(self, actions):
        core = self.core
        actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 2)
        restart = np.flatnonzero(self._needs_reset)
        if restart.size:
            core.reset(restart)
            going = np.flatnonzero(~self._needs_reset)
            if going.size:
                core.step(actions[going], going)
        elif self.num_envs == 1:  # one robot: the float path (the same arithmetic, bit for bit)
            core.step_one(*actions[0].tolist())
        else:
            core.step(actions, self._all)
        reward = self.reward_function(core.signals)
        terminated, truncated = core.terminated(), core.truncated()
        if restart.size:
            reward[restart] = 0.0
            terminated[restart] = truncated[restart] = False
        self._needs_reset = terminated | truncated
        return core.observation(), reward, terminated, truncated, self._infos()

    def _infos(self, mask=None):
        """Infos of every sub-env, or (``mask``) of the masked ones: zeros and False elsewhere."""
        core = self.core
        values = {
            "pose": core.pose.copy(),
            "path_length": core.path_length.copy(),
            "elapsed_time": core.steps * core.robot.dt,
            "collision": core.collision.copy(),
            "success": core.success.copy(),
        }
        signals = {name: v.copy() for name, v in core.signals.items()}
        if mask is None:
            m = self._mask
        else:
            m = mask
            m.setflags(write=False)
            for v in (*values.values(), *signals.values()):
                v[~m] = 0
        info = {}
        for key, v in values.items():
            info[key], info["_" + key] = v, m
        info["signals"] = {}
        for name, v in signals.items():
            info["signals"][name], info["signals"]["_" + name] = v, m
        info["_signals"] = m
        return info

    # the robots' state, for a checkpoint taken mid-episode (a population's: its agents' episodes
    # never all end at once)
    _STATE_ARRAYS = ("pose", "goal", "readings", "path_length", "steps", "collision", "success", "_noise", "_cursor")

    def state_dict(self) -> dict:
        """Everything a later step depends on: robot arrays, signals, each robot's generator state.
        Plain containers and arrays only (a checkpoint loads with weights_only=True)."""
        core = self.core
        return {
            "num_envs": self.num_envs,
            "arrays": {name: getattr(core, name).copy() for name in self._STATE_ARRAYS},
            "signals": {name: v.copy() for name, v in core.signals.items()},
            "rngs": [None if rng is None else rng.bit_generator.state for rng in core.rngs],
            "needs_reset": self._needs_reset.copy(),
        }

    def load_state_dict(self, state: dict) -> None:
        """Put the robots back where :meth:`state_dict` found them."""
        if int(state["num_envs"]) != self.num_envs:
            raise ValueError(f"env state of {state['num_envs']} robots, this env has {self.num_envs}")
        core = self.core
        for name in self._STATE_ARRAYS:
            target = getattr(core, name)
            target[...] = np.asarray(state["arrays"][name], dtype=target.dtype)
        for name, v in state["signals"].items():
            core.signals[name][...] = np.asarray(v, dtype=np.float64)
        for i, rng_state in enumerate(state["rngs"]):
            if rng_state is None:
                core.rngs[i] = None
            else:
                bit_generator = getattr(np.random, rng_state["bit_generator"])()
                bit_generator.state = rng_state
                core.rngs[i] = np.random.Generator(bit_generator)
        self._needs_reset = np.asarray(state["needs_reset"], dtype=bool).copy()

    @property
    def occupancy(self) -> np.ndarray:
        """The map: bool [rows, cols], True where blocked, row 0 at the top (as ROS images)."""
        return self.core.grid.occupied

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the map in metres, in the frame of ``info["pose"]``:
        ``imshow(occupancy, extent=extent, origin="upper")`` draws it under the poses."""
        return self.core.grid.bounds

    def render(self):
        """All robots on one picture, with their beams (no trails)."""
        if self.render_mode != "rgb_array":
            return None
        from sim.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.core.grid)
        core = self.core
        return self._renderer.draw(
            core.pose, core.readings, core.lidar.angles, (), core.goal if core.task == "goal" else None
        )


def _check_reset_mask(mask, n: int) -> None:
    """The checks (and errors) of gymnasium's SyncVectorEnv on ``options["reset_mask"]``."""
    if not isinstance(mask, np.ndarray):
        raise TypeError(f"`options['reset_mask']` must be a numpy array, got {type(mask)}")
    if mask.shape != (n,):
        raise ValueError(f"`options['reset_mask']` must have shape `({n},)`, got {mask.shape}")
    if mask.dtype != np.bool_:
        raise TypeError(f"`options['reset_mask']` must have `dtype=np.bool_`, got {mask.dtype}")
    if not mask.any():
        raise ValueError(
            f"`options['reset_mask']` must contain a boolean array with at least one True value, got reset_mask={mask}"
        )


class AvoidVectorEnv(NavVectorEnv):
    task = "avoid"


class GoalVectorEnv(NavVectorEnv):
    task = "goal"


NavVectorEnv.__doc__ += "\n" + (NavEnv.__doc__ or "")
