"""Exact mode, general case: the aggregated set integrated row by row, vectorised over rows.

Piecewise-linear terms with min or prod implication and max or sum aggregation: the aggregated
set is linear between its breakpoints, which are the terms' vertices, the crossings of their
segments, and (per row) where a segment meets a clip level (min) or where two scaled segments
cross (prod with max). Between consecutive breakpoints 2-point Gauss-Legendre is exact for the
area and the first moment, and the endpoint values follow by linear extrapolation, so centroid,
bisector, mom, som and lom are all exact up to rounding.

Piecewise-linear terms with probabilistic-OR aggregation, centroid: the same breakpoints, between
which the set is a polynomial of degree n_units, integrated exactly by Gauss-Legendre.

Other shapes, or probabilistic OR with another defuzzifier: adaptive Simpson on a mesh shared by the rows of
a chunk, refined until every interval's error estimate is within ``SMOOTH_TOLERANCE`` times its
share of the range and the row's height (its strengths' sum, at most 1), so each integral's
error is at most about ``SMOOTH_TOLERANCE * (hi - lo)`` times that height and a centroid's does
not grow as the rules fire more weakly.
The bisector is the root of the running area, inside its mesh interval by the quartic Boole's
rule integrates; mom, som and lom take the top from the mesh refined by golden section and the
top's edges by bisection on the set itself, so neither depends on the mesh's spacing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fuzzyc.compiler import membership_array as mfn
from fuzzyc.compiler.plan import FuzzyOutputPlan, Plan

SMOOTH_TOLERANCE = 1e-11
MAX_DEPTH = 30
GL = (0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0))


@dataclass(frozen=True)
class ExactTables:
    shapes: tuple
    implication: str
    aggregation: str
    defuzzifier: str
    lo: float
    hi: float
    no_fire: float
    segments: np.ndarray | None  # [n_seg, 5]: unit, y0, v0, y1, v1 (None: not piecewise linear)
    fixed: np.ndarray | None  # breakpoints that do not depend on the row


def _unit_shapes(plan: Plan, out: FuzzyOutputPlan):
    return tuple(out.terms[t].shape for t, _ in out.units)


def tables(plan: Plan) -> dict:
    result = {}
    for out in plan.fuzzy_outputs if plan.system == "mamdani" else ():
        shapes = _unit_shapes(plan, out)
        pl = all(s.type in mfn.PIECEWISE_LINEAR for s in shapes) and (
            plan.aggregation in ("max", "sum") or (plan.aggregation == "probor" and plan.defuzzifier == "centroid")
        )
        segments = fixed = None
        if pl and shapes:
            segs, pts = [], {out.lo, out.hi}
            for u, s in enumerate(shapes):
                xs, ys = mfn.polyline(s, out.lo, out.hi)
                pts.update(xs.tolist())
                for i in range(len(xs) - 1):
                    if xs[i + 1] > xs[i]:
                        segs.append((u, xs[i], ys[i], xs[i + 1], ys[i + 1]))
            segments = np.array(segs, dtype=float).reshape(-1, 5)
            # crossings of segments of different units (the unclipped lines)
            for i in range(len(segs)):
                for j in range(i + 1, len(segs)):
                    a, b = segs[i], segs[j]
                    if a[0] == b[0]:
                        continue
                    left, right = max(a[1], b[1]), min(a[3], b[3])
                    if right <= left:
                        continue
                    fa = lambda y, s=a: s[2] + (s[4] - s[2]) * (y - s[1]) / (s[3] - s[1])  # noqa: E731
                    fb = lambda y, s=b: s[2] + (s[4] - s[2]) * (y - s[1]) / (s[3] - s[1])  # noqa: E731
                    da, db = fa(left) - fb(left), fa(right) - fb(right)
                    if da * db < 0:
                        pts.add(left + (right - left) * da / (da - db))
            fixed = np.array(sorted(pts))
        result[out.index] = ExactTables(
            shapes, plan.implication, plan.aggregation, plan.defuzzifier, out.lo, out.hi, out.no_fire, segments, fixed
        )
    return result


def _aggregate(S, shapes, implication, aggregation, Y):
    """mu at points Y [B, P] given unit strengths S [n_units, B]."""
    acc = None
    for u, shape in enumerate(shapes):
        m = mfn.evaluate(shape, Y)
        s = S[u][:, None]
        v = np.minimum(s, m) if implication == "min" else s * m
        if acc is None:
            acc = v
        elif aggregation == "max":
            acc = np.maximum(acc, v)
        elif aggregation == "sum":
            acc = acc + v
        else:
            acc = acc + v - acc * v
    return acc


def _row_breakpoints(S, t: ExactTables):
    """[B, P] sorted breakpoints of the aggregated polyline for each row."""
    B = S.shape[1]
    seg = t.segments
    unit, y0, v0, y1, v1 = (seg[:, k] for k in range(5))
    cols = [np.broadcast_to(t.fixed, (B, len(t.fixed)))]
    slope = np.where(v1 != v0, (y1 - y0) / np.where(v1 != v0, v1 - v0, 1.0), 0.0)
    if t.implication == "min":
        # where each segment meets each unit's clip level (own level; others' for max)
        levels = S if t.aggregation == "max" else None
        for u in range(S.shape[0]):
            if levels is None:
                mask = unit == u
                lv = S[u][:, None]
                y = y0[mask] + (lv - v0[mask]) * slope[mask]
                lo, hi = y0[mask], y1[mask]
            else:
                lv = S[u][:, None]
                y = y0 + (lv - v0) * slope
                lo, hi = y0, y1
            cols.append(np.where((y > lo) & (y < hi), y, t.lo))
    elif t.aggregation == "max":
        # s_a * line_a = s_b * line_b for segments of different units
        n = len(seg)
        ia, ib = np.triu_indices(n, 1)
        keep = unit[ia] != unit[ib]
        ia, ib = ia[keep], ib[keep]
        if len(ia):
            ka = np.where(y1[ia] > y0[ia], (v1[ia] - v0[ia]) / (y1[ia] - y0[ia]), 0.0)
            kb = np.where(y1[ib] > y0[ib], (v1[ib] - v0[ib]) / (y1[ib] - y0[ib]), 0.0)
            ca, cb = v0[ia] - ka * y0[ia], v0[ib] - kb * y0[ib]
            sa, sb = S[unit[ia].astype(int)].T, S[unit[ib].astype(int)].T
            den = sa * ka - sb * kb
            with np.errstate(all="ignore"):
                y = (sb * cb - sa * ca) / den
            ok = (den != 0) & (y > np.maximum(y0[ia], y0[ib])) & (y < np.minimum(y1[ia], y1[ib]))
            cols.append(np.where(ok, y, t.lo))
    return np.sort(np.concatenate(cols, axis=1), axis=1)


def _pieces(S, t: ExactTables):
    """Per row: interval ends a, b [B, K] and the linear pieces' end values f0, f1."""
    P = _row_breakpoints(S, t)
    a, b = P[:, :-1], P[:, 1:]
    h = b - a
    g1, g2 = a + GL[0] * h, a + GL[1] * h
    mu = _aggregate(S, t.shapes, t.implication, t.aggregation, np.concatenate([g1, g2], axis=1))
    k = a.shape[1]
    f1g, f2g = mu[:, :k], mu[:, k:]
    # the line through the two Gauss points, at the interval ends
    d = (f2g - f1g) / (GL[1] - GL[0])
    f0 = f1g - GL[0] * d
    f1 = f1g + (1 - GL[0]) * d
    return a, b, h, f0, f1


def _probor_centroid(S, t: ExactTables, out):
    """Between the row's breakpoints each clipped (or scaled) unit is linear, so their
    probabilistic OR is a polynomial of degree n_units: Gauss-Legendre with enough points
    integrates its area and moment exactly."""
    P = _row_breakpoints(S, t)
    a, h = P[:, :-1], P[:, 1:] - P[:, :-1]
    nodes, weights = np.polynomial.legendre.leggauss((len(t.shapes) + 3) // 2)  # degree 2n-1 >= units + 1
    Y = a[:, :, None] + h[:, :, None] * ((nodes + 1) / 2)
    B, K, n = Y.shape
    mu = _aggregate(S, t.shapes, t.implication, t.aggregation, Y.reshape(B, K * n)).reshape(B, K, n)
    c = (t.lo + t.hi) / 2
    total = (h * (mu @ (weights / 2))).sum(axis=1)
    moment = (h * ((mu * (Y - c)) @ (weights / 2))).sum(axis=1)
    fired = total > 0
    out[...] = np.where(fired, c + moment / np.where(fired, total, 1.0), t.no_fire)
    return out


def evaluate(S, t: ExactTables, out):
    if t.segments is None:
        return _smooth(S, t, out)
    if t.aggregation == "probor":
        return _probor_centroid(S, t, out)
    a, b, h, f0, f1 = _pieces(S, t)
    area = h * (f0 + f1) / 2
    total = area.sum(axis=1)
    fired = total > 0
    method = t.defuzzifier
    if method == "centroid":
        c = (t.lo + t.hi) / 2
        moment = (h * ((2 * (a - c) + (b - c)) * f0 + ((a - c) + 2 * (b - c)) * f1) / 6).sum(axis=1)
        value = c + moment / np.where(fired, total, 1.0)
    elif method == "bisector":
        value = pieces_bisector(ROWS, a, h, f0, f1, area, total)
    else:
        at = _aggregate(S, t.shapes, t.implication, t.aggregation, np.concatenate([a[:, :1], b], axis=1))
        f0, f1 = ends_on_the_set(ROWS, a, b, f0, f1, at)
        value = pieces_max_set(ROWS, a, b, f0, f1, method)
        fired = np.maximum(f0, f1).max(axis=1) > 0
    out[...] = np.where(fired, value, t.no_fire)
    return out


class NumpyRows(mfn.NumpyOps):
    """Row-wise operations on [B, K] arrays, for the defuzzifiers written once over ``xp``
    (torch: ``interpret_torch.TorchRows``)."""

    sqrt = staticmethod(np.sqrt)
    isfinite = staticmethod(np.isfinite)

    @staticmethod
    def rowsum(x):
        return x.sum(axis=1)

    @staticmethod
    def rowmax(x):
        return x.max(axis=1, keepdims=True)

    @staticmethod
    def rowmin(x):
        return x.min(axis=1, keepdims=True)

    @staticmethod
    def rowany(x):
        return x.any(axis=1)

    @staticmethod
    def cumsum(x):
        return np.cumsum(x, axis=1)

    @staticmethod
    def cat(xs):
        return np.concatenate(xs, axis=1)

    @staticmethod
    def first(mask):
        """Each row's first True (0 where none)."""
        return np.argmax(mask, axis=1)

    @staticmethod
    def pick(x, k):
        """x[row, k[row]] for each row."""
        return x[np.arange(x.shape[0]), k]


ROWS = NumpyRows()


def pieces_bisector(xp, a, h, f0, f1, area, total):
    """The y where the running area of the linear pieces (ends a, widths h, end values f0, f1,
    areas ``area``) reaches half the total, per row."""
    cum = xp.cumsum(area)
    half = total / 2
    k = xp.first(cum >= half[:, None])
    need = half - xp.where(k > 0, xp.pick(cum, k - 1), 0.0)
    a0, hh, y0, y1 = xp.pick(a, k), xp.pick(h, k), xp.pick(f0, k), xp.pick(f1, k)
    # solve y0 t + (y1 - y0) t^2 / (2 hh) = need for t in [0, hh]
    q = xp.where(hh > 0, (y1 - y0) / (2 * xp.safe(hh)), 0.0)
    den = y0 + xp.sqrt(xp.maximum(y0 * y0 + 4 * q * need, 0.0))
    t_quad = xp.where(den != 0, 2 * need / xp.safe(den), 0.0)
    t_lin = xp.where(y0 > 0, need / xp.safe(y0), 0.0)
    tt = xp.where(xp.abs(q) > 1e-300, t_quad, t_lin)
    return a0 + xp.where(xp.isfinite(tt), xp.minimum(xp.maximum(tt, 0.0), hh), 0.0)


LINE_ROUNDING = 16 * np.finfo(float).eps
"""How far a piece's line may miss the set at its ends, per unit of slope and of |y|: the Gauss
points, the ends and a clip point inside the piece are each rounded to y's precision."""


def ends_on_the_set(xp, a, b, f0, f1, at):
    """The pieces' end values that ``pieces_max_set`` reads: the set itself at a breakpoint
    (``at`` [B, K + 1], evaluated there) where the piece's line meets it within the line's
    rounding, the line's value (the piece's one-sided limit) where the set jumps. The line through
    a steep piece's Gauss points misses its ends by its slope times y's rounding (a rise of 1 over
    1e-5 near y = 2: 4e-11), more than the 1e-12 below the top that the top set allows: reaching
    past a clip level, it was the top, and the plateau beside it fell out of the top set."""
    g0, g1 = at[:, :-1], at[:, 1:]
    h = b - a
    slack = LINE_ROUNDING * xp.maximum(xp.abs(a), xp.abs(b)) * xp.abs(f1 - f0) / xp.safe(h)
    return xp.where(xp.abs(f0 - g0) <= slack, g0, f0), xp.where(xp.abs(f1 - g1) <= slack, g1, f1)


def pieces_max_set(xp, a, b, f0, f1, method):
    """mom / som / lom of where the linear pieces are at their top, as the tests' oracle
    (``tests/reference_evaluator.py``) defines it:
    within 1e-12 of it, each piece's part at or above that level by its ends and its crossing.
    ``f0``, ``f1``: the pieces' values at their ends (``ends_on_the_set``)."""
    top = xp.rowmax(xp.maximum(f0, f1))
    level = top - 1e-12 * xp.maximum(top, 1.0)
    in0, in1 = f0 >= level, f1 >= level
    part = in0 | in1
    rise = f1 - f0
    cross = a + xp.clip(xp.where(rise != 0, (level - f0) / xp.safe(rise), 0.0), 0.0, 1.0) * (b - a)
    lo, hi = xp.where(in0, a, cross), xp.where(in1, b, cross)
    if method == "mom":
        length = xp.where(part, hi - lo, 0.0)
        measure = xp.rowsum(length)
        by_measure = xp.rowsum(length * (lo + hi) / 2) / xp.safe(measure)
        points = xp.rowsum(xp.where(part, lo + hi, 0.0)) / xp.maximum(xp.rowsum(xp.where(part, 2.0, 0.0)), 1.0)
        return xp.where(measure > 0, by_measure, points)
    cand, valid = xp.cat([lo, hi]), xp.cat([part, part])
    smallest = method == "som"
    key = xp.where(valid, xp.abs(cand), np.inf if smallest else -np.inf)
    best = xp.rowmin(key) if smallest else xp.rowmax(key)
    # ties in |y|: the smaller y, as the toolbox's first index
    choice = xp.rowmin(xp.where(valid & (key == best), cand, np.inf))[:, 0]
    if smallest:
        return xp.where(xp.rowany(part & (lo <= 0) & (hi >= 0)), 0.0, choice)
    return choice


def adaptive(S, t: ExactTables):
    """Adaptive Simpson over a mesh shared by the chunk's rows: (area [B], first moment about the
    range's centre [B], the accepted intervals (a, b), and the set at each one's five points,
    [B, 5 n] per depth). The torch
    backend integrates on the same intervals, so the two agree to rounding."""
    B = S.shape[1]
    lo, hi = t.lo, t.hi
    c = (lo + hi) / 2
    # Start from a mesh that contains every term's parameters (and a few widths around a
    # centre), so no narrow feature can hide between the first samples.
    marks = {lo, hi}
    for shape in t.shapes:
        ps = [float(v) for v in shape.params()]
        marks.update(ps)
        if shape.type in ("gaussian", "bell"):
            centre, w = (ps[1], ps[0]) if shape.type == "gaussian" else (ps[2], ps[0])
            marks.update(centre + k * abs(w) for k in (-6, -3, -1, 1, 3, 6))
    edges = np.unique(np.concatenate([np.linspace(lo, hi, 129), [m for m in marks if lo <= m <= hi]]))
    a, b = edges[:-1], edges[1:]
    area = np.zeros(B)
    moment = np.zeros(B)
    mesh_f, done_a, done_b = [], [], []
    # each row's error relative to its set's height (at most its strengths' sum), so a rule fired
    # at 1e-9 gets its centroid as accurately as one fired at 1; capped at 1: no row is refined
    # less than an error absolute to the range asks
    height = np.minimum(S.sum(axis=0), 1.0)
    height = np.where(height > 0, height, 1.0)[:, None]
    for depth in range(MAX_DEPTH + 1):
        m = (a + b) / 2
        pts = np.concatenate([a, (a + m) / 2, m, (m + b) / 2, b])
        f = _aggregate(S, t.shapes, t.implication, t.aggregation, np.broadcast_to(pts, (B, len(pts))))
        n = len(a)
        fa, flm, fm, frm, fb = (f[:, k * n : (k + 1) * n] for k in range(5))
        h = b - a
        coarse = h / 6 * (fa + 4 * fm + fb)
        fine = h / 12 * (fa + 4 * flm + 2 * fm + 4 * frm + fb)
        ya, ylm, ym, yrm, yb = a - c, (a + m) / 2 - c, m - c, (m + b) / 2 - c, b - c
        coarse_m = h / 6 * (ya * fa + 4 * ym * fm + yb * fb)
        fine_m = h / 12 * (ya * fa + 4 * ylm * flm + 2 * ym * fm + 4 * yrm * frm + yb * fb)
        err = (np.maximum(np.abs(fine - coarse), np.abs(fine_m - coarse_m)) / height).max(axis=0) / 15
        ok = (err <= SMOOTH_TOLERANCE * h) | (depth == MAX_DEPTH)
        area += (fine[:, ok] + (fine[:, ok] - coarse[:, ok]) / 15).sum(axis=1)
        moment += (fine_m[:, ok] + (fine_m[:, ok] - coarse_m[:, ok]) / 15).sum(axis=1)
        done_a.append(a[ok])
        done_b.append(b[ok])
        mesh_f.append(f.reshape(B, 5, n)[:, :, ok].transpose(0, 2, 1).reshape(B, -1))
        a, b = a[~ok], b[~ok]
        if a.size == 0:
            break
        mid = (a + b) / 2
        a, b = np.concatenate([a, mid]), np.concatenate([mid, b])
    return area, moment, (np.concatenate(done_a), np.concatenate(done_b)), mesh_f


def _smooth(S, t: ExactTables, out):
    c = (t.lo + t.hi) / 2
    area, moment, intervals, mesh_f = adaptive(S, t)
    method = t.defuzzifier
    if method == "centroid":
        fired = area > 0
        value = c + moment / np.where(fired, area, 1.0)
    elif method == "bisector":
        value, _, _ = mesh_bisector(*sorted_mesh(intervals, mesh_f))
        fired = area > 0
    else:
        value, fired = mesh_max_set(S, t, *sorted_mesh(intervals, mesh_f))
    out[...] = np.where(fired, value, t.no_fire)
    return out


def sorted_mesh(intervals, mesh_f):
    """The accepted intervals in order: left ends a [K], widths h [K], and the set at each one's
    five equally spaced points f [B, K, 5]."""
    a, b = intervals
    order = np.argsort(a, kind="stable")
    f = np.concatenate(mesh_f, axis=1).reshape(mesh_f[0].shape[0], len(a), 5)
    return a[order], (b - a)[order], f[:, order]


# The quartic through an interval's five points, integrated from its left end to a fraction t of
# it: sum_j f_j * sum_m QUARTIC[m, j] t^(m+1) / (m+1), in units of the interval's width. At t = 1
# it is Boole's rule, the adaptive mesh's area, so the running area is continuous.
QUARTIC = np.linalg.inv(np.vander(np.linspace(0.0, 1.0, 5), 5, increasing=True))
BOOLE = np.array([7.0, 32.0, 12.0, 32.0, 7.0]) / 90


def quartic_area(coef, t):
    """Integral over [0, t] of the quartic with coefficients coef [..., 5] (increasing powers)."""
    return sum(coef[..., m] * t ** (m + 1) / (m + 1) for m in range(5))


def mesh_bisector(a, h, f):
    """Where the running area reaches half the total, per row: the interval where it does
    (Boole's areas) and, inside it, the root of its quartic's running area by bisection.
    Returns (value [B], interval index k [B], fraction t [B])."""
    areas = h * (f @ BOOLE)
    cum = np.cumsum(areas, axis=1)
    half = cum[:, -1] / 2
    k = np.argmax(cum >= half[:, None], axis=1)
    rows = np.arange(f.shape[0])
    need = (half - np.where(k > 0, cum[rows, np.maximum(k - 1, 0)], 0.0)) / h[k]
    coef = f[rows, k] @ QUARTIC.T
    left, right = np.zeros_like(need), np.ones_like(need)
    for _ in range(60):  # 2^-60 of an interval: below rounding
        mid = (left + right) / 2
        below = quartic_area(coef, mid) < need
        left, right = np.where(below, mid, left), np.where(below, right, mid)
    frac = (left + right) / 2
    return a[k] + frac * h[k], k, frac


def mesh_max_set(S, t: ExactTables, a, h, f):
    """mom, som or lom of where the set is at its top, as the tests' oracle defines it: the top
    (the best mesh point, refined by golden section between its neighbours), the level 1e-12
    below it, and the edges of each run of points at that level found by bisection, so plateaus
    count by their length and their edges are exact, whatever the mesh spacing. Returns
    (value [B], fired [B])."""
    B = S.shape[1]
    # each point once: an interval's left end is the previous one's right end
    xs = np.concatenate([a[:1], (a[:, None] + h[:, None] * np.linspace(0.25, 1.0, 4)).reshape(-1)])
    fs = np.concatenate([f[:, 0, :1], f[:, :, 1:].reshape(B, -1)], axis=1)
    mu = lambda rows, y: _aggregate(S[:, rows], t.shapes, t.implication, t.aggregation, y[:, None])[:, 0]  # noqa: E731
    rows = np.arange(B)
    k = np.argmax(fs, axis=1)
    lo, hi = xs[np.maximum(k - 1, 0)], xs[np.minimum(k + 1, len(xs) - 1)]
    x1, x2 = hi - (hi - lo) * GOLDEN, lo + (hi - lo) * GOLDEN
    f1, f2 = mu(rows, x1), mu(rows, x2)
    for _ in range(64):  # 0.618^64 of a bracket two mesh points wide: 1e-13 of it
        right = f1 >= f2  # the maximum is in [lo, x2]
        lo, hi = np.where(right, lo, x1), np.where(right, x2, hi)
        x1, x2 = np.where(right, hi - (hi - lo) * GOLDEN, x2), np.where(right, x1, lo + (hi - lo) * GOLDEN)
        fx = mu(rows, np.where(right, x1, x2))
        f1, f2 = np.where(right, fx, f2), np.where(right, f1, fx)
    peak = np.where(f1 >= f2, x1, x2)
    fpeak = np.maximum(f1, f2)
    top = np.maximum(fpeak, fs.max(axis=1))
    level = top - 1e-12 * np.maximum(top, 1.0)
    inside = fs >= level[:, None]
    P = len(xs)
    starts = inside & ~np.concatenate([np.zeros((B, 1), bool), inside[:, :-1]], axis=1)
    ends = inside & ~np.concatenate([inside[:, 1:], np.zeros((B, 1), bool)], axis=1)
    r0, j0 = np.nonzero(starts)
    r1, j1 = np.nonzero(ends)  # the same rows in the same order: one end per start
    left = _edge(mu, level, r0, xs[np.maximum(j0 - 1, 0)], xs[j0])
    right = _edge(mu, level, r1, xs[np.minimum(j1 + 1, P - 1)], xs[j1])
    # a peak between two points below the level is a run of its own
    at = np.clip(np.searchsorted(xs, peak), 1, P - 1)
    alone = np.nonzero((fpeak >= level) & ~inside[rows, at - 1] & ~inside[rows, at])[0]
    if alone.size:
        p = peak[alone]
        r0, r1 = np.concatenate([r0, alone]), np.concatenate([r1, alone])
        left = np.concatenate([left, _edge(mu, level, alone, xs[at[alone] - 1], p)])
        right = np.concatenate([right, _edge(mu, level, alone, xs[at[alone]], p)])
    length = right - left
    if t.defuzzifier == "mom":
        measure = np.bincount(r0, length, B)
        by_measure = np.bincount(r0, length * (left + right) / 2, B) / np.where(measure > 0, measure, 1.0)
        points = np.bincount(r0, (left + right) / 2, B) / np.maximum(np.bincount(r0, None, B), 1)
        value = np.where(measure > 0, by_measure, points)
    else:
        cand, owner = np.concatenate([left, right]), np.concatenate([r0, r1])
        key = np.abs(cand)
        best = np.full(B, np.inf if t.defuzzifier == "som" else -np.inf)
        (np.minimum if t.defuzzifier == "som" else np.maximum).at(best, owner, key)
        value = np.full(B, np.inf)
        np.minimum.at(value, owner, np.where(key == best[owner], cand, np.inf))  # ties: the smaller y
        if t.defuzzifier == "som":
            value = np.where(np.bincount(r0, (left <= 0) & (right >= 0), B) > 0, 0.0, value)
    return value, top > 0


GOLDEN = (np.sqrt(5.0) - 1) / 2


def _edge(mu, level, rows, outside, inside):
    """Where the set falls to ``level`` between a point below it and one at it (rows' own levels)."""
    lv = level[rows]
    outside = np.where(mu(rows, outside) >= lv, inside, outside)  # the run reaches the mesh's end
    for _ in range(52):  # 2^-52 of a mesh interval (at most 1/128 of the range): rounding
        mid = (outside + inside) / 2
        up = mu(rows, mid) >= lv
        inside, outside = np.where(up, mid, inside), np.where(up, outside, mid)
    return inside
