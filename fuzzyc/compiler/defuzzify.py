"""Defuzzification on MATLAB's sampled output grid, and the tables it needs (built once).

An output is aggregated from *units*: its terms when rules can be merged per term before the
grid (max aggregation, or sum with prod implication: ``agg(impl(w_r, mu_t))`` over the rules
of one term is ``impl(agg(w_r), mu_t)``), otherwise one unit per (rule, term) pair
(``FuzzyOutputPlan.units``).
``grid_tables`` samples the units' memberships on the grid (the lowered form's covers).
"""

from __future__ import annotations

import numpy as np

from fuzzyc.compiler import membership_array as mfn
from fuzzyc.compiler.plan import FuzzyOutputPlan, Plan


def matlab_grid(lo: float, hi: float, n: int) -> np.ndarray:
    """``linspace(lo, hi, n)`` as MATLAB computes it (``lo + (0:n-1)*(hi-lo)/(n-1)``, exact ends)."""
    k = np.arange(n, dtype=float)
    y = lo + (k * (hi - lo)) / (n - 1)
    y[-1] = hi
    return y


def grid_tables(plan: Plan, out: FuzzyOutputPlan):
    """(grid, unit memberships on the grid [n_units, S])."""
    grid = matlab_grid(out.lo, out.hi, plan.samples)
    term_mu = np.array([mfn.on_grid(t.shape, grid) for t in out.terms]).reshape(len(out.terms), len(grid))
    mu = term_mu[list(out.unit_terms)] if out.units else np.zeros((0, len(grid)))
    return grid, mu


# --- MATLAB's defuzzifiers on an aggregated curve AGG [S, B] (vectorised over the batch) ---
# (not the centroid: the interpreters sum it themselves)


def bisector(agg, grid, no_fire, out):
    """The first sample where the running area reaches half the total (MATLAB's loop)."""
    area = np.cumsum(agg, axis=0)
    k = np.argmax(area >= area[-1] / 2, axis=0)
    out[...] = np.where(area[-1] > 0, grid[k], no_fire)
    return out


def _max_set(agg):
    top = agg.max(axis=0)
    return top, agg == top


def mom(agg, grid, no_fire, out):
    top, at = _max_set(agg)
    out[...] = np.where(top > 0, (grid @ at) / np.maximum(at.sum(axis=0), 1), no_fire)
    return out


def som(agg, grid, no_fire, out):
    """Of the maximising samples, the one smallest in absolute value (MATLAB's ``min(abs(.))``)."""
    top, at = _max_set(agg)
    k = np.argmin(np.where(at, np.abs(grid)[:, None], np.inf), axis=0)
    out[...] = np.where(top > 0, grid[k], no_fire)
    return out


def lom(agg, grid, no_fire, out):
    top, at = _max_set(agg)
    k = np.argmax(np.where(at, np.abs(grid)[:, None], -np.inf), axis=0)
    out[...] = np.where(top > 0, grid[k], no_fire)
    return out


MATLAB_DEFUZZIFIERS = {"bisector": bisector, "mom": mom, "som": som, "lom": lom}
