"""The benchmarks' timer: the best CPU seconds per call over a few rounds of a fixed budget.

CPU time (``time.process_time``), so other processes sharing the core do not count (their cache
traffic still does); the best round, since noise only ever adds time.
"""

from __future__ import annotations

import time


def best_time(fn, budget: float = 0.5, repeats: int = 5) -> float:
    """Best CPU seconds per call of ``fn()`` over ``repeats`` rounds of about ``budget`` seconds
    each, after one warm-up call (the second call, timed alone, sizes the rounds)."""
    fn()
    t0 = time.process_time()
    fn()
    once = max(time.process_time() - t0, 1e-7)
    n = max(1, int(budget / once))
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        for _ in range(n):
            fn()
        best = min(best, (time.process_time() - t0) / n)
    return best
