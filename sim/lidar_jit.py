"""The lidar's walk compiled (numba): ``sim.lidar.ray`` itself, compiled, so the same floats
(tested), at compiled speed. One scan of one robot in pure Python
costs about 55 us, mostly the interpreter; compiled it is a few microseconds, and a batch of
robots is one call instead of numpy rounds. Importing this module imports numba;
``sim.lidar`` does so only when a Lidar is made, and falls back to Python without it."""

from __future__ import annotations

import numba
import numpy as np

from sim import lidar

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
_ray = _jit(lidar.ray)  # the plain-Python ray, compiled: the same arithmetic, so the same floats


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
    """The grid's lidar tables as the compiled walk reads them: run lengths (next blocked cell
    minus the cell, as ``OccupancyGrid.lidar_lists``) and the box table, int32 (a real map's
    four frames are tens of megabytes)."""
    return np.ascontiguousarray(grid.lidar_runs), np.ascontiguousarray(grid.lidar_frames[1])
