"""The paper's numbers (SPEC section 4) from per-task results, and small statistics helpers."""

from __future__ import annotations

import math
from collections import deque

import numpy as np


def wilson_interval(successes: int, trials: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95 % Wilson score interval for a binomial proportion (sane at 0 and 1, unlike Wald)."""
    if trials == 0:
        return (0.0, 1.0)
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)  # exact ends, not 5e-17
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return (low, high)


class MovingAverage:
    """Mean of the last `window` values (of all so far while fewer), as MATLAB's AverageReward."""

    def __init__(self, window: int, values: list[float] | None = None):
        self.values: deque[float] = deque(values or [], maxlen=window)

    def add(self, value: float) -> float:
        self.values.append(float(value))
        return self.mean

    @property
    def mean(self) -> float:
        return float(np.mean(self.values)) if self.values else float("nan")


def summarise_tasks(tasks: list[dict], wall_seconds: float) -> dict:
    """Success rate (with Wilson CI), collision rate, path length and execution time averaged
    over the successful tasks, and wall time per task."""
    n = len(tasks)
    successes = sum(bool(t["success"]) for t in tasks)
    collisions = sum(bool(t["collision"]) for t in tasks)
    good = [t for t in tasks if t["success"]]

    def mean_of(key: str) -> float | None:
        values = [t[key] for t in good if t.get(key) is not None and math.isfinite(t[key])]
        return float(np.mean(values)) if values else None

    low, high = wilson_interval(successes, n)
    return {
        "tasks": n,
        "successes": successes,
        "success_rate": successes / n if n else None,
        "success_rate_ci95": [low, high],
        "collision_rate": collisions / n if n else None,
        "average_path_length_m": mean_of("path_length"),
        "average_execution_time_s": mean_of("elapsed_time"),
        "average_reward": float(np.mean([t["reward"] for t in tasks])) if n else None,
        "wall_time_s": wall_seconds,
        "wall_time_per_task_s": wall_seconds / n if n else None,
    }
