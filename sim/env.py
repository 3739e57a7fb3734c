"""Single-robot gymnasium environments ``fuzzynav/Avoid-v0`` and ``fuzzynav/Goal-v0``.

A thin wrapper over :class:`sim.core.NavCore` with one robot; the vector env wraps the same core.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sim.core import SIGNALS, NavCore
from sim.lidar import LidarConfig
from sim.maps import load_map
from sim.reward import RewardFunction
from sim.robot import RobotConfig


def build_core(
    num_robots,
    task,
    map,
    lidar_beams,
    lidar_fov,
    lidar_range,
    lidar_noise,
    lidar_scaling,
    body_radius,
    max_episode_steps,
    goal_tolerance,
) -> NavCore:
    """The core both env classes construct from their keyword arguments."""
    lidar = LidarConfig(
        beams=int(lidar_beams),
        fov=float(lidar_fov),
        max_range=float(lidar_range),
        noise_sigma=float(lidar_noise),
        scaling=lidar_scaling,
    )
    return NavCore(
        load_map(map),
        num_robots,
        task,
        lidar,
        RobotConfig(body_radius=float(body_radius)),
        max_episode_steps,
        goal_tolerance,
    )


class NavEnv(gym.Env):
    """
    ## Description

    A differential-drive robot with a 2-D lidar drives on an occupancy-grid map: the set-up of
    MathWorks' "Avoid Obstacles Using Reinforcement Learning for Mobile Robots", used by Nasary
    et al. The reward is not code: it is the output of a fuzzy rulebook (``rulebooks/*.fz``)
    evaluated on named signals the environment computes each step.

    * ``fuzzynav/Avoid-v0`` (the paper's task): drive for 100 s without a collision.
    * ``fuzzynav/Goal-v0``: reach a sampled goal (within ``goal_tolerance`` m) without a collision.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``, scaled inside the env:

    | Num | Action | Physical command |
    |-----|--------|------------------|
    | 0 | a1 | linear speed v = 0.15 (a1 + 1), in [0, 0.3] m/s |
    | 1 | a2 | angular speed w = 0.3 a2, in [-0.3, 0.3] rad/s |

    ## Observation Space

    ``Box(-1, 1, (beams,), float32)`` for Avoid; Goal appends two entries.

    | Num | Observation | Scaling |
    |-----|-------------|---------|
    | 0 .. beams-1 | lidar readings r, right to left | 2 r / max_range - 1 (but see ``lidar_scaling``) |
    | beams | goal distance d (Goal only) | 2 min(d, max_range) / max_range - 1 |
    | beams+1 | goal bearing b (Goal only) | b / pi |

    ``lidar_scaling="log"`` scales a reading as 2 ln(r / 0.25) / ln(max_range / 0.25) - 1, r
    clipped to [0.25, max_range]: the near ranges, where avoiding happens, get more of [-1, 1].

    Readings carry Gaussian noise (sigma 0.1 m); a beam with no return within range reads the
    max range; readings are clipped to [0, max_range].

    ## Rewards

    ``reward = rulebook(signals)``: each rulebook input reads the signal it declares, from:
    ``linear_speed``, ``angular_speed`` (the command of the action given to this step, i.e. the
    MathWorks model's one-sample-delayed command), ``obstacle_distance`` (min reading),
    ``front_distance``, ``goal_distance``, ``goal_bearing``, ``progress``, ``collision``,
    ``elapsed_time``, ``path_length`` (see ``sim.core.SIGNALS``). A rulebook asking for another
    signal is rejected when the env is made. ``rulebooks/paper.fz`` is the default.

    ## Starting State

    A pose uniform over the free area and heading, resampled until every beam reads >= 0.5 m
    (noise-free). Goal: a goal uniform over the free points of the start's connected free space
    (4-connected cells, so a path exists for a point robot) at least 0.5 m from any blocked cell
    and at least 1 m from the start; Goal starts only where such a point exists.

    ## Episode End

    Terminated on a collision (any reading <= 0.25 m, or the robot off the map, or with
    ``body_radius`` > 0 a blocked cell within it) and, for Goal, on reaching the goal. Truncated
    after ``episode_steps`` (1000 = 100 s). The env truncates itself, because it must know the
    limit to report Avoid's success; the registered TimeLimit (``max_episode_steps=1000``) is the
    same. To shorten episodes pass ``episode_steps=N`` (``gymnasium.make`` keeps
    ``max_episode_steps`` for its TimeLimit wrapper and does not pass it on).

    ## Information

    ``pose`` (x, y, theta) in the map frame, ``path_length`` m, ``elapsed_time`` s, ``collision``,
    ``success`` (Avoid: reached the step limit without collision; Goal: reached the goal), and
    ``signals`` (name -> float).

    ## Attributes

    ``occupancy``: the map, a read-only bool array [rows, cols], True where blocked, row 0 at the
    top (as ROS map images). ``extent``: (x_min, x_max, y_min, y_max) of the map in metres, in the
    frame of ``info["pose"]``, so ``imshow(occupancy, extent=extent, origin="upper")`` draws the map
    under the poses. Read them through wrappers with ``env.get_wrapper_attr("extent")``; on a
    native vector env (``make_vec``) as ``envs.unwrapped.extent``, on a ``SyncVectorEnv`` with
    ``envs.get_attr("extent")``.

    ## Arguments

    ```python
    gymnasium.make("fuzzynav/Avoid-v0", map="office", rulebook="rulebooks/paper.fz")
    ```

    * ``map``: ``simple``, ``complex``, ``office``, ``random:SEED``, or a map_server YAML / image path.
    * ``rulebook``: a rulebook path, or a compiled kernel; ``reward_output``: which output is the reward.
    * ``lidar_beams`` (7), ``lidar_fov`` (3 pi / 4), ``lidar_range`` (12 m), ``lidar_noise`` (0.1 m),
      ``lidar_scaling`` (``"linear"``, the example's; ``"log"`` spreads the near ranges, see above).
    * ``body_radius`` (0: off), ``goal_tolerance`` (0.5 m), ``episode_steps`` (1000),
      ``render_mode`` (``"rgb_array"``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    task = "avoid"

    def __init__(
        self,
        map="simple",
        rulebook=None,
        reward_output=None,
        lidar_beams=7,
        lidar_fov=3 * np.pi / 4,
        lidar_range=12.0,
        lidar_noise=0.1,
        lidar_scaling="linear",
        body_radius=0.0,
        goal_tolerance=0.5,
        episode_steps=1000,
        render_mode=None,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.core = build_core(
            1,
            self.task,
            map,
            lidar_beams,
            lidar_fov,
            lidar_range,
            lidar_noise,
            lidar_scaling,
            body_radius,
            episode_steps,
            goal_tolerance,
        )
        self.reward_function = RewardFunction(rulebook, tuple(SIGNALS), reward_output)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = spaces.Box(-1.0, 1.0, (self.core.observation_size,), np.float32)
        self._ids = np.zeros(1, dtype=np.intp)
        self._trail: list[np.ndarray] = []
        self._renderer = None

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.core.reset(self._ids, [self.np_random])
        self._trail = [self.core.pose[0, :2].copy()]
        return self.core.observation()[0], self._info()

    def step(self, action):
        core = self.core
        a0, a1 = np.asarray(action, dtype=np.float64).reshape(2).tolist()
        signals = core.step_one(a0, a1)  # the batched step's arithmetic on floats: N = 1 is call overhead
        reward = self.reward_function.one(signals)
        if self.render_mode is not None:
            self._trail.append(core.pose[0, :2].copy())
        terminated, truncated = core.done_one()
        return core.observation_one(), reward, terminated, truncated, self._info(signals)

    def _info(self, signals=None):
        core = self.core
        if signals is None:
            signals = {name: float(v[0]) for name, v in core.signals.items()}
        else:
            signals = dict(signals)
        return {
            "pose": core.pose[0].copy(),
            "path_length": signals["path_length"],
            "elapsed_time": signals["elapsed_time"],
            "collision": bool(core.collision[0]),
            "success": bool(core.success[0]),
            "signals": signals,
        }

    @property
    def occupancy(self) -> np.ndarray:
        """The map: bool [rows, cols], True where blocked, row 0 at the top (as ROS images)."""
        return self.core.grid.occupied

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the map in metres, in the frame of ``info["pose"]``."""
        return self.core.grid.bounds

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from sim.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.core.grid)
        core = self.core
        goals = core.goal if core.task == "goal" else None
        return self._renderer.draw(core.pose, core.readings, core.lidar.angles, [np.array(self._trail)], goals)


class AvoidEnv(NavEnv):
    __doc__ = NavEnv.__doc__
    task = "avoid"


class GoalEnv(NavEnv):
    __doc__ = NavEnv.__doc__
    task = "goal"
