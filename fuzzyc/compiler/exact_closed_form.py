"""Exact mode's closed forms of the centroid (the lowered form's ``bands``).

Min implication with max aggregation over piecewise-linear terms: ``max`` over terms is an
inclusion-exclusion sum of ``min`` over the term subsets that overlap (are nonzero together
somewhere), and for one subset with polyline ``v`` (the min of its members),

    G(s) = integral of w(y) * min(s, v(y)) dy = integral_0^s W(lambda) dlambda,

where ``W(lambda)`` (the measure of ``{v > lambda}``, weighted by 1 or y) is linear or quadratic
in ``lambda`` between consecutive vertex heights of ``v``. So ``G`` is a sum of polynomial
*bands*: ``sum_i Q_i(clip(s - h_i, 0, h_{i+1} - h_i))``, cubic at most, and the whole centroid
is one matrix product over ``[u, u^2, u^3]``. Prod implication with sum aggregation is linear in
the term strengths (one band per term, any shape; a smooth one's area on ``exact_per_row``'s
adaptive mesh, to ``SMOOTH_TOLERANCE`` of the range). Everything else: ``exact_per_row``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fuzzyc.compiler import exact_per_row as per_row
from fuzzyc.compiler import membership_array as mfn
from fuzzyc.compiler.exact_per_row import ROWS

SMOOTH_TOLERANCE = 1e-12
FLAT = 1e-12  # membership slopes below this count as flat steps
MAX_SUBSETS = 64
"""Past this many overlapping subsets a closed form is not worth it (it grows as 2^overlap)."""


@dataclass(frozen=True)
class Bands:
    """One output's fields of ``lowered``'s closed form: the subsets of size >= 2 after the units,
    each ``min(s[pair_left], s[pair_right])``; ``u = clip(s[subset] - h0, 0, width)`` per band;
    ``[moment, area] = sum over bands of coef[band] @ [u, u^2, u^3]``. Moments are about
    ``center`` (the middle of the output range) to keep precision."""

    pair_left: list[int]
    pair_right: list[int]
    subset: list[int]
    h0: list[float]
    width: list[float]
    coef: list  # [n_bands, 2 (moment, area), 3 (powers of u)]
    center: float


def _segments(shapes, lo, hi):
    """The polyline ``min`` of several piecewise-linear shapes, as (y0, v0, y1, v1) pieces
    without kinks inside: between consecutive vertices and crossings, each shape's segment there
    read at the piece's ends."""
    seg = per_row.segments(ROWS, [s.type for s in shapes], [s.params() for s in shapes], lo, hi)
    cuts = np.unique(per_row.breakpoints(ROWS, np.ones((1, len(shapes))), seg, lo, hi, False, True))
    y0, y1 = cuts[:-1], cuts[1:]
    mid = (y0 + y1)[:, None] / 2
    under = (seg.x0 <= mid) & (mid <= seg.x1)  # [piece, segment]: one segment of each shape

    def at(y):
        line = seg.y0 + (seg.y1 - seg.y0) * (y[:, None] - seg.x0) / (seg.x1 - seg.x0)
        return np.maximum(np.where(under, line, np.inf).min(axis=1), 0.0)

    return list(zip(y0.tolist(), at(y0).tolist(), y1.tolist(), at(y1).tolist()))


def _bands_of(segments, center):
    """Polynomial bands of G(s) for one polyline given as kink-free segments."""
    heights = sorted({0.0} | {v for s in segments for v in (s[1], s[3])})
    rows = []
    for h, top in zip(heights[:-1], heights[1:]):
        l0 = l1 = m0 = m1 = m2 = 0.0
        for y0, v0, y1, v1 in segments:
            y0, y1 = y0 - center, y1 - center
            if min(v0, v1) >= top:
                l0 += y1 - y0
                m0 += (y1 * y1 - y0 * y0) / 2
            elif max(v0, v1) <= h or abs(v1 - v0) <= FLAT:
                # A near-flat piece is a step: its slope terms would overflow (r*r) and the
                # band it spans is at most FLAT high, so the centroid moves by < FLAT * width.
                continue
            else:  # {v > lambda} runs from where the piece crosses lambda to its high end
                r = (y1 - y0) / (v1 - v0)
                cross = y0 + (h - v0) * r
                a, b = (cross, y1) if v1 > v0 else (y0, cross)
                l0 += b - a
                l1 -= abs(r)
                m0 += (b * b - a * a) / 2
                m1 -= cross * abs(r)
                m2 -= abs(r) * r / 2
        rows.append((h, top - h, (l0, l1 / 2, 0.0), (m0, m1 / 2, m2 / 3)))
    return rows


def min_max_bands(units_shapes, lo: float, hi: float) -> Bands | None:
    """Bands for min implication + max aggregation over polyline terms; None if not applicable."""
    if not all(s.type in mfn.PIECEWISE_LINEAR for s in units_shapes):
        return None
    center = (lo + hi) / 2

    def overlap(units):  # the polyline min of the subset, where it has area (singletons always)
        segs = _segments([units_shapes[u] for u in units], lo, hi)
        return segs if len(units) == 1 or any(max(v0, v1) > 0 for _, v0, _, v1 in segs) else None

    found = _overlapping_subsets(len(units_shapes), overlap)
    if found is None:
        return None
    pairs = [units for units, _ in found if len(units) > 1]
    subset_index = {units: i for i, (units, _) in enumerate(found)}  # a singleton (u,) is u
    sub, h0, width, coef = [], [], [], []
    for units, segs in found:
        sign = 1.0 if len(units) % 2 else -1.0  # inclusion-exclusion
        for h, w, a, m in _bands_of(segs, center):
            sub.append(subset_index[units])
            h0.append(h)
            width.append(w)
            coef.append([[sign * c for c in m], [sign * c for c in a]])
    return Bands([subset_index[s[:-1]] for s in pairs], [s[-1] for s in pairs], sub, h0, width, coef, center)


def linear_bands(units_shapes, lo: float, hi: float) -> Bands:
    """Prod implication with sum aggregation: area and moment are linear in each strength."""
    center, n = (lo + hi) / 2, len(units_shapes)
    coef = [[[m, 0.0, 0.0], [a, 0.0, 0.0]] for a, m in (integrals(s, lo, hi, center) for s in units_shapes)]
    return Bands([], [], list(range(n)), [0.0] * n, [np.inf] * n, coef, center)


def integrals(shape, lo, hi, center):
    """(area, moment about center) of a membership over [lo, hi]."""
    if shape.type in mfn.PIECEWISE_LINEAR:
        y0, v0, y1, v1 = np.array(_segments([shape], lo, hi)).T
        h, x0, x1 = y1 - y0, y0 - center, y1 - center
        return float(np.sum(h * (v0 + v1) / 2)), float(np.sum(h * ((2 * x0 + x1) * v0 + (x0 + 2 * x1) * v1) / 6))
    if shape.type == "singleton":
        return 0.0, 0.0
    one = per_row.ExactTables((shape,), "prod", "sum", "centroid", lo, hi, 0.0, None)
    mesh = per_row.adaptive(np.ones((1, 1)), one, SMOOTH_TOLERANCE)
    pieces, moment = per_row.mesh_integrals(ROWS, *mesh, center)
    return float(pieces.sum()), float(moment[0])


def _overlapping_subsets(n: int, overlap):
    """``[(subset, overlap(subset)), ...]`` over subsets of ``range(n)`` where ``overlap`` is not
    None, grown one member at a time (a subset overlaps only where each of its parts does), by
    size, then in order of their parents; None past ``MAX_SUBSETS``."""
    level = [((u,), v) for u in range(n) if (v := overlap((u,))) is not None]
    found = list(level)
    while level:
        grown = []
        for units, _ in level:
            for extra in range(units[-1] + 1, n):
                key = units + (extra,)
                v = overlap(key)
                if v is not None:
                    grown.append((key, v))
        found.extend(grown)
        if len(found) > MAX_SUBSETS:
            return None
        level = grown
    return found
