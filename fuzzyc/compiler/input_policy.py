"""The four input policies, written once: what each backend does with a value outside an input's
range or a NaN, and the messages it raises.

``clip`` (default) clips to the range; ``error`` raises ``InputError`` naming the input, the value
and the first offending row; ``nan`` evaluates the row clipped (a NaN reads as the range's low
end) and returns NaN for every output of that row; ``matlab`` evaluates unclipped, as
``evalfis`` does. A NaN input under any policy but ``nan`` raises ``InputError``.

``InputPolicies.apply`` is the array form, over an ``xp`` namespace (``membership_array.NUMPY``
for the numpy Kernel and the standalone module, which embeds this file's classes; the torch
backend's ``TorchOps``); ``InputPolicies.row`` the scalar form for one row of floats. The
compiled loop clips to ``clip_lo``/``clip_hi`` itself and reports a NaN, which ``apply`` then
names.
"""

from __future__ import annotations

import numpy as np


class InputError(ValueError):
    """An input value the input's policy does not accept (NaN, or out of range under ``error``)."""


class InputPolicies:
    """Each input's name, range and policy, and the bounds the policies clip to ([n, 1] arrays,
    -inf/+inf under ``matlab``). A plain class: the standalone module copies it, with numpy alone."""

    def __init__(self, names, ranges, policies):
        self.names, self.policies = tuple(names), tuple(policies)
        self.lo = np.array([float(r[0]) for r in ranges]).reshape(-1, 1)
        self.hi = np.array([float(r[1]) for r in ranges]).reshape(-1, 1)
        matlab = np.array([p == "matlab" for p in policies], dtype=bool).reshape(-1, 1)
        self.clip_lo, self.clip_hi = np.where(matlab, -np.inf, self.lo), np.where(matlab, np.inf, self.hi)
        # (lo, hi) as floats per input, None under matlab: ``row``'s bounds
        self.scalar = tuple(None if p == "matlab" else (float(r[0]), float(r[1])) for r, p in zip(ranges, policies))

    @classmethod
    def from_plan(cls, plan):
        return cls([i.name for i in plan.inputs], [(i.lo, i.hi) for i in plan.inputs], [i.policy for i in plan.inputs])

    def apply(self, xp, X, bounds=None):
        """X [n, B] -> (the values the rules see [n, B], the rows the ``nan`` policy blanks [B],
        or None where no input has it). ``bounds``: (lo, clip_lo, clip_hi) as ``xp`` arrays, where
        numpy's are not (torch)."""
        lo, clip_lo, clip_hi = bounds or (self.lo, self.clip_lo, self.clip_hi)
        Xc = xp.clip(X, clip_lo, clip_hi)  # NaN survives: it is checked next
        lowest = Xc.min() if X.shape[1] else 0.0  # Xc: contiguous, and clipping keeps NaN
        if lowest != lowest:  # a NaN somewhere (one pass): whose, and may it be there
            for k, policy in enumerate(self.policies):
                bad = X[k] != X[k]
                if policy != "nan" and bad.any():
                    raise InputError(
                        f"input '{self.names[k]}' is NaN at row {_first(bad)} (its out-of-range policy is "
                        f"'{policy}'; use 'nan' to get NaN outputs instead)"
                    )
        blank = None
        for k, policy in enumerate(self.policies):
            if policy == "error":
                bad = (X[k] < self.lo[k, 0]) | (X[k] > self.hi[k, 0])
                if bad.any():
                    r = _first(bad)
                    raise InputError(
                        f"input '{self.names[k]}' = {float(X[k][r])!r} at row {r} is outside its range "
                        f"[{self.lo[k, 0]:g}, {self.hi[k, 0]:g}] (policy 'error')"
                    )
            elif policy == "nan":
                bad = ~((X[k] >= self.lo[k, 0]) & (X[k] <= self.hi[k, 0]))
                blank = bad if blank is None else (blank | bad)
        if blank is not None:
            Xc = xp.where(Xc != Xc, lo, Xc)  # only the nan policy's NaNs are left: evaluated clipped, then blanked
        return Xc, blank

    def row(self, values):
        """One row of floats after the policies, or None where the array form must answer (a NaN,
        a value a strict policy refuses, an infinite value unclipped)."""
        xs = []
        for k, (v, bounds) in enumerate(zip(values, self.scalar)):
            if v != v:
                return None
            if bounds is None:
                if v in (np.inf, -np.inf):
                    return None
            else:
                lo, hi = bounds
                if v < lo or v > hi:
                    if self.policies[k] != "clip":
                        return None
                    v = lo if v < lo else hi
            xs.append(v)
        return xs


def _first(mask) -> int:
    return int(np.flatnonzero(np.asarray(mask))[0])
