"""Native vector environments: N robots advanced by one batched numpy step (no sub-env loop)."""
from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from sim.core import SIGNALS
from sim.env import NavEnv, build_core
from sim.reward import RewardFunction


class NavVectorEnv(VectorEnv):
    """``num_envs`` robots on one map, as :class:`sim.env.NavEnv` describes (same arguments).

    Sub-env i reset with ``seed=s`` is seeded ``s + i`` (as ``SyncVectorEnv`` does) and then
    behaves exactly like a single env reset with that seed. Autoreset: next step (a finished
    sub-env is reset by the following ``step`` call, which ignores its action and returns reward
    0). ``infos`` are dicts of arrays [N] (``pose`` [N, 3], ``signals`` a dict of arrays) with
    the ``_key`` masks ``SyncVectorEnv`` would give. The reward is one kernel call per step.
    Episode length: ``episode_steps``, else ``max_episode_steps`` (which ``make_vec`` fills from
    the registration, 1000).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}
    task = "avoid"

    def __init__(self, num_envs: int = 1, map="simple", rulebook=None, reward_output=None, lidar_beams=7,
                 lidar_fov=3 * np.pi / 4, lidar_range=12.0, lidar_noise=0.1, body_radius=0.0,
                 goal_tolerance=0.5, episode_steps=None, max_episode_steps=1000, render_mode=None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.core = build_core(self.num_envs, self.task, map, lidar_beams, lidar_fov, lidar_range, lidar_noise,
                               body_radius, episode_steps or max_episode_steps, goal_tolerance)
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
        super().reset(seed=seed if seed is None or isinstance(seed, int) else None)
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"got {len(seeds)} seeds for {self.num_envs} envs")
        self.core.reset(self._all, [seeding.np_random(s)[0] for s in seeds])
        self._needs_reset[:] = False
        return self.core.observation(), self._infos()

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

    def _infos(self):
        core, m = self.core, self._mask
        signals = {}
        for name, v in core.signals.items():
            signals[name] = v.copy()
            signals["_" + name] = m
        return {
            "pose": core.pose.copy(), "_pose": m,
            "path_length": core.path_length.copy(), "_path_length": m,
            "elapsed_time": core.steps * core.robot.dt, "_elapsed_time": m,
            "collision": core.collision.copy(), "_collision": m,
            "success": core.success.copy(), "_success": m,
            "signals": signals, "_signals": m,
        }

    def render(self):
        """All robots on one picture, with their beams (no trails)."""
        if self.render_mode != "rgb_array":
            return None
        from sim.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.core.grid)
        core = self.core
        return self._renderer.draw(core.pose, core.readings, core.lidar.angles, (), core.goal if core.task == "goal" else None)


class AvoidVectorEnv(NavVectorEnv):
    task = "avoid"


class GoalVectorEnv(NavVectorEnv):
    task = "goal"


NavVectorEnv.__doc__ += "\n" + (NavEnv.__doc__ or "")
