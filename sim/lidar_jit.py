"""The lidar's walk compiled (numba): ``sim.lidar._walk_few``, the same arithmetic in the same
order, so the same floats (tested), at compiled speed. One scan of one robot in pure Python
costs about 55 us, mostly the interpreter; compiled it is a few microseconds, and a batch of
robots is one call instead of numpy rounds. Importing this module imports numba;
``sim.lidar`` does so only when a Lidar is made, and falls back to Python without it."""

from __future__ import annotations

import numba
import numpy as np

_TINY = 1e-300  # as sim.lidar._TINY

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")


@_jit
def _ray(nb, clear, rows, cols, px, py, dx, dy, t_max):
    """One ray's range in cells (``_walk_few``'s loop body)."""
    size = rows * cols
    t_cap = t_max + 2.0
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
    fv = int(v)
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
        run = nb[line + c] - c
        if run <= c2 - c:
            t = t_in if run == 0 else (c + run - u) / du
            return t if t < t_max else t_max
        if t_out >= t_max:
            return t_max
        c = c2
        t_in = t_out
        line += lstep


@_jit
def scan_poses(nb, clear, rows, cols, pose, cos_th, sin_th, ox, oy, cos_beam, sin_beam, t_max, res, out):
    """Ranges in metres into ``out`` [N, beams] for poses [N, 3] with their headings' cosines and
    sines (numpy's, so that every path gets the same floats), as ``Lidar.ranges`` computes them."""
    for k in range(pose.shape[0]):
        px = (pose[k, 0] - ox) / res + 1.0
        py = (pose[k, 1] - oy) / res + 1.0
        c, s = cos_th[k], sin_th[k]
        for i in range(cos_beam.shape[0]):
            dx = c * cos_beam[i] - s * sin_beam[i]
            dy = s * cos_beam[i] + c * sin_beam[i]
            out[k, i] = _ray(nb, clear, rows, cols, px, py, dx, dy, t_max) * res


@_jit
def scan(nb, clear, rows, cols, px, py, cos_th, sin_th, cos_beam, sin_beam, t_max, res, out):
    """One robot's ranges in metres into ``out`` [beams], beam directions rotated as
    ``Lidar.ranges_one`` rotates them."""
    for i in range(cos_beam.shape[0]):
        dx = cos_th * cos_beam[i] - sin_th * sin_beam[i]
        dy = sin_th * cos_beam[i] + cos_th * sin_beam[i]
        out[i] = _ray(nb, clear, rows, cols, px, py, dx, dy, t_max) * res


def tables(grid):
    """The grid's lidar tables as the compiled walk reads them (int32, as stored: a real map's
    four frames are tens of megabytes)."""
    nb, clear = grid.lidar_frames
    return np.ascontiguousarray(nb), np.ascontiguousarray(clear)
