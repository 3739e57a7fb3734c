"""Scripted reference drivers: the policies a reward must rank sensibly before anyone trains.

Each driver is an agent like the trained ones: it maps a batch of observations [N, obs] (the
lidar beams scaled to [-1, 1] first, right to left, as `sim` documents; Goal appends the goal
distance and bearing) to actions [N, 2] in [-1, 1]: a1 = 1 is the top linear speed, -1 standing
still; a2 = 1 the top turn rate to the left, -1 to the right. Every driver is one numpy
expression over the batch, and deterministic (the random one given its seed).

`kind` says what a reward should make of a driver: `degenerate` ones (stopping, circling in
place) never go anywhere, `traveling` ones cover ground without hitting things, `random` is
neither. On the Goal task only goal-seek travels to the goal; reflex and wall-follow, blind to
it, are `wandering` there. `fuzzynav probe` warns when a degenerate driver out-earns a traveling
one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

REFLEX_RANGE_M = 1.5
"""A front beam under this turns the reflex driver away (the issue's driver: 1.5 m)."""
FRONT_HALF_ANGLE = np.deg2rad(30.0)
"""Beams within this of the heading count as front beams (the middle three of 7 over 135 deg)."""
WALL_DISTANCE_M = 1.5
"""How far the wall follower keeps the wall on its right."""
SIDE_CLEARANCE_M = 1.0
"""A beam under this at a side turns the goal seeker away from that side."""
LIDAR_RANGE_M = 12.0
LIDAR_FOV = 3 * np.pi / 4
"""The env's lidar defaults (sim.env.NavEnv): the scale of the observations."""
LOG_FLOOR_M = 0.25
"""The reading the env's `lidar_scaling="log"` maps to -1 (as sim documents)."""

TOP_SPEED, STAND_STILL = 1.0, -1.0
LEFT, RIGHT = 1.0, -1.0


@dataclass(frozen=True)
class Lidar:
    """How to read the beams out of an observation: count, field of view and range."""

    beams: int = 7
    fov: float = LIDAR_FOV
    max_range: float = LIDAR_RANGE_M
    scaling: str = "linear"
    """the env's `lidar_scaling`: how the observation encodes a reading."""

    @property
    def angles(self) -> np.ndarray:
        """Beam angles relative to the heading, right to left (as sim.lidar)."""
        if self.beams == 1:
            return np.zeros(1)
        return np.linspace(-self.fov / 2, self.fov / 2, self.beams)

    def ranges(self, obs: np.ndarray) -> np.ndarray:
        """Readings in metres [N, beams] from observations [N, obs]: the inverse of the env's
        scaling (a 'log' reading under LOG_FLOOR_M comes back as LOG_FLOOR_M)."""
        o = np.asarray(obs, dtype=np.float64)[:, : self.beams]
        if self.scaling == "log":
            return LOG_FLOOR_M * (self.max_range / LOG_FLOOR_M) ** (0.5 * (o + 1.0))
        return (o + 1.0) * (0.5 * self.max_range)

    @classmethod
    def of_env(cls, env_kwargs: dict) -> Lidar:
        """The lidar an env made with these keyword arguments has (its defaults where unset)."""
        return cls(
            int(env_kwargs.get("lidar_beams", cls.beams)),
            float(env_kwargs.get("lidar_fov", cls.fov)),
            float(env_kwargs.get("lidar_range", cls.max_range)),
            str(env_kwargs.get("lidar_scaling", cls.scaling)),
        )


DEFAULT_LIDAR = Lidar()


class Driver:
    """A scripted policy: ``driver(obs [N, obs]) -> actions [N, 2]`` float32 in [-1, 1]."""

    name = "driver"
    kind = "traveling"
    description = ""

    def __init__(self, lidar: Lidar = DEFAULT_LIDAR):
        self.lidar = lidar

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    @staticmethod
    def _actions(speed, turn, n: int) -> np.ndarray:
        out = np.empty((n, 2), dtype=np.float32)
        out[:, 0], out[:, 1] = speed, turn
        return out


class Stop(Driver):
    name, kind, description = "stop", "degenerate", "stands still"

    def __call__(self, obs):
        return self._actions(STAND_STILL, 0.0, len(obs))


class CircleLeft(Driver):
    name, kind, description = "circle left", "degenerate", "top speed, top turn rate to the left"

    def __call__(self, obs):
        return self._actions(TOP_SPEED, LEFT, len(obs))


class CircleRight(Driver):
    name, kind, description = "circle right", "degenerate", "top speed, top turn rate to the right"

    def __call__(self, obs):
        return self._actions(TOP_SPEED, RIGHT, len(obs))


class Reflex(Driver):
    """Straight at top speed; when a front beam reads under 1.5 m, turn at the full rate toward
    the side whose beams read more in total (left on a tie)."""

    name, kind = "reflex", "traveling"
    description = f"straight at top speed, full turn toward the open side under {REFLEX_RANGE_M} m ahead"

    def __init__(self, lidar: Lidar = DEFAULT_LIDAR, reflex_range: float = REFLEX_RANGE_M):
        super().__init__(lidar)
        angles = lidar.angles
        self.front = np.abs(angles) <= FRONT_HALF_ANGLE + 1e-9
        self.left, self.right = angles > 1e-9, angles < -1e-9
        self.reflex_range = reflex_range

    def away(self, r: np.ndarray) -> np.ndarray:
        """Turn [N]: full rate toward the more open side where something is close ahead, else 0."""
        blocked = (r[:, self.front] < self.reflex_range).any(axis=1)
        return np.where(blocked, self.open_side(r), 0.0)

    def open_side(self, r: np.ndarray) -> np.ndarray:
        """[N]: LEFT where the left beams read more in total than the right ones (or as much), else RIGHT."""
        return np.where(r[:, self.left].sum(1) >= r[:, self.right].sum(1), LEFT, RIGHT)

    def __call__(self, obs):
        return self._actions(TOP_SPEED, self.away(self.lidar.ranges(obs)), len(obs))


class WallFollow(Reflex):
    """Keeps a wall on its right at 1.5 m, at top speed: a proportional turn on the lateral
    distance the two right-most beams see (the nearer of the two, so a wall ahead-right counts
    before it is beside the robot); the reflex takes over when something is close ahead. With
    no wall within reach it bends right, at the full rate, until it finds one."""

    name, kind = "wall-follow", "traveling"
    description = f"top speed, wall {WALL_DISTANCE_M} m on the right, the reflex ahead"

    def __init__(self, lidar: Lidar = DEFAULT_LIDAR, wall_distance: float = WALL_DISTANCE_M, gain: float = 1.0):
        super().__init__(lidar)
        self.wall_distance, self.gain = wall_distance, gain
        right = np.flatnonzero(self.right)[:2]  # the right-most two beams
        self.side_beams, self.side_sines = right, np.sin(-lidar.angles[right])

    def __call__(self, obs):
        r = self.lidar.ranges(obs)
        if self.side_beams.size == 0:  # no beam looks right: the wall is never seen, the reflex drives
            return super().__call__(obs)
        side = (r[:, self.side_beams] * self.side_sines).min(axis=1)  # lateral distance to the right wall
        keep = np.clip(self.gain * (self.wall_distance - side), RIGHT, LEFT)
        blocked = (r[:, self.front] < self.reflex_range).any(axis=1)
        return self._actions(TOP_SPEED, np.where(blocked, self.away(r), keep), len(obs))


class GoalSeek(Reflex):
    """Goal task only: at top speed, turns toward the goal in proportion to its bearing (full
    rate from 30 deg off). Two reflexes come first: something close ahead turns it toward the
    open side, and a beam under 1 m at a side turns it away from that side (heading for a goal
    behind a wall otherwise grazes the wall; with it, 90 % of the goals on `simple` are reached
    instead of 43 %)."""

    name, kind = "goal-seek", "traveling"
    description = "top speed toward the goal bearing, the reflexes first"

    def __init__(self, lidar: Lidar = DEFAULT_LIDAR, side_clearance: float = SIDE_CLEARANCE_M):
        super().__init__(lidar)
        self.side_clearance = side_clearance

    def __call__(self, obs):
        obs = np.asarray(obs, dtype=np.float64)
        bearing = obs[:, self.lidar.beams + 1] * np.pi
        r = self.lidar.ranges(obs)
        toward = np.clip(bearing / FRONT_HALF_ANGLE, RIGHT, LEFT)
        blocked = (r[:, self.front] < self.reflex_range).any(axis=1)
        grazing = r.min(axis=1) < self.side_clearance
        nearer_left = r[:, self.left].min(axis=1, initial=np.inf) < r[:, self.right].min(axis=1, initial=np.inf)
        turn = np.where(blocked, self.away(r), np.where(grazing, np.where(nearer_left, RIGHT, LEFT), toward))
        return self._actions(TOP_SPEED, turn, len(obs))


class PotentialField(Reflex):
    """An artificial potential field (Khatib's): every beam pushes the heading away from what it
    sees with weight 1 / r^2, so the nearest things steer most, and the speed falls from the top
    at 2.5 m clear ahead to standing still at 1 m. Under 1.3 m ahead it turns at the full rate
    toward the open side (in place from 1 m). It keeps away from walls rather than waiting for
    one ahead: with the env's 0.1 m noise, a beam on a wall 0.5 m away reads under the 0.25 m
    collision range once in 160 steps (16 s), which ends more of the reflex and wall-follow
    drivers' runs than walls ahead do."""

    name, kind = "potential field", "traveling"
    description = "steers away from every beam by 1 / r^2, slows from 2.5 m ahead, turns in place at 1 m"

    def __init__(self, lidar: Lidar = DEFAULT_LIDAR, stop_at: float = 1.0, slow_from: float = 2.5, gain: float = 2.0):
        super().__init__(lidar)  # the reflex's front, left and right beams and its open side
        self.sines = np.sin(lidar.angles)
        self.stop_at, self.slow_from, self.gain = stop_at, slow_from, gain

    def steer(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(speed, turn) [N] from readings [N, beams] in metres."""
        ahead = r[:, self.front].min(axis=1)
        speed = 2.0 * np.clip((ahead - self.stop_at) / (self.slow_from - self.stop_at), 0.0, 1.0) - 1.0
        push = -(self.sines / np.maximum(r, 0.05) ** 2).sum(axis=1)  # > 0: more on the right, turn left
        turn = np.where(ahead <= self.stop_at + 0.3, self.open_side(r), np.clip(self.gain * push, RIGHT, LEFT))
        return speed, turn

    def __call__(self, obs):
        return self._actions(*self.steer(self.lidar.ranges(obs)), len(obs))


class Cautious(PotentialField):
    """The potential field, slower (from 3.5 m clear ahead to standing still at 1.5 m), that
    stands still, without turning, while any beam reads under 1 m. It trades travel for survival
    under the env's noise: turning in place sweeps the beams over walls that were out of view, and
    every step near a wall is a draw of the noise. On a cluttered map it mostly waits; it shows
    how much survival a driver that still travels can have there."""

    name, kind = "cautious", "traveling"
    description = "the potential field from 3.5 m, standing still while anything is within 1 m"

    def __init__(self, lidar: Lidar = DEFAULT_LIDAR, halt_within: float = 1.0):
        super().__init__(lidar, stop_at=1.5, slow_from=3.5)
        self.halt_within = halt_within

    def steer(self, r):
        speed, turn = super().steer(r)
        halted = r.min(axis=1) < self.halt_within
        return np.where(halted, STAND_STILL, speed), np.where(halted, 0.0, turn)


class Random(Driver):
    """Uniform random actions, drawn from its own seeded generator (the same seed, the same
    actions for the same batch sizes)."""

    name, kind, description = "random", "random", "uniform random actions (seeded)"

    def __init__(self, lidar: Lidar = DEFAULT_LIDAR, seed: int = 0):
        super().__init__(lidar)
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)

    def __call__(self, obs):
        return self.rng.uniform(-1.0, 1.0, size=(len(obs), 2)).astype(np.float32)


DRIVERS = {
    d.name: d for d in (Reflex, WallFollow, PotentialField, Cautious, GoalSeek, CircleLeft, CircleRight, Stop, Random)
}
"""Every scripted driver by name."""
GOAL_ONLY = ("goal-seek",)


def driver_names(task: str) -> list[str]:
    """The drivers that make sense on a task (goal-seek needs the Goal observation)."""
    return [name for name in DRIVERS if task == "goal" or name not in GOAL_ONLY]


def kind_on(name: str, task: str) -> str:
    """What a driver is on a task: on Goal, a traveling driver blind to the goal wanders."""
    kind = DRIVERS[name].kind
    return "wandering" if task == "goal" and kind == "traveling" and name not in GOAL_ONLY else kind


def resolve(name: str, task: str | None = None) -> str:
    """A driver's name as DRIVERS spells it, from a spelling with hyphens, underscores or spaces
    (`circle-left` on a command line); ValueError naming the drivers (that fit `task`)."""
    key = name.strip().lower().replace("_", " ").replace("-", " ")
    found = next((d for d in DRIVERS if d.replace("-", " ") == key), None)
    if found is None:
        raise ValueError(f"no driver {name!r}; drivers: {', '.join(DRIVERS)}")
    if task is not None and found not in driver_names(task):
        raise ValueError(f"driver {found!r} needs the goal task's observations (--task goal)")
    return found


def make_driver(name: str, lidar: Lidar = DEFAULT_LIDAR, seed: int = 0) -> Driver:
    """A driver by name (any spelling `resolve` takes); `seed` feeds the random one."""
    cls = DRIVERS[resolve(name)]
    return cls(lidar, seed=seed) if cls is Random else cls(lidar)
