"""2-D lidar on an occupancy grid: exact traversal, one table look-up per grid line crossed.

A beam stops where it first enters a blocked cell, so one-cell walls never let a beam through
at any angle. Each ray is walked along its *major* axis (the one it moves along faster), one
*line* (row or column across the minor axis) at a time. Within a line the ray covers a
contiguous stretch of cells, from where it enters the line to where it leaves it; a per-map
table (:attr:`sim.grid.OccupancyGrid.lidar_frames`) gives the first blocked cell at or after any
cell along its line, so one look-up says whether the stretch is clear. The tables come in four
mirrored *frames* (+x, -x, +y, -y), so every ray runs towards increasing cell index. In open
space a second table, the largest free box ahead of each cell (towards the ray's next lines),
lets a ray jump over many lines at once. A 12 m beam on a 0.1 m grid costs about five steps.

Three implementations of the same arithmetic, bit for bit (tests check):

* ``sim.lidar_jit``: ``_walk_few`` compiled with numba, used for every scan when numba is
  installed (a few microseconds per robot);
* ``_walk``: numpy, all rays at once, in rounds (jump, then walk a fixed number of lines;
  most rays end in the first round);
* ``_walk_few``: plain Python over floats, for the handful of beams of one robot, where numpy's
  per-call overhead would dominate.

Bookkeeping, in cells of the padded grid (one blocked border cell around the map, y up): a ray
with minor direction ``dv`` enters its k-th line (k >= 1) at ``t_k = k dt + tb`` with
``dt = 1 / |dv|`` and ``tb = t_1 - dt``, and starts in line 0 at ``t_0 = 0`` (``t_1`` and ``dt``
capped at ``t_cap``, a little over the range, which keeps every time small and changes nothing
within range). Line k holds cells ``int(u + t_k du)`` to
``int(u + t_(k+1) du)`` (``u`` the mirrored major coordinate, ``du > 0``), and the hit time is
``t_k`` if its entry cell is blocked, else the time the ray crosses into the blocked cell's
face. Every time is a function of the line number alone, so skipping clear lines changes no
result. Past the border wall indices are garbage, but a ray gets there only after the border
(always blocked) has stopped it, so the first hit is unaffected.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.grid import OccupancyGrid

_TINY = 1e-300  # |dv| floor: an axis-parallel ray crosses no line, but stays finite arithmetic
FEW_RAYS = 32  # up to this many rays per call, Lidar.ranges walks them in plain Python
TAIL_RAYS = 8  # when a numpy round leaves this few rays going, they finish in plain Python
FIRST_PASS = 10  # lines per ray walked in the first numpy round (after a jump over open space)
LATER = 24  # lines per ray walked in each later round (after another jump)


SCALINGS = ("linear", "log")
"""How readings become observations: `LidarConfig.observe`."""
LOG_FLOOR = 0.25
"""m: the reading that the log scaling maps to -1 (the collision range: no robot alive reads less)."""


@dataclass(frozen=True)
class LidarConfig:
    """Beam layout, noise and observation scaling. Defaults: the MathWorks example (SPEC section 3)."""

    beams: int = 7
    fov: float = 3 * np.pi / 4  # first to last beam, radians; 7 beams -> -3pi/8 .. 3pi/8 in pi/8 steps
    max_range: float = 12.0
    noise_sigma: float = 0.1
    scaling: str = "linear"

    def __post_init__(self):
        if self.beams < 1:
            raise ValueError(f"lidar beams must be >= 1, got {self.beams}")
        if not self.max_range > 0:
            raise ValueError(f"lidar max_range must be > 0, got {self.max_range}")
        if self.noise_sigma < 0:
            raise ValueError(f"lidar noise_sigma must be >= 0, got {self.noise_sigma}")
        if self.scaling not in SCALINGS:
            raise ValueError(f"lidar scaling must be one of {', '.join(SCALINGS)}, got {self.scaling!r}")
        if self.scaling == "log" and not self.max_range > LOG_FLOOR:
            raise ValueError(f"log lidar scaling needs a max_range above {LOG_FLOOR} m, got {self.max_range}")

    def observe(self, readings: np.ndarray) -> np.ndarray:
        """Readings in metres -> observations in [-1, 1]. 'linear': 2 r / max_range - 1 (the
        example's). 'log': 2 ln(r / f) / ln(max_range / f) - 1 with r clipped to [f, max_range],
        f = LOG_FLOOR. With the 12 m default, the readings between collision and 2 m, where avoiding
        happens, take 15 % of the observation's range under 'linear' and 54 % under 'log'."""
        if self.scaling == "log":
            r = np.clip(readings, LOG_FLOOR, self.max_range)
            return 2.0 * np.log(r / LOG_FLOOR) / np.log(self.max_range / LOG_FLOOR) - 1.0
        return 2.0 * readings / self.max_range - 1.0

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
    x, y, angle = np.broadcast_arrays(
        np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64), np.asarray(angle, dtype=np.float64)
    )
    res = grid.resolution
    # Grid units, y up, shifted by the one-cell padded border.
    pos = np.stack([(x.ravel() - grid.origin[0]) / res + 1.0, (y.ravel() - grid.origin[1]) / res + 1.0])
    a = angle.ravel()
    d = np.stack([np.cos(a), np.sin(a)])
    return _walk(grid, pos, d, max_range / res, chunk).reshape(x.shape) * res


def _t_cap(t_max: float) -> float:
    """The cap on a ray's first line crossing and line spacing: a little past the range."""
    return t_max + 2.0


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
    t_cap = _t_cap(t_max)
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
    # Times past t_cap need not be exact: capping the first crossing and the spacing keeps
    # every time finite and small (a capped ray's line 2 lies past the range) with no clamping.
    t1 = np.minimum(np.where(vpos, 1.0 - frac, frac) * dt, t_cap)
    dt = np.minimum(dt, t_cap)
    tb = t1 - dt
    inv = 1.0 / (dt * du)  # lines per cell of major travel (<= 1)
    lstep = np.where(vpos, length, -length)
    frame = 2 * ~horiz + ~upos
    line = frame * size + fv.astype(np.intp) * length  # flat index of line 0 in next_blocked
    # int32 index arithmetic (tables are far below 2^31 entries): half the memory traffic.
    ahead = (frame + ~vpos) * size  # offset of the same cell in the box table (lines going -v: + size)
    # Per-ray state, stacked so that dropping finished rays is two fancy-index calls.
    fs = np.stack([u, du, dt, tb, inv, np.zeros(n)])  # j (last row): current line, as a float
    ints = np.stack([np.arange(n), lstep, line, u.astype(np.intp), ahead]).astype(
        np.int32
    )  # ray, step, line, entry cell, box offset
    out = np.full(n, t_max)
    while True:
        u, du, dt, tb, inv, j = fs
        idx, lstep, line, cell, ahead = ints
        # 1. Jump: the box of cl + 1 cells from the entry cell on, ahead along the line and
        #    towards the next lines, is free: the next m lines are clear if the ray moves at
        #    most cl cells along its line meanwhile (and m <= cl, as inv <= 1).
        cl = clear.take(line + ahead + cell)
        m = (np.maximum(cl, 0) * inv).astype(np.intp)
        tj = (j + m) * dt + tb
        cj = (tj * du + u).astype(np.int32)
        ok = (m >= 1) & (cj - cell <= cl)
        m *= ok
        j += m
        line += m * lstep
        cell[:] = np.where(ok, cj, cell)
        # 2. Walk the next `chunk` lines: line k holds cells[k] .. cells[k + 1].
        steps = np.arange(chunk + 1, dtype=np.float64)[:, None]
        t = (steps + j) * dt + tb  # [chunk + 1, rays]: entry time of each line
        np.maximum(t[0], 0.0, out=t[0])  # line 0 is entered at t = 0 (later lines at t > 0)
        cells = (t * du + u).astype(np.int32)
        nb = next_blocked.take((steps[:-1].astype(np.int32) * lstep + line) + cells[:-1], mode="clip")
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
        if go.sum() <= TAIL_RAYS:  # a few long beams left: plain Python beats another numpy round
            rest = idx[go]
            runs, boxes = grid.lidar_lists
            out[rest] = _walk_few(
                runs,
                boxes,
                rows,
                cols,
                pos[0, rest].tolist(),
                pos[1, rest].tolist(),
                d[0, rest].tolist(),
                d[1, rest].tolist(),
                t_max,
            )
            return out
        j += chunk
        line += chunk * lstep
        cell[:] = cells[-1]
        if not go.all():
            fs, ints = fs[:, go], ints[:, go]
        chunk = LATER


def ray(runs, clear, rows: int, cols: int, px: float, py: float, dx: float, dy: float, t_max: float) -> float:
    """One ray's range in cells, ``_walk``'s arithmetic in the same order (so the same floats),
    over tables ``runs`` (the next blocked cell minus the cell: free cells up to it) and
    ``clear`` (the box table), indexed like :attr:`sim.grid.OccupancyGrid.lidar_frames`.

    Plain Python that numba also compiles as it stands (``sim.lidar_jit``): lists or arrays,
    no calls in the loop, plain comparisons instead of abs()."""
    size = rows * cols
    t_cap = t_max + 2.0  # _t_cap
    px = 1e-9 if px < 1e-9 else (cols - 1e-9 if px > cols - 1e-9 else px)
    py = 1e-9 if py < 1e-9 else (rows - 1e-9 if py > rows - 1e-9 else py)
    adx = dx if dx >= 0.0 else -dx
    ady = dy if dy >= 0.0 else -dy
    if adx >= ady:
        if dx > 0:
            u, du, line = px, adx, 0
        else:
            u, du, line = cols - px, adx, size
        v, dv, adv, length = py, dy, ady, cols
    else:
        if dy > 0:
            u, du, line = py, ady, 2 * size
        else:
            u, du, line = rows - py, ady, 3 * size
        v, dv, adv, length = px, dx, adx, rows
    fv = int(v)  # v > 0: int() is floor
    dt = 1.0 / (adv if adv > _TINY else _TINY)
    frac = v - fv
    if dv > 0:
        t1 = (1.0 - frac) * dt
        lstep = length
        ahead = line
    else:
        t1 = frac * dt
        lstep = -length
        ahead = line + size
    if t1 > t_cap:
        t1 = t_cap
    if dt > t_cap:
        dt = t_cap
    tb = t1 - dt
    inv = 1.0 / (dt * du)
    line += fv * length
    c = int(u)
    t_in = 0.0
    j = 0
    while True:
        cl = clear[line + ahead + c]
        if cl >= 1:
            m = int(cl * inv)
            if m >= 1:
                tj = (j + m) * dt + tb
                cj = int(tj * du + u)
                if cj - c <= cl:
                    if tj >= t_max:
                        return t_max
                    j += m
                    c = cj
                    t_in = tj
                    line += m * lstep
                    continue
        j += 1
        t_out = j * dt + tb
        c2 = int(t_out * du + u)
        run = runs[line + c]
        if run <= c2 - c:
            t = t_in if run == 0 else (c + run - u) / du
            return t if t < t_max else t_max
        if t_out >= t_max:
            return t_max
        c = c2
        t_in = t_out
        line += lstep


def _walk_few(runs, clear, rows: int, cols: int, pxs, pys, dxs, dys, t_max: float) -> list[float]:
    """``_walk`` for a few rays (lists of positions and directions) in plain Python, where numpy's
    per-call overhead would dominate: :func:`ray` for each."""
    return [ray(runs, clear, rows, cols, px, py, dx, dy, t_max) for px, py, dx, dy in zip(pxs, pys, dxs, dys)]


_COMPILED: list = []  # a cache of the import's outcome (module or None), not state


def _compiled_walk(required: bool):
    """``sim.lidar_jit``, or None (with one warning per process, saying why) without numba."""
    if not _COMPILED:
        try:
            from sim import lidar_jit
        except (ImportError, RuntimeError) as error:  # no numba, or numba without a writable cache location
            if required:
                raise
            import warnings

            warnings.warn(
                f"sim: the compiled lidar is unavailable ({type(error).__name__}: "
                f"{(str(error).strip().splitlines() or [''])[0]}); scans run in numpy/Python, "
                "5-10x slower (pip install 'numba>=0.59')",
                RuntimeWarning,
                stacklevel=3,
            )
            lidar_jit = None
        _COMPILED.append(lidar_jit)
    if required and _COMPILED[0] is None:
        from sim import lidar_jit  # noqa: F401  (raises the import's own error)
    return _COMPILED[0]


class Lidar:
    """A lidar of fixed layout on one map: ``ranges(pose)`` for a batch of poses,
    ``ranges_one(x, y, cos, sin)`` for one robot (the same floats, without numpy's overhead)."""

    def __init__(self, grid: OccupancyGrid, config: LidarConfig = LidarConfig(), jit: bool | None = None):
        """``jit``: walk with the compiled loop (``sim.lidar_jit``; None: when numba is
        installed), or in numpy / plain Python (False)."""
        self.grid = grid
        self.config = config
        self.angles = config.angles
        self._cos, self._sin = np.cos(self.angles), np.sin(self.angles)
        self._cos_list, self._sin_list = self._cos.tolist(), self._sin.tolist()
        self._runs, self._clear = grid.lidar_lists
        self._rows, self._cols = grid.padded_up.shape
        self._t_max = config.max_range / grid.resolution
        self._jit = None
        if jit is not False:
            self._jit = _compiled_walk(required=bool(jit))
            if self._jit is not None:
                self._tables = self._jit.tables(grid)

    def ranges(self, pose: np.ndarray) -> np.ndarray:
        """Noise-free ranges [N, beams], metres, for poses [N, 3] (x, y, theta)."""
        pose = np.asarray(pose, dtype=np.float64)
        grid = self.grid
        beams = len(self.angles)
        if self._jit is not None:
            out = np.empty((len(pose), beams))
            pose = np.ascontiguousarray(pose)
            self._jit.scan_poses(
                *self._tables,
                self._rows,
                self._cols,
                pose,
                np.cos(pose[:, 2]),
                np.sin(pose[:, 2]),
                float(grid.origin[0]),
                float(grid.origin[1]),
                self._cos,
                self._sin,
                self._t_max,
                grid.resolution,
                out,
            )
            return out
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
        if self._jit is not None:
            out = np.empty(len(self._cos))
            self._jit.scan(
                *self._tables,
                self._rows,
                self._cols,
                px,
                py,
                cos_th,
                sin_th,
                self._cos,
                self._sin,
                self._t_max,
                res,
                out,
            )
            return out.tolist()
        dxs = [cos_th * ca - sin_th * sa for ca, sa in zip(self._cos_list, self._sin_list)]
        dys = [sin_th * ca + cos_th * sa for ca, sa in zip(self._cos_list, self._sin_list)]
        beams = len(dxs)
        r = _walk_few(
            self._runs, self._clear, self._rows, self._cols, [px] * beams, [py] * beams, dxs, dys, self._t_max
        )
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
