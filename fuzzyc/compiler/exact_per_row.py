"""Exact mode, general case: the aggregated set integrated row by row, vectorised over rows, written
once over the array namespace ``xp`` (``ROWS`` here, ``interpret_torch.TorchOps`` for torch,
which keeps the gradients) with the set itself given as a function ``set_at(Y [B, n]) -> [B, n]``.

Piecewise-linear terms with max or sum aggregation: the aggregated set is linear between its
breakpoints (``breakpoints``: the terms' vertices, where a segment meets a clip level (min) and
where two units' segments cross (max)). Between consecutive breakpoints 2-point Gauss-Legendre is
exact for the area and the first moment, and the endpoint values follow by linear extrapolation,
so centroid, bisector, mom, som and lom are all exact up to rounding. With probabilistic OR
(centroid only) the set is a polynomial of degree n_units there, integrated by Gauss-Legendre.

Other shapes, or probabilistic OR with another defuzzifier: adaptive Simpson on a mesh shared by
the rows of a chunk (``adaptive``, numpy), refined until every interval's error estimate is within
``SMOOTH_TOLERANCE`` times its share of the range and the row's height (its strengths' sum, at
most 1), so a centroid's error does not grow as the rules fire more weakly; the centroid and the
bisector by Boole's rule on it (the bisector inside its interval by the quartic Boole's rule
integrates); mom, som and lom take the top from the mesh refined by golden section and the top's
edges by bisection on the set itself, so neither depends on the mesh's spacing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from fuzzyc.compiler import membership_array as mfn
from fuzzyc.compiler.plan import Plan

SMOOTH_TOLERANCE = 1e-11
MAX_DEPTH = 30
GL = (0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0))
MAX_SET = ("mom", "som", "lom")


class Segments(NamedTuple):
    """Every unit's polyline as segments (index arrays and values of ``xp``)."""

    unit: object  # [n] the segment's unit
    x0: object  # [n] its ends (x0, y0), (x1, y1)
    y0: object
    x1: object
    y1: object
    vertices: object  # the range's ends and the units' vertices
    ia: object  # pairs of segments of different units that overlap
    ib: object


@dataclass(frozen=True)
class ExactTables:
    shapes: tuple
    implication: str
    aggregation: str
    defuzzifier: str
    lo: float
    hi: float
    no_fire: float
    segments: Segments | None  # None: not piecewise linear, integrated on the mesh


def segments(xp, shape_types, params, lo: float, hi: float) -> Segments:
    """The units' polylines from their shapes' parameters (numbers, or tensors), as the segments
    that are not vertical and reach into the range: beyond its first and last vertex a shape keeps
    that vertex's value. Which segments and pairs count is read off the values: a segment or
    pair left out has no breakpoint inside, so no gradient either."""
    seg, ends = [], {lo: lo, hi: hi}
    for u, (kind, p) in enumerate(zip(shape_types, params)):
        vs, at = mfn.vertices(kind, p), [x for x, _ in mfn.vertices(kind, xp.values(p))]
        xs = [xp.minimum(vs[0][0], lo - 1.0), *(x for x, _ in vs), xp.maximum(vs[-1][0], hi + 1.0)]
        ys = [vs[0][1], *(y for _, y in vs), vs[-1][1]]
        at = [min(at[0], lo - 1.0), *at, max(at[-1], hi + 1.0)]
        ends.update(zip(at[1:-1], xs[1:-1]))  # each vertex once: a repeated one costs a piece per row
        keep = [i for i in range(len(xs) - 1) if at[i] < min(at[i + 1], hi) and at[i + 1] > lo]
        seg += [(u, xs[i], ys[i], xs[i + 1], ys[i + 1], at[i], at[i + 1]) for i in keep]
    unit, x0, x1 = (np.array([s[k] for s in seg]) for k in (0, 5, 6))
    ia, ib = np.triu_indices(len(seg), 1)
    keep = (unit[ia] != unit[ib]) & (np.maximum(x0[ia], x0[ib]) < np.minimum(x1[ia], x1[ib]))  # pairs that may cross
    columns = (xp.vector([s[k] for s in seg]) for k in range(1, 5))
    return Segments(xp.index(unit), *columns, xp.vector(list(ends.values())), xp.index(ia[keep]), xp.index(ib[keep]))


def tables(plan: Plan) -> dict:
    result = {}
    for out in plan.fuzzy_outputs if plan.system == "mamdani" else ():
        shapes = tuple(out.terms[t].shape for t, _ in out.units)
        pl = bool(shapes) and all(s.type in mfn.PIECEWISE_LINEAR for s in shapes)
        if pl and (plan.aggregation in ("max", "sum") or plan.defuzzifier == "centroid"):
            segs = segments(ROWS, [s.type for s in shapes], [s.params() for s in shapes], out.lo, out.hi)
        else:
            segs = None
        result[out.index] = ExactTables(
            shapes, plan.implication, plan.aggregation, plan.defuzzifier, out.lo, out.hi, out.no_fire, segs
        )
    return result


def breakpoints(xp, S, seg: Segments, lo: float, hi: float, clip: bool, max_aggregation: bool):
    """[B, P] sorted breakpoints of the aggregated polyline for rows of unit strengths S [B, U],
    ``clip`` under min implication (else prod), ``max_aggregation`` under max."""
    B = S.shape[0]
    cand = [xp.rows(seg.vertices, B)]
    xlo, xhi = xp.minimum(seg.x0, seg.x1), xp.maximum(seg.x0, seg.x1)
    dy = seg.y1 - seg.y0
    if clip:
        # where each segment meets a clip level: every unit's (max) or its own (sum, probor)
        inv = (seg.x1 - seg.x0) / xp.safe(dy)
        level = S[:, None, :] if max_aggregation else S[:, seg.unit][:, :, None]  # [B, n_seg, U or 1]
        y = seg.x0[:, None] + (level - seg.y0[:, None]) * inv[:, None]
        ok = (dy != 0)[:, None] & (y > xlo[:, None]) & (y < xhi[:, None])
        cand.append(xp.where(ok, y, lo).reshape(B, -1))
    if max_aggregation and len(seg.ia):
        # where two units' segments cross: scaled by their strengths (prod), or as they are (min)
        ia, ib = seg.ia, seg.ib
        k = dy / xp.safe(seg.x1 - seg.x0)
        ka, kb = k[ia], k[ib]
        ca, cb = seg.y0[ia] - ka * seg.x0[ia], seg.y0[ib] - kb * seg.x0[ib]
        sa, sb = (1.0, 1.0) if clip else (S[:, seg.unit[ia]], S[:, seg.unit[ib]])
        den = sa * ka - sb * kb
        y = (sb * cb - sa * ca) / xp.safe(den)
        ok = (den != 0) & (y > xp.maximum(xlo[ia], xlo[ib])) & (y < xp.minimum(xhi[ia], xhi[ib]))
        cand.append(xp.rows(y[ok], B) if clip else xp.where(ok, y, lo))  # unscaled: the crossings that exist
    return xp.sort(xp.clip(xp.cat(cand), lo, hi))


def centre(xp, moment, area, c):
    """(c + moment / area, area > 0): the division never sees a zero area, so a gradient stays finite."""
    fired = area > 0
    return c + moment / xp.where(fired, area, 1.0), fired


def pieces_value(xp, set_at, P, t: ExactTables):
    """(value [B], fired [B]) of the set ``set_at`` evaluates, linear between the rows'
    breakpoints P [B, K + 1] (a polynomial there under probabilistic OR)."""
    a, b = P[:, :-1], P[:, 1:]
    h = b - a
    B, K = a.shape
    c = (t.lo + t.hi) / 2
    if t.aggregation == "probor":
        # each clipped (or scaled) unit is linear between breakpoints, their probabilistic OR a
        # polynomial of degree n_units: Gauss-Legendre of degree 2n - 1 >= units + 1 is exact
        nodes, weights = np.polynomial.legendre.leggauss((len(t.shapes) + 3) // 2)
        Y = a[:, :, None] + h[:, :, None] * xp.array((nodes + 1) / 2)
        mu = set_at(Y.reshape(B, -1)).reshape(B, K, -1)
        w = xp.array(weights / 2)
        return centre(xp, xp.rowsum(h * ((mu * (Y - c)) @ w)), xp.rowsum(h * (mu @ w)), c)
    mu = set_at(xp.cat([a + GL[0] * h, a + GL[1] * h]))
    # the line through the two Gauss points, at the interval ends
    d = (mu[:, K:] - mu[:, :K]) / (GL[1] - GL[0])
    f0, f1 = mu[:, :K] - GL[0] * d, mu[:, :K] + (1 - GL[0]) * d
    area = h * (f0 + f1) / 2
    total = xp.rowsum(area)
    if t.defuzzifier == "centroid":
        moment = xp.rowsum(h * ((2 * (a - c) + (b - c)) * f0 + ((a - c) + 2 * (b - c)) * f1) / 6)
        return centre(xp, moment, total, c)
    if t.defuzzifier == "bisector":
        return pieces_bisector(xp, a, h, f0, f1, area, total), total > 0
    f0, f1 = ends_on_the_set(xp, a, b, f0, f1, set_at(P))
    return pieces_max_set(xp, a, b, f0, f1, t.defuzzifier), xp.rowmax(xp.maximum(f0, f1))[:, 0] > 0


def aggregate(xp, S, mus, prod: bool, aggregation: str):
    """The aggregated set [B, P] from unit strengths S [B, U] and each unit's membership at the
    points (``mus``, [B or 1, P] each), folded unit by unit: under probabilistic OR, 1 - prod(1 - v)
    would lose all of a strength below 1e-16 (and most of one at 1e-12) to rounding in 1 - v."""
    acc = None
    for u, m in enumerate(mus):
        s = S[:, u : u + 1]
        v = s * m if prod else xp.minimum(s, m)
        if acc is None:
            acc = v
        elif aggregation == "max":
            acc = xp.maximum(acc, v)
        elif aggregation == "sum":
            acc = acc + v
        else:
            acc = acc + v - acc * v
    return acc


def _set_at(S, t: ExactTables):
    """The aggregated set of rows S [B, U] as a function of points Y [B, P] (numpy)."""
    prod = t.implication == "prod"
    return lambda Y: aggregate(ROWS, S, (mfn.evaluate(s, Y) for s in t.shapes), prod, t.aggregation)


def evaluate(tables: dict, o: int, S, out):
    """Output ``o``'s values into ``out`` [B] from its unit strengths S [n_units, B] (``tables(plan)``)."""
    S, t = S.T, tables[o]
    if t.segments is None:
        a, h, f = adaptive(S, t)
        value, fired = mesh_max_set(S, t, a, h, f) if t.defuzzifier in MAX_SET else mesh_value(ROWS, a, h, f, t)
    else:
        P = breakpoints(ROWS, S, t.segments, t.lo, t.hi, t.implication == "min", t.aggregation == "max")
        value, fired = pieces_value(ROWS, _set_at(S, t), P, t)
    out[...] = np.where(fired, value, t.no_fire)
    return out


class NumpyRows(mfn.NumpyOps):
    """Row-wise operations on [B, K] arrays, for the code written once over ``xp``
    (torch: ``interpret_torch.TorchOps``)."""

    sqrt, isfinite = staticmethod(np.sqrt), staticmethod(np.isfinite)
    rowsum = staticmethod(lambda x: x.sum(axis=1))
    rowmax = staticmethod(lambda x: x.max(axis=1, keepdims=True))
    rowmin = staticmethod(lambda x: x.min(axis=1, keepdims=True))
    rowany = staticmethod(lambda x: x.any(axis=1))
    cumsum = staticmethod(lambda x: np.cumsum(x, axis=1))
    cat = staticmethod(lambda xs: np.concatenate(xs, axis=1))
    sort = staticmethod(lambda x: np.sort(x, axis=1))
    rows = staticmethod(lambda v, B: np.broadcast_to(v, (B, len(v))))  # a vector [n] as B equal rows
    first = staticmethod(lambda mask: np.argmax(mask, axis=1))  # each row's first True (0 where none)
    pick = staticmethod(lambda x, k: x[np.arange(x.shape[0]), k])  # x[row, k[row]] for each row
    vector = array = staticmethod(lambda values: np.array(values, dtype=float))
    index = staticmethod(lambda values: np.asarray(values, dtype=np.intp))
    values = staticmethod(lambda p: [float(v) for v in p])
    detach = numpy = staticmethod(np.asarray)  # numpy values have no gradient to leave behind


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


def adaptive(S, t: ExactTables, tolerance: float = SMOOTH_TOLERANCE):
    """Adaptive Simpson over a mesh shared by the rows S [B, U]: the accepted intervals in order,
    left ends a [K] and widths h [K], and the set at each one's five equally spaced points f
    [B, K, 5]. The torch backend integrates on the same intervals, so the two agree to rounding."""
    B = S.shape[0]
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
    mesh_f, done_a, done_b = [], [], []
    # each row's error relative to its set's height (at most its strengths' sum), so a rule fired
    # at 1e-9 gets its centroid as accurately as one fired at 1; capped at 1: no row is refined
    # less than an error absolute to the range asks
    height = np.minimum(S.sum(axis=1), 1.0)
    height = np.where(height > 0, height, 1.0)[:, None]
    for depth in range(MAX_DEPTH + 1):
        m = (a + b) / 2
        pts = np.concatenate([a, (a + m) / 2, m, (m + b) / 2, b])
        f = _set_at(S, t)(np.broadcast_to(pts, (B, len(pts))))
        n = len(a)
        fa, flm, fm, frm, fb = (f[:, k * n : (k + 1) * n] for k in range(5))
        h = b - a
        # Simpson on the interval and on its halves, for the area and the moment about c
        coarse = h / 6 * (fa + 4 * fm + fb)
        fine = h / 12 * (fa + 4 * flm + 2 * fm + 4 * frm + fb)
        ya, ylm, ym, yrm, yb = a - c, (a + m) / 2 - c, m - c, (m + b) / 2 - c, b - c
        coarse_m = h / 6 * (ya * fa + 4 * ym * fm + yb * fb)
        fine_m = h / 12 * (ya * fa + 4 * ylm * flm + 2 * ym * fm + 4 * yrm * frm + yb * fb)
        err = (np.maximum(np.abs(fine - coarse), np.abs(fine_m - coarse_m)) / height).max(axis=0) / 15
        ok = (err <= tolerance * h) | (depth == MAX_DEPTH)
        done_a.append(a[ok])
        done_b.append(b[ok])
        mesh_f.append(f.reshape(B, 5, n)[:, :, ok].transpose(0, 2, 1))
        a, b = a[~ok], b[~ok]
        if a.size == 0:
            break
        mid = (a + b) / 2
        a, b = np.concatenate([a, mid]), np.concatenate([mid, b])
    a, b = np.concatenate(done_a), np.concatenate(done_b)
    order = np.argsort(a, kind="stable")
    return a[order], (b - a)[order], np.concatenate(mesh_f, axis=1)[:, order]


FIVE = np.linspace(0.0, 1.0, 5)
BOOLE = np.array([7.0, 32.0, 12.0, 32.0, 7.0]) / 90
# The quartic through an interval's five points, integrated from its left end to a fraction t of
# it: sum_j f_j * sum_m QUARTIC[m, j] t^(m+1) / (m+1), in units of the interval's width. At t = 1
# it is Boole's rule, the adaptive mesh's area, so the running area is continuous.
QUARTIC = np.linalg.inv(np.vander(FIVE, 5, increasing=True))


def mesh_integrals(xp, a, h, f, c):
    """Boole's rule on the mesh (a, h [K], the set at each interval's five points f [B, K, 5]):
    each interval's area [B, K], and the first moment about ``c`` [B]."""
    boole = xp.array(BOOLE)
    moment = xp.rowsum(h * ((f * (a[:, None] + h[:, None] * xp.array(FIVE) - c)) @ boole))
    return h * (f @ boole), moment


def mesh_value(xp, a, h, f, t: ExactTables):
    """(value [B], fired [B]): the centroid or the bisector of the set on the mesh."""
    c = (t.lo + t.hi) / 2
    pieces, moment = mesh_integrals(xp, a, h, f, c)
    area = xp.rowsum(pieces)
    if t.defuzzifier == "centroid":
        return centre(xp, moment, area, c)
    return mesh_bisector(xp, a, h, f, pieces, area), area > 0


def quartic_area(coef, t):
    """Integral over [0, t] of the quartic with coefficients coef [..., 5] (increasing powers)."""
    return sum(coef[..., m] * t ** (m + 1) / (m + 1) for m in range(5))


def mesh_bisector(xp, a, h, f, pieces, area):
    """Where the running area reaches half the total, per row: the interval where it does
    (Boole's areas ``pieces``) and, inside it, the root of its quartic's running area, found by
    bisection on the values (numpy); one Newton step on them carries the gradient (the implicit
    derivative of "the running area is half the total"), the step itself at rounding level."""
    hv, fv = xp.numpy(h), xp.numpy(f)
    cum = np.cumsum(xp.numpy(pieces), axis=1)
    half = cum[:, -1] / 2
    k = np.argmax(cum >= half[:, None], axis=1)
    rows = np.arange(fv.shape[0])
    need = (half - np.where(k > 0, cum[rows, np.maximum(k - 1, 0)], 0.0)) / hv[k]
    coef = fv[rows, k] @ QUARTIC.T
    left, right = np.zeros_like(need), np.ones_like(need)
    for _ in range(60):  # 2^-60 of an interval: below rounding
        mid = (left + right) / 2
        below = quartic_area(coef, mid) < need
        left, right = np.where(below, mid, left), np.where(below, right, mid)
    frac = xp.array((left + right) / 2)
    k, rows = xp.index(k), xp.index(rows)
    coef = f[rows, k] @ xp.array(QUARTIC.T)  # [B, 5]
    reached = xp.where(k > 0, xp.pick(xp.cumsum(pieces), k - 1), 0.0) + h[k] * quartic_area(coef, frac)
    density = xp.detach(sum(coef[:, m] * frac**m for m in range(5)))
    step = (area / 2 - reached) / xp.where(density > 0, density, 1.0)
    return a[k] + frac * h[k] + xp.where(density > 0, step, 0.0)


def mesh_max_set(S, t: ExactTables, a, h, f):
    """mom, som or lom of where the set is at its top, as the tests' oracle defines it: the top
    (the best mesh point, refined by golden section between its neighbours), the level 1e-12
    below it, and the edges of each run of points at that level found by bisection, so plateaus
    count by their length and their edges are exact, whatever the mesh spacing. Returns
    (value [B], fired [B])."""
    B = S.shape[0]
    # each point once: an interval's left end is the previous one's right end
    xs = np.concatenate([a[:1], (a[:, None] + h[:, None] * FIVE[1:]).reshape(-1)])
    fs = np.concatenate([f[:, 0, :1], f[:, :, 1:].reshape(B, -1)], axis=1)
    mu = lambda rows, y: _set_at(S[rows], t)(y[:, None])[:, 0]  # noqa: E731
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
