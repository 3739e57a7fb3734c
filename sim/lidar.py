"""2-D lidar on an occupancy grid: exact cell walk (Amanatides & Woo), batched over all rays.

A beam stops where it first enters a blocked cell, so one-cell walls never let a beam through
at any angle. All rays (robots x beams) advance together; each loop pass either jumps a ray
across open space (the clearance field says how far is safe) or walks it through the next
``chunk`` cell boundaries at once, computed in closed form from its two crossing
progressions. The loop is bounded by the range in cells.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.grid import OccupancyGrid

_QUARTER = np.array([[0.0], [np.pi / 2]])


@dataclass(frozen=True)
class LidarConfig:
    """Beam layout and noise. Defaults: the MathWorks example (SPEC section 3)."""

    beams: int = 7
    fov: float = 3 * np.pi / 4  # first to last beam, radians; 7 beams -> -3pi/8 .. 3pi/8 in pi/8 steps
    max_range: float = 12.0
    noise_sigma: float = 0.1

    def __post_init__(self):
        if self.beams < 1:
            raise ValueError(f"lidar beams must be >= 1, got {self.beams}")
        if not self.max_range > 0:
            raise ValueError(f"lidar max_range must be > 0, got {self.max_range}")
        if self.noise_sigma < 0:
            raise ValueError(f"lidar noise_sigma must be >= 0, got {self.noise_sigma}")

    @property
    def angles(self) -> np.ndarray:
        """Beam angles relative to the heading, radians, increasing (right to left)."""
        if self.beams == 1:
            return np.zeros(1)
        return np.linspace(-self.fov / 2, self.fov / 2, self.beams)


def cast_rays(grid: OccupancyGrid, x, y, angle, max_range: float, chunk: int | None = None) -> np.ndarray:
    """Exact distance (metres) from map-frame points along world angles to the first blocked
    cell, or ``max_range`` if there is none that close. The map edge counts as a wall.

    x, y, angle: float arrays broadcastable to one shape; the result has that shape.
    """
    x, y, angle = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64),
                                      np.asarray(angle, dtype=np.float64))
    res = grid.resolution
    # Grid units, y up, shifted by the one-cell padded border.
    pos = np.stack([(x.ravel() - grid.origin[0]) / res + 1.0, (y.ravel() - grid.origin[1]) / res + 1.0])
    return _walk(grid.padded_up, grid.clearance_up, pos, angle.ravel(), max_range / res, chunk).reshape(x.shape) * res


def _walk(blocked, clearance, pos, ang, t_max, chunk):
    """Ranges in cells from positions [2, rays] in grid units. State arrays are [2, rays]
    (row 0: x axis, row 1: y axis); chunk arrays are [chunk, 2, rays], so reductions run over
    the leading axis, which numpy does fast."""
    rows, cols = blocked.shape
    flat_blocked = blocked.ravel()
    n = pos.shape[1]
    # Positions off the padded grid are beyond the wall around the map: clamp onto that wall.
    pos = np.minimum(np.maximum(pos, 0.0), np.array([[cols - 1e-9], [rows - 1e-9]]))
    d = np.cos(ang[None, :] - _QUARTER)  # rows: cos, sin
    d[np.abs(d) < 1e-12] = 1e-12  # axis-aligned beams: keeps the crossing arithmetic finite
    step = np.where(d > 0, 1, -1)
    t_delta = 1.0 / np.abs(d)  # time between crossings of successive boundaries, per axis
    floor = np.floor(pos)
    cell = floor.astype(np.intp)
    t_next = np.where(d > 0, floor + 1 - pos, pos - floor) * t_delta  # next crossing, per axis
    start_blocked = flat_blocked[cell[1] * cols + cell[0]]
    # Crossings of one axis within range: at most t_max |d| + 1 <= t_max + 1.
    full = int(np.ceil(t_max)) + 1
    fixed = chunk is not None
    if not fixed:
        chunk = _chunk_for(n, full)
    if chunk >= full:
        # Few rays: one pass over the whole range; numpy call overhead dominates here.
        t_hit = _walk_chunk(flat_blocked, cols, pos, d, step, t_delta, cell, t_next, full)[0]
        return np.where(start_blocked, 0.0, np.minimum(t_hit, t_max))
    out = np.full(n, t_max)
    out[start_blocked] = 0.0
    idx = np.flatnonzero(~start_blocked)
    if idx.size < n:
        pos, d, step, t_delta, cell, t_next = (a[:, idx] for a in (pos, d, step, t_delta, cell, t_next))
    t = np.zeros(idx.size)
    flat_clear = clearance.ravel()
    limit = np.array([[cols - 1], [rows - 1]])
    for _ in range(int(t_max / (min(chunk, 8) - 1)) + 3):  # a pass moves the horizon >= chunk - 1 on
        # 1. Jump through open space: from anywhere in a cell of clearance c no blocked cell is
        #    within c cells; land 0.5 short so the landing cell is unambiguous and free.
        for _ in range(2):
            c = flat_clear[cell[1] * cols + cell[0]]
            jump = np.flatnonzero(c >= 1)
            if jump.size == 0:
                break
            tj = t[jump] + (c[jump] - 0.5)
            dj = d[:, jump]
            pj = pos[:, jump] + tj * dj
            fj = np.floor(pj)
            # Landing past the map edge means the wall around it is hit; clamp, the walk finds it.
            cell[:, jump] = np.minimum(np.maximum(fj, 0), limit)
            t_next[:, jump] = tj + np.where(dj > 0, fj + 1 - pj, pj - fj) * t_delta[:, jump]
            t[jump] = tj
        # 2. Walk the next `chunk` crossings of each axis; fewer rays left, longer walks.
        if not fixed:
            chunk = _chunk_for(idx.size, full)
        t_hit, horizon, last, other, cross = _walk_chunk(flat_blocked, cols, pos, d, step, t_delta, cell, t_next, chunk)
        done = (t_hit <= horizon) | (horizon >= t_max) | (t >= t_max)
        if done.any():
            out[idx[done]] = np.where(t_hit <= horizon, np.minimum(t_hit, t_max), t_max)[done]
            go = ~done
            if not go.any():
                break
            idx, t, horizon = idx[go], t[go], horizon[go]
            pos, d, step, t_delta, cell, t_next, last, other, cross = (
                a[:, go] for a in (pos, d, step, t_delta, cell, t_next, last, other, cross))
        # 3. Rays still going continue from the cell entered at the horizon.
        by_x = last[0] <= last[1]
        new_cell = np.where(by_x, np.stack([cross[0], other[0]]), np.stack([other[1], cross[1]]))
        t_next = t_next + np.abs(new_cell - cell) * t_delta
        cell = new_cell
        t = horizon
    return out


WALK_BUDGET = 1 << 16  # crossings examined per pass: bounds memory, and sets how many passes


def _chunk_for(rays: int, full: int) -> int:
    """Crossings per axis to walk in one pass: the whole range when the rays are few (numpy
    call overhead dominates), else what the budget allows (array work dominates, and the
    clearance jumps between passes skip open space)."""
    return int(min(full, max(8, WALK_BUDGET // (2 * max(rays, 1)))))


def _walk_chunk(flat_blocked, cols, pos, d, step, t_delta, cell, t_next, chunk):
    """First blocked cell among the next ``chunk`` crossings of each axis, in closed form.

    The i-th x-crossing enters column cx + (i+1) sx, in the row where the ray is at that time
    (symmetrically for y). Only cells entered before the horizon (the earlier of the two last
    crossings) are surely all listed, so a hit counts only up to it. Indices past the border
    wall may wrap around; harmless, since a ray gets there through the wall first.

    Returns (time of the first hit or inf [rays], horizon [rays], last crossing times
    [2, rays], and the other-axis and crossing-axis cell index at each axis' last crossing).
    """
    k = np.arange(chunk, dtype=np.float64)[:, None, None]
    times = t_next + t_delta * k  # [chunk, axis, rays]
    other = np.floor(pos[::-1] + times * d[::-1]).astype(np.intp)
    cross = cell + step * (k + 1).astype(np.intp)
    flat = other * np.array([[cols], [1]]) + cross * np.array([[1], [cols]])
    t_hit = np.where(flat_blocked.take(flat, mode="clip"), times, np.inf).min(0).min(0)
    last = times[-1]
    return t_hit, last.min(0), last, other[-1], cross[-1]


class Lidar:
    """A lidar of fixed layout on one map: ``scan(pose, rng)`` for a batch of poses."""

    def __init__(self, grid: OccupancyGrid, config: LidarConfig = LidarConfig()):
        self.grid = grid
        self.config = config
        self.angles = config.angles

    def ranges(self, pose: np.ndarray) -> np.ndarray:
        """Noise-free ranges [N, beams], metres, for poses [N, 3] (x, y, theta)."""
        pose = np.asarray(pose, dtype=np.float64)
        grid = self.grid
        beams = len(self.angles)
        pos = np.repeat(((pose[:, :2] - grid.origin) / grid.resolution + 1.0).T, beams, axis=1)
        ang = (pose[:, 2:3] + self.angles).ravel()
        r = _walk(grid.padded_up, grid.clearance_up, pos, ang, self.config.max_range / grid.resolution, None)
        return r.reshape(len(pose), beams) * grid.resolution

    def add_noise(self, ranges: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """Readings as the example's sensor gives them: Gaussian noise on returns, no return ->
        max range, clipped to [0, max_range] (so the scaled observation stays in [-1, 1])."""
        r = self.config.max_range
        noisy = np.where(ranges >= r, r, ranges + self.config.noise_sigma * noise)
        return np.minimum(np.maximum(noisy, 0.0), r)
