"""The batched world: N robots on one map, one lidar, one step function.

Both the single env (N = 1) and the vector env drive this class, so physics, sensing, signals
and episode rules exist once. Every robot owns its random generator, and draws from it in the
same order whatever the batch around it: N robots seeded s, s+1, ... behave exactly like N
single envs seeded the same way.
"""

from __future__ import annotations

import numpy as np

from sim.grid import OccupancyGrid, components
from sim.lidar import Lidar, LidarConfig
from sim.robot import RobotConfig, body_hits, command, command_one, move, move_one

_TWO_PI = 2.0 * np.pi

TASKS = ("avoid", "goal")

SIGNALS = {
    "linear_speed": "commanded linear speed v of the action being rewarded, m/s (the MathWorks "
    "model reads it one sample late, i.e. the command that led to this state)",
    "angular_speed": "commanded angular speed w of the action being rewarded, rad/s",
    "obstacle_distance": "smallest lidar reading, m (no return counts as max range)",
    "front_distance": "reading of the beam closest to the heading, m",
    "goal_distance": "distance from the robot to its goal, m (0 in Avoid)",
    "goal_bearing": "goal direction relative to the heading, rad in (-pi, pi] (0 in Avoid)",
    "progress": "decrease of the goal distance over the step, m (0 in Avoid)",
    "collision": "1.0 if the step ended in a collision, else 0.0",
    "elapsed_time": "simulated time since the episode started, s",
    "path_length": "distance driven since the episode started, m",
}

_NOISE_BLOCK = 256  # steps of lidar noise drawn per generator call: one call per robot per block


class NavCore:
    """State and rules of N robots. Arrays are indexed by robot."""

    def __init__(
        self,
        grid: OccupancyGrid,
        num_robots: int,
        task: str = "avoid",
        lidar: LidarConfig = LidarConfig(),  # noqa: B008 (a frozen dataclass: one shared default is safe)
        robot: RobotConfig = RobotConfig(),  # noqa: B008 (frozen, as above)
        max_episode_steps: int | None = 1000,
        goal_tolerance: float = 0.5,
        min_goal_distance: float = 1.0,
    ):
        if task not in TASKS:
            raise ValueError(f"task must be one of {TASKS}, got {task!r}")
        self.grid, self.n, self.task = grid, int(num_robots), task
        self.lidar, self.robot = Lidar(grid, lidar), robot
        self.max_episode_steps = max_episode_steps
        self.goal_tolerance, self.min_goal_distance = goal_tolerance, min_goal_distance
        self.front_beam = int(np.argmin(np.abs(self.lidar.angles)))
        free = grid.free_cells
        if len(free) == 0:
            raise ValueError(f"{grid.name}: the map has no free cell to start in")
        self._free_xy = np.stack(grid.cell_to_world(free[:, 0], free[:, 1]), axis=1)  # cell centres
        if task == "goal":
            self._init_components(free)
        n, b = self.n, lidar.beams
        self.rngs: list[np.random.Generator | None] = [None] * n
        self.pose = np.zeros((n, 3))
        self.goal = np.zeros((n, 2))
        self.readings = np.full((n, b), lidar.max_range)
        self.path_length = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.collision = np.zeros(n, dtype=bool)
        self.success = np.zeros(n, dtype=bool)
        self.signals = {name: np.zeros(n) for name in SIGNALS}
        self._noise = np.zeros((n, _NOISE_BLOCK, b))
        self._cursor = np.full(n, _NOISE_BLOCK)
        self._rows = np.arange(n)

    # ---- episodes ------------------------------------------------------------------------------
    def reset(self, ids: np.ndarray, rngs=None) -> None:
        """Start new episodes for robots ``ids``. ``rngs`` (one per id) sets their generators; a
        new generator (a reseed) drops the noise buffered from the old one."""
        ids = np.asarray(ids, dtype=np.intp)
        if rngs is not None:
            for i, rng in zip(ids, rngs):
                if rng is not self.rngs[i]:
                    self.rngs[i] = rng
                    self._cursor[i] = _NOISE_BLOCK
        pose, ranges, start_cell = self._sample_starts(ids)
        self.pose[ids] = pose
        if self.task == "goal":
            self.goal[ids] = self._sample_goals(ids, pose, start_cell)
        self.path_length[ids] = 0.0
        self.steps[ids] = 0
        self.collision[ids] = False
        self.success[ids] = False
        self.readings[ids] = self.lidar.add_noise(ranges, self._draw_noise(ids))
        zero = np.zeros(len(ids))
        self._update_signals(ids, zero, zero, zero)
        self.signals["progress"][ids] = 0.0

    def _sample_starts(self, ids):
        """Uniform over the free area and heading (the same distribution as uniform over the map
        with free-cell rejection), resampled until every beam reads >= start_clearance."""
        pose = np.zeros((len(ids), 3))
        ranges = np.zeros((len(ids), self.lidar.config.beams))
        start_cell = np.zeros(len(ids), dtype=np.intp)
        pending = np.arange(len(ids))
        tries = 16
        for _ in range(1000):
            drawn = [self._candidates(ids[j], tries) for j in pending]
            cand = np.stack([d[0] for d in drawn])  # [p, tries, 3]
            cells = np.stack([d[1] for d in drawn])  # [p, tries]: their free-cell indices
            # The first candidate that passes wins; scan candidate c only for robots still
            # looking (most pass at once), which picks what scanning all of them would.
            found = np.zeros(len(pending), dtype=bool)
            for c in range(tries):
                looking = np.flatnonzero(~found)
                if looking.size == 0:
                    break
                sub = cand[looking, c]
                r = self.lidar.ranges(sub)
                ok = r.min(1) >= self.robot.start_clearance
                if self.task == "goal":  # a start from which some goal can be reached
                    ok[ok] = self._has_goal(sub[ok, :2], self._comp_of_free[cells[looking, c][ok]])
                if self.robot.body_radius > 0:
                    ok &= ~body_hits(self.grid, sub[:, :2], self.robot.body_radius)
                won = looking[ok]
                pose[pending[won]] = sub[ok]
                ranges[pending[won]] = r[ok]
                start_cell[pending[won]] = cells[looking, c][ok]
                found[won] = True
            pending = pending[~found]
            if pending.size == 0:
                return pose, ranges, start_cell
        goal = f" and a goal {self.min_goal_distance} m away" if self.task == "goal" else ""
        raise ValueError(
            f"{self.grid.name}: found no start pose with every beam >= "
            f"{self.robot.start_clearance} m{goal}; the map has no room to drive"
        )

    def _candidates(self, i, count, cells=None):
        """``count`` poses uniform over the free area (or over free cells ``cells``, indices
        into ``grid.free_cells``) and heading, from robot i's generator; and their cells."""
        rng = self.rngs[i]
        k = rng.integers(0, len(self._free_xy) if cells is None else len(cells), size=count)
        cell = k if cells is None else cells[k]
        u = rng.random((count, 3))
        xy = self._free_xy[cell] + (u[:, :2] - 0.5) * self.grid.resolution
        return np.concatenate([xy, (2 * u[:, 2:] - 1) * np.pi], axis=1), cell

    def _init_components(self, free):
        """Goals must be reachable: per free cell its 4-connected component of the space the
        robot can pass (free cells at least floor(collision_range / resolution) cells from
        every blocked one, so a gap narrower than about twice the collision range parts two
        rooms; cells nearer a wall form components of their own, with no roomy cell, so no
        Goal start), each component's cells, and those of its cells that are start_clearance
        from every blocked cell throughout (a component without one takes no Goal start)."""
        grid = self.grid
        box = grid.clearance_up[::-1][1:-1, 1:-1]  # box clearance in cells, laid out like free
        narrow = int(np.floor(self.robot.collision_range / grid.resolution + 1e-9))
        passable = ~grid.occupied & (box >= narrow)
        label = np.where(passable, components(passable), -2 - grid.free_components)[free[:, 0], free[:, 1]]
        roots, comp = np.unique(label, return_inverse=True)
        self._comp_of_free = comp  # component number of each free cell
        order = np.argsort(comp, kind="stable")
        bounds = np.searchsorted(comp[order], np.arange(len(roots) + 1))
        self._comp_cells = [order[bounds[c] : bounds[c + 1]] for c in range(len(roots))]
        # Box clearance c: every blocked cell is >= c cells from any point of the cell, so with
        # c >= start_clearance / resolution the whole cell is a valid goal area.
        full = int(np.ceil(self.robot.start_clearance / grid.resolution - 1e-9))
        clearance = grid.clearance_up[::-1][1:-1, 1:-1][free[:, 0], free[:, 1]]
        self._roomy_cells = [cells[clearance[cells] >= full] for cells in self._comp_cells]
        # A small room can hold a start but no roomy point min_goal_distance from it (Willow
        # Garage has several): such starts are refused. Where the roomy cells' centres span
        # 2 (min_goal_distance + half a cell diagonal) along an axis, the farther end of that
        # span is far enough from any start, so only the other components need a look.
        self._half_diagonal = grid.resolution * np.sqrt(0.5)
        reach = 2 * (self.min_goal_distance + self._half_diagonal)
        self._goal_anywhere = np.array(
            [len(cells) > 0 and np.ptp(self._free_xy[cells], axis=0).max() >= reach for cells in self._roomy_cells]
        )

    def _far_roomy(self, comp, xy):
        """Which roomy cells of component ``comp`` lie wholly min_goal_distance from point ``xy``."""
        centres = self._free_xy[self._roomy_cells[comp]]
        return np.hypot(*(centres - xy).T) - self._half_diagonal >= self.min_goal_distance

    def _has_goal(self, xy, comps):
        """For points [N, 2] in components ``comps``: does a goal cell lie min_goal_distance away."""
        ok = self._goal_anywhere[comps].copy()
        for j in np.flatnonzero(~ok):  # only starts in small rooms get here
            ok[j] = self._far_roomy(comps[j], xy[j]).any()
        return ok

    def _sample_goals(self, ids, start, start_cell):
        """A point in the start's connected component of free space (so a path exists), with
        start clearance around it, at least min_goal_distance from the start."""
        goals = np.zeros((len(ids), 2))
        for j, i in enumerate(ids):
            comp = self._comp_of_free[start_cell[j]]
            for attempt in range(1000):
                # Uniform over the component's valid points; should they be rare (a big
                # component with little room, a small room), draw from its cells that are valid
                # throughout, which the start check guarantees exist.
                cells = self._comp_cells[comp]
                if attempt >= 64:
                    cells = self._roomy_cells[comp][self._far_roomy(comp, start[j, :2])]
                xy = self._candidates(i, 16, cells)[0][:, :2]
                clear = ~body_hits(self.grid, xy, self.robot.start_clearance)
                far = np.hypot(*(xy - start[j, :2]).T) >= self.min_goal_distance
                ok = clear & far
                if ok.any():
                    goals[j] = xy[ok.argmax()]
                    break
            else:
                raise ValueError(
                    f"{self.grid.name}: found no goal {self.min_goal_distance} m from the start "
                    "in its connected free space"
                )
        return goals

    def _draw_noise(self, ids):
        out = self._cursor[ids] >= _NOISE_BLOCK
        for i in ids[out]:
            self._noise[i] = self.rngs[i].standard_normal(self._noise.shape[1:])
            self._cursor[i] = 0
        noise = self._noise[ids, self._cursor[ids]]
        self._cursor[ids] += 1
        return noise

    # ---- dynamics ------------------------------------------------------------------------------
    def step(self, action: np.ndarray, ids: np.ndarray | None = None) -> None:
        """Advance robots ``ids`` (default all) by one sample under ``action`` [len(ids), 2]."""
        if ids is None:
            ids = self._rows
        noise = self._draw_noise(ids)
        if len(ids) == self.n:  # every robot (ids ascending): slices index faster than arrays
            ids = slice(None)
        v, w = command(np.asarray(action, dtype=np.float64).reshape(-1, 2), self.robot)
        pose = move(self.pose[ids], v, w, self.robot.dt)
        self.pose[ids] = pose
        self.path_length[ids] += v * self.robot.dt
        self.steps[ids] += 1
        readings = self.lidar.add_noise(self.lidar.ranges(pose), noise)
        self.readings[ids] = readings
        collision = (readings.min(1) <= self.robot.collision_range) | ~self.grid.contains(pose[:, 0], pose[:, 1])
        if self.robot.body_radius > 0:
            collision |= body_hits(self.grid, pose[:, :2], self.robot.body_radius)
        self.collision[ids] = collision
        before = self.signals["goal_distance"][ids].copy()  # ids may be a slice (a view)
        self._update_signals(ids, v, w, collision.astype(np.float64))
        if self.task == "goal":
            self.signals["progress"][ids] = before - self.signals["goal_distance"][ids]
            reached = ~collision & (self.signals["goal_distance"][ids] <= self.goal_tolerance)
            self.success[ids] = reached
        else:
            self.success[ids] = False
        if self.max_episode_steps is not None and self.task == "avoid":
            self.success[ids] = ~collision & (self.steps[ids] >= self.max_episode_steps)

    def step_one(self, a0: float, a1: float) -> dict[str, float]:
        """:meth:`step` for a core of one robot, on Python floats: the same arithmetic in the
        same order (so the same floats, which tests check), without numpy's per-call overhead
        that dominates at N = 1. Updates the state arrays and returns the signals as floats."""
        cfg = self.robot
        v, w = command_one(a0, a1, cfg)
        x, y, th = self.pose[0].tolist()
        x, y, th = move_one(x, y, th, v, w, cfg.dt)
        pose = self.pose[0]
        pose[0], pose[1], pose[2] = x, y, th
        path_length = float(self.path_length[0]) + v * cfg.dt
        self.path_length[0] = path_length
        steps = int(self.steps[0]) + 1
        self.steps[0] = steps
        cursor = int(self._cursor[0])
        if cursor >= _NOISE_BLOCK:
            self._noise[0] = self.rngs[0].standard_normal(self._noise.shape[1:])
            cursor = 0
        self._cursor[0] = cursor + 1
        lidar = self.lidar
        readings = lidar.add_noise_one(
            lidar.ranges_one(x, y, float(np.cos(th)), float(np.sin(th))), self._noise[0, cursor].tolist()
        )
        self.readings[0] = readings
        x0, x1, y0, y1 = self.grid.bounds
        collision = min(readings) <= cfg.collision_range or not (x0 <= x < x1 and y0 <= y < y1)
        if cfg.body_radius > 0 and not collision:
            collision = bool(body_hits(self.grid, self.pose[:1, :2], cfg.body_radius)[0])
        self.collision[0] = collision
        sig = {
            "linear_speed": v,
            "angular_speed": w,
            "obstacle_distance": min(readings),
            "front_distance": readings[self.front_beam],
            "goal_distance": 0.0,
            "goal_bearing": 0.0,
            "progress": 0.0,
            "collision": 1.0 if collision else 0.0,
            "elapsed_time": steps * cfg.dt,
            "path_length": path_length,
        }
        if self.task == "goal":
            gx, gy = self.goal[0].tolist()
            dx, dy = gx - x, gy - y
            dist = float(np.sqrt(dx * dx + dy * dy))
            b = float(np.arctan2(dy, dx)) - th
            if b > np.pi:
                b = b - _TWO_PI
            elif b <= -np.pi:
                b = b + _TWO_PI
            sig["progress"] = float(self.signals["goal_distance"][0]) - dist
            sig["goal_distance"], sig["goal_bearing"] = dist, b
            success = not collision and dist <= self.goal_tolerance
        else:
            success = not collision and self.max_episode_steps is not None and steps >= self.max_episode_steps
        self.success[0] = success
        for name, value in sig.items():
            self.signals[name][0] = value
        return sig

    def observation_one(self) -> np.ndarray:
        """:meth:`observation` of robot 0, [observation_size] float32, from Python floats."""
        if self.lidar.config.scaling != "linear":  # the float path below is the linear one
            return self.observation()[0]
        r_max = self.lidar.config.max_range
        scan = [2.0 * r / r_max - 1.0 for r in self.readings[0].tolist()]
        if self.task == "goal":
            d = float(self.signals["goal_distance"][0])
            d = r_max if d > r_max else d
            scan += [2.0 * d / r_max - 1.0, float(self.signals["goal_bearing"][0]) / np.pi]
        return np.array(scan, dtype=np.float32)

    def done_one(self) -> tuple[bool, bool]:
        """(terminated, truncated) of robot 0 as bools."""
        term = bool(self.collision[0]) or (self.task == "goal" and bool(self.success[0]))
        trunc = not term and self.max_episode_steps is not None and int(self.steps[0]) >= self.max_episode_steps
        return term, trunc

    def _update_signals(self, ids, v, w, collision):
        s = self.signals
        s["linear_speed"][ids] = v
        s["angular_speed"][ids] = w
        r = self.readings[ids]
        s["obstacle_distance"][ids] = r.min(1)
        s["front_distance"][ids] = r[:, self.front_beam]
        s["collision"][ids] = collision
        s["elapsed_time"][ids] = self.steps[ids] * self.robot.dt
        s["path_length"][ids] = self.path_length[ids]
        if self.task == "goal":
            pose = self.pose[ids]
            delta = self.goal[ids] - pose[:, :2]
            dx, dy = delta[:, 0], delta[:, 1]
            s["goal_distance"][ids] = np.sqrt(dx * dx + dy * dy)
            b = np.arctan2(dy, dx) - pose[:, 2]
            s["goal_bearing"][ids] = np.where(b > np.pi, b - _TWO_PI, np.where(b <= -np.pi, b + _TWO_PI, b))

    # ---- episode status and views ----------------------------------------------------------------
    def terminated(self) -> np.ndarray:
        if self.task == "goal":
            return self.collision | self.success
        return self.collision.copy()

    def truncated(self) -> np.ndarray:
        if self.max_episode_steps is None:
            return np.zeros(self.n, dtype=bool)
        return ~self.terminated() & (self.steps >= self.max_episode_steps)

    @property
    def observation_size(self) -> int:
        return self.lidar.config.beams + (2 if self.task == "goal" else 0)

    def observation(self) -> np.ndarray:
        """Lidar scaled to [-1, 1] (`LidarConfig.observe`); for Goal also distance and bearing."""
        r_max = self.lidar.config.max_range
        scan = self.lidar.config.observe(self.readings)
        if self.task == "goal":
            d = np.minimum(self.signals["goal_distance"], r_max)
            scan = np.concatenate(
                [scan, (2.0 * d / r_max - 1.0)[:, None], (self.signals["goal_bearing"] / np.pi)[:, None]], 1
            )
        return scan.astype(np.float32)
