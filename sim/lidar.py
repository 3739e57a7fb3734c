"""2-D lidar on an occupancy grid: exact traversal by free runs, batched over all rays.

A beam stops where it first enters a blocked cell, so one-cell walls never let a beam through
at any angle. Each ray is walked along its *major* axis (the one it moves along faster) one
*line* (row or column of the minor axis) at a time: inside a line it covers a contiguous run of
cells, from where it enters the line to where it leaves it, and a per-map table of free-run
lengths (:attr:`sim.grid.OccupancyGrid.free_runs`) says in one look-up whether a blocked cell
lies in that stretch. A 12 m ray on a 0.1 m grid crosses at most 87 lines, about 45 on
average, instead of up to 170 cell boundaries, and each costs a few operations.

Two implementations of the same arithmetic, bit for bit:

* ``_walk``: numpy, all rays at once, segments in passes (most rays end in the first);
* ``_walk_few``: plain Python over floats, for the handful of beams of one robot, where numpy's
  per-call overhead would dominate.

The segment bookkeeping, in grid units of the padded grid (one blocked border cell around the
map, y up): a ray with minor direction ``dv`` enters the k-th line (k >= 1) at
``t_k = k dt + tb`` with ``dt = 1 / |dv|`` and ``tb = t_1 - dt``, and starts in line 0 at
``t_0 = 0``; times are clamped to ``[0, t_cap]`` (``t_cap`` a little over the range). The cells
of line k are major-axis indices ``int(u + t_k du)`` to ``int(u + t_(k+1) du)``; the line holds
a blocked cell there exactly when the free run from its entry cell is no longer than the
stretch. The hit time is ``t_k`` if the entry cell itself is blocked, else the time of crossing
into the blocked cell's face. Past the border wall indices are garbage, but a ray reaches them
only after the border (always blocked) has stopped it, so the first hit is unaffected.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.grid import OccupancyGrid

_TINY = 1e-300  # |dv| floor: an axis-parallel ray crosses no line, but stays finite arithmetic
JUMP_FIRST = False
FEW_RAYS = 32  # up to this many rays per call, Lidar.ranges walks them in plain Python
FIRST_PASS = 12  # lines per ray walked in the first numpy round, from the start
LATER = 24  # lines per ray walked in each later round, after a jump over open space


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
    chunk: lines per ray in the first pass (default :data:`FIRST_PASS`); any value gives the
    same distances.
    """
    x, y, angle = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64),
                                      np.asarray(angle, dtype=np.float64))
    res = grid.resolution
    # Grid units, y up, shifted by the one-cell padded border.
    pos = np.stack([(x.ravel() - grid.origin[0]) / res + 1.0, (y.ravel() - grid.origin[1]) / res + 1.0])
    a = angle.ravel()
    d = np.stack([np.cos(a), np.sin(a)])
    return _walk(grid, pos, d, max_range / res, chunk).reshape(x.shape) * res


def _limits(t_max: float) -> tuple[float, int]:
    """(t_cap, lines): times are clamped to t_cap > t_max, and ``lines`` lines always reach
    past t_max (a line takes dt >= sqrt 2 cells of travel, since |dv| <= 1 / sqrt 2)."""
    return t_max + 2.0, int(np.ceil(t_max / np.sqrt(2.0))) + 3


def _frames(grid: OccupancyGrid):
    rows, cols = grid.padded_up.shape
    nb, clear = grid.lidar_frames
    return rows, cols, nb, clear


def _walk(grid: OccupancyGrid, pos: np.ndarray, d: np.ndarray, t_max: float, chunk: int | None = None) -> np.ndarray:
    """Ranges in cells from positions [2, rays] (padded grid units) along unit directions
    [2, rays] (row 0: x, row 1: y). Rounds of: jump over lines in open space, then walk the
    next ``chunk`` lines of every ray still going."""
    rows, cols, next_blocked, clear = _frames(grid)
    size = rows * cols
    n = pos.shape[1]
    t_cap, lines = _limits(t_max)
    chunk = max(1, int(chunk or FIRST_PASS))
    # Positions off the padded grid are beyond the wall around the map: clamp onto that wall.
    pos = np.minimum(np.maximum(pos, 1e-9), np.array([[cols - 1e-9], [rows - 1e-9]]))
    horiz = np.abs(d[0]) >= np.abs(d[1])
    p = np.where(horiz, pos, pos[::-1])  # rows: major, minor coordinate
    q = np.where(horiz, d, d[::-1])
    length = np.where(horiz, cols, rows)  # cells per line
    upos = q[0] > 0
    u = np.where(upos, p[0], length - p[0])  # mirrored frames: every ray runs towards +u
    du = np.abs(q[0])
    dv = q[1]
    fv = np.floor(p[1])
    dt = 1.0 / np.maximum(np.abs(dv), _TINY)
    frac = p[1] - fv
    vpos = dv > 0
    tb = np.where(vpos, 1.0 - frac, frac) * dt - dt
    inv = 1.0 / (dt * du)  # lines per cell of major travel (<= 1)
    lstep = np.where(vpos, length, -length)
    line = (2 * ~horiz + ~upos) * size + fv.astype(np.intp) * length  # flat index of line 0
    # Per-ray state, stacked so that dropping finished rays is two fancy-index calls.
    fs = np.stack([u, du, dt, tb, inv, np.zeros(n)])  # j (last row): current line, as a float
    ints = np.stack([np.arange(n), lstep, line, u.astype(np.intp)])  # ray, step, line, entry cell
    out = np.full(n, t_max)
    jump = JUMP_FIRST  # the first round walks from the start (short beams end in it)
    while True:
        u, du, dt, tb, inv, j = fs
        idx, lstep, line, cell = ints
        if jump:
            # 1. Jump: every cell within Chebyshev distance cl of the entry cell is free, so
            #    the next m lines are clear if the ray moves at most cl cells along its line.
            cl = clear.take(line + cell)
            m = (np.maximum(cl - 1, 0) * inv).astype(np.intp)
            tj = np.minimum((j + m) * dt + tb, t_cap)
            np.maximum(tj, 0.0, out=tj)  # rays with m = 0 (not jumping): keeps the cast finite
            cj = (tj * du + u).astype(np.intp)
            ok = (m >= 1) & (cj - cell <= cl)
            m *= ok
            j += m
            line += m * lstep
            cell[:] = np.where(ok, cj, cell)
        # 2. Walk the next `chunk` lines: line k holds cells[k] .. cells[k + 1].
        steps = np.arange(chunk + 1, dtype=np.float64)[:, None]
        t = (steps + j if jump else steps) * dt + tb  # [chunk + 1, rays]: entry time of each line
        np.maximum(t[0], 0.0, out=t[0])  # line 0 is entered at t = 0 (later lines at t > 0)
        np.minimum(t, t_cap, out=t)
        cells = (t * du + u).astype(np.intp)
        nb = next_blocked.take((steps[:-1].astype(np.intp) * lstep + line) + cells[:-1], mode="clip")
        hit = nb <= cells[1:]
        w = len(idx)
        at = hit.argmax(0) * w + np.arange(w)  # flat index of each ray's first hit line
        found = hit.ravel().take(at)
        b, c, te = nb.ravel().take(at), cells.ravel().take(at), t.ravel().take(at)
        th = np.where(b == c, te, (b - u) / du)
        out[idx[found]] = np.minimum(th[found], t_max)
        go = ~found & (t[-1] < t_max)
        if not go.any():
            return out
        j += chunk
        line += chunk * lstep
        cell[:] = cells[-1]
        if not go.all():
            fs, ints = fs[:, go], ints[:, go]
        jump, chunk = True, LATER


def _walk_few(next_blocked, clear, rows: int, cols: int, px: float, py: float, dxs, dys, t_max: float) -> list[float]:
    """``_walk`` for one position and a few directions, in plain Python, with the same
    arithmetic in the same order (so the same floats). ``next_blocked`` and ``clear`` index
    like :attr:`sim.grid.OccupancyGrid.lidar_frames` (lists or memoryviews)."""
    size = rows * cols
    t_cap = t_max + 2.0
    px = min(max(px, 1e-9), cols - 1e-9)
    py = min(max(py, 1e-9), rows - 1e-9)
    out = []
    for dx, dy in zip(dxs, dys):
        if abs(dx) >= abs(dy):
            u, v, du, dv, length, frame = px, py, dx, dy, cols, 0
        else:
            u, v, du, dv, length, frame = py, px, dy, dx, rows, 2
        if du > 0:
            du = abs(du)
        else:
            u, du, frame = length - u, abs(du), frame + 1
        fv = int(v)  # v > 0: int() is floor
        adv = abs(dv)
        dt = 1.0 / (adv if adv > _TINY else _TINY)
        frac = v - fv
        tb = ((1.0 - frac) if dv > 0 else frac) * dt - dt
        inv = 1.0 / (dt * du)
        lstep = length if dv > 0 else -length
        line = frame * size + fv * length
        c = int(u)
        t_in = 0.0
        j = 0
        while True:
            cl = clear[line + c]
            if cl >= 2:
                m = int((cl - 1) * inv)
                if m >= 1:
                    tj = (j + m) * dt + tb
                    if tj > t_cap:
                        tj = t_cap
                    cj = int(tj * du + u)
                    if cj - c <= cl:
                        if tj >= t_max:
                            out.append(t_max)
                            break
                        j += m
                        c, t_in = cj, tj
                        line += m * lstep
                        continue
            t_out = (j + 1) * dt + tb
            if t_out > t_cap:
                t_out = t_cap
            c2 = int(t_out * du + u)
            b = next_blocked[line + c]
            if b <= c2:
                t = t_in if b == c else (b - u) / du
                out.append(t if t < t_max else t_max)
                break
            if t_out >= t_max:
                out.append(t_max)
                break
            c, t_in = c2, t_out
            line += lstep
            j += 1
    return out


class Lidar:
    """A lidar of fixed layout on one map: ``ranges(pose)`` for a batch of poses,
    ``ranges_one(x, y, cos, sin)`` for one robot (the same floats, without numpy's overhead)."""

    def __init__(self, grid: OccupancyGrid, config: LidarConfig = LidarConfig()):
        self.grid = grid
        self.config = config
        self.angles = config.angles
        self._cos, self._sin = np.cos(self.angles), np.sin(self.angles)
        self._cos_list, self._sin_list = self._cos.tolist(), self._sin.tolist()
        self._next_blocked, self._clear = (memoryview(a) for a in grid.lidar_frames)
        self._rows, self._cols = grid.padded_up.shape
        self._t_max = config.max_range / grid.resolution

    def ranges(self, pose: np.ndarray) -> np.ndarray:
        """Noise-free ranges [N, beams], metres, for poses [N, 3] (x, y, theta)."""
        pose = np.asarray(pose, dtype=np.float64)
        grid = self.grid
        beams = len(self.angles)
        if len(pose) * beams <= FEW_RAYS:  # numpy's per-call overhead would dominate: plain Python
            c, s = np.cos(pose[:, 2]).tolist(), np.sin(pose[:, 2]).tolist()
            rows = [self.ranges_one(x, y, ci, si) for (x, y), ci, si in zip(pose[:, :2].tolist(), c, s)]
            return np.array(rows, dtype=np.float64).reshape(len(pose), beams)
        pos = np.repeat(((pose[:, :2] - grid.origin) / grid.resolution + 1.0).T, beams, axis=1)
        c, s = np.cos(pose[:, 2:3]), np.sin(pose[:, 2:3])
        # Beam directions by rotating the layout (as ranges_one does): [2, N * beams].
        d = np.stack([(c * self._cos - s * self._sin).ravel(), (s * self._cos + c * self._sin).ravel()])
        r = _walk(grid, pos, d, self._t_max)
        return r.reshape(len(pose), beams) * grid.resolution

    def ranges_one(self, x: float, y: float, cos_th: float, sin_th: float) -> list[float]:
        """Noise-free ranges (list of floats, metres) of one robot at (x, y) with heading
        cosine and sine ``cos_th``, ``sin_th`` (``np.cos`` / ``np.sin`` of theta, so that the
        result equals :meth:`ranges` bit for bit)."""
        grid = self.grid
        res = grid.resolution
        px = (x - grid.origin[0]) / res + 1.0
        py = (y - grid.origin[1]) / res + 1.0
        dxs = [cos_th * ca - sin_th * sa for ca, sa in zip(self._cos_list, self._sin_list)]
        dys = [sin_th * ca + cos_th * sa for ca, sa in zip(self._cos_list, self._sin_list)]
        r = _walk_few(self._next_blocked, self._clear, self._rows, self._cols, px, py, dxs, dys, self._t_max)
        return [v * res for v in r]

    def add_noise(self, ranges: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """Readings as the example's sensor gives them: Gaussian noise on returns, no return ->
        max range, clipped to [0, max_range] (so the scaled observation stays in [-1, 1])."""
        r = self.config.max_range
        noisy = np.where(ranges >= r, r, ranges + self.config.noise_sigma * noise)
        return np.minimum(np.maximum(noisy, 0.0), r)

    def add_noise_one(self, ranges: list[float], noise: list[float]) -> list[float]:
        """:meth:`add_noise` for one robot's list of ranges (the same floats)."""
        r, sigma = self.config.max_range, self.config.noise_sigma
        out = []
        for v, e in zip(ranges, noise):
            v = r if v >= r else v + sigma * e
            out.append(r if v > r else (0.0 if v < 0.0 else v))
        return out
