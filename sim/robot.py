"""Differential-drive robot: action scaling, unicycle motion, collision tests. Batched over robots."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.grid import OccupancyGrid


@dataclass(frozen=True)
class RobotConfig:
    """Robot and episode constants. Defaults: the MathWorks example (SPEC section 3)."""

    dt: float = 0.1  # sample time, s
    max_linear_speed: float = 0.3  # v = max/2 (a1 + 1), m/s
    max_angular_speed: float = 0.3  # w = max a2, rad/s
    collision_range: float = 0.25  # any beam at or below this ends the episode, m
    start_clearance: float = 0.5  # every beam of a start pose reads at least this, m
    body_radius: float = 0.0  # > 0: also a collision when a blocked cell is this close, m


def command(action: np.ndarray, config: RobotConfig) -> tuple[np.ndarray, np.ndarray]:
    """Actions [N, 2] in [-1, 1] -> linear speed v [N] in [0, vmax], angular speed w [N]."""
    a = np.minimum(np.maximum(action, -1.0), 1.0)  # np.clip costs several times more on tiny arrays
    return 0.5 * config.max_linear_speed * (a[:, 0] + 1.0), config.max_angular_speed * a[:, 1]


def move(pose: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float) -> np.ndarray:
    """Unicycle x' = v cos th, y' = v sin th, th' = w over one sample with v, w held constant.

    Integrated exactly (an arc, or a straight segment when w = 0), so the path length of a step
    is exactly v dt and the result does not depend on the integrator.
    """
    x, y, th = pose[:, 0], pose[:, 1], pose[:, 2]
    dth = w * dt
    small = np.abs(dth) < 1e-9
    # Chord of the arc: length v dt sinc(dth / 2), direction th + dth / 2.
    chord = v * dt * np.where(small, 1.0, np.sinc(dth / (2 * np.pi)))
    mid = th + 0.5 * dth
    th_new = np.arctan2(np.sin(th + dth), np.cos(th + dth))  # wrap to (-pi, pi]
    return np.stack([x + chord * np.cos(mid), y + chord * np.sin(mid), th_new], axis=1)


def body_hits(grid: OccupancyGrid, xy: np.ndarray, radius: float) -> np.ndarray:
    """True where a disc of ``radius`` around a point [N, 2] overlaps a blocked cell or the map edge."""
    if radius <= 0:
        return np.zeros(len(xy), dtype=bool)
    res = grid.resolution
    reach = int(np.ceil(radius / res)) + 1
    off = np.arange(-reach, reach + 1)
    row, col = grid.world_to_cell(xy[:, 0], xy[:, 1])
    rows = row[:, None, None] + off[None, :, None]  # [N, w, 1]
    cols = col[:, None, None] + off[None, None, :]  # [N, 1, w]
    # Nearest point of each cell box to the robot centre.
    cx0, cy0 = grid.origin[0] + cols * res, grid.origin[1] + (grid.shape[0] - 1 - rows) * res
    nx = np.clip(xy[:, 0, None, None], cx0, cx0 + res)
    ny = np.clip(xy[:, 1, None, None], cy0, cy0 + res)
    near = (nx - xy[:, 0, None, None]) ** 2 + (ny - xy[:, 1, None, None]) ** 2 < radius**2
    inside = (rows >= 0) & (rows < grid.shape[0]) & (cols >= 0) & (cols < grid.shape[1])
    blocked = np.where(inside, grid.occupied[np.clip(rows, 0, grid.shape[0] - 1), np.clip(cols, 0, grid.shape[1] - 1)], True)
    return (near & blocked).any(axis=(1, 2))
