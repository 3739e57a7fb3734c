"""The fused loop itself (numba): see ``fused``. Importing this module imports numba."""

from __future__ import annotations

import math

import numba
import numpy as np

# error_model="numpy": a float division by zero gives inf/NaN as numpy does, never an exception
# (the shapes branch on their parameters so that none happens in range anyway).
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")


@_jit
def _sigmoid(x, a, c):
    if a == 0.0:
        return 0.5
    z = -a * (x - c)
    if z > 709.0:
        return 0.0
    return 1.0 / (1.0 + math.exp(min(z, 709.0)))


@_jit
def _s(x, a, b):
    if a >= b:
        return 1.0 if x >= (a + b) / 2 else 0.0
    mid = (a + b) / 2
    if b <= x:
        return 1.0
    if mid < x:
        return 1 - 2 * ((b - x) / (b - a)) ** 2
    if a < x:
        return 2 * ((x - a) / (b - a)) ** 2
    return 0.0


@_jit
def _z(x, a, b):
    if a >= b:
        return 1.0 if x <= (a + b) / 2 else 0.0
    mid = (a + b) / 2
    if b <= x:
        return 0.0
    if mid < x:
        return 2 * ((b - x) / (b - a)) ** 2
    if a < x:
        return 1 - 2 * ((x - a) / (b - a)) ** 2
    return 1.0


@_jit
def membership(shape, p, x):
    """Degree of shape ``shape`` (``fused.SHAPES`` index) with parameters ``p`` at ``x``, as
    ``membership_numpy`` computes it."""
    if shape == 0:  # triangle
        a, b, c = p[0], p[1], p[2]
        if a < b < c:
            return max(min((x - a) / (b - a), (c - x) / (c - b)), 0.0)
        if x == b:
            return 1.0
        if b != c and b < x < c:
            return (c - x) / (c - b)
        if a != b and a < x < b:
            return (x - a) / (b - a)
        return 0.0
    if shape == 1:  # trapezoid
        a, b, c, d = p[0], p[1], p[2], p[3]
        y1 = 1.0 if x >= b else 0.0
        if a != b and a <= x < b:
            y1 = (x - a) / (b - a)
        y2 = 1.0 if x <= c else 0.0
        if c != d and c < x <= d:
            y2 = (d - x) / (d - c)
        return min(y1, y2)
    if shape == 2:  # gaussian
        return math.exp(-((x - p[1]) ** 2) / (2 * p[0] ** 2))
    if shape == 3:  # gaussian2
        y1 = math.exp(-((min(x, p[1]) - p[1]) ** 2) / (2 * p[0] ** 2)) if x <= p[1] else 1.0
        y2 = math.exp(-((max(x, p[3]) - p[3]) ** 2) / (2 * p[2] ** 2)) if x >= p[3] else 1.0
        return y1 * y2
    if shape == 4:  # bell
        tmp = ((x - p[2]) / p[0]) ** 2
        return 1.0 / (1.0 + tmp ** p[1])
    if shape == 5:
        return _sigmoid(x, p[0], p[1])
    if shape == 6:
        return abs(_sigmoid(x, p[0], p[1]) - _sigmoid(x, p[2], p[3]))
    if shape == 7:
        return _sigmoid(x, p[0], p[1]) * _sigmoid(x, p[2], p[3])
    if shape == 8:
        return _s(x, p[0], p[1])
    if shape == 9:
        return _z(x, p[0], p[1])
    if shape == 10:
        return _s(x, p[0], p[1]) * _z(x, p[2], p[3])
    return 1.0 if x == p[0] else 0.0  # singleton


@_jit
def _defuzzify(kind, agg, grid, no_fire):
    S = agg.shape[0]
    if kind == 0:  # centroid
        num = 0.0
        den = 0.0
        for i in range(S):
            num += grid[i] * agg[i]
            den += agg[i]
        return num / den if den > 0.0 else no_fire
    if kind == 1:  # bisector: the first sample where the running area reaches half
        total = 0.0
        for i in range(S):
            total += agg[i]
        if not total > 0.0:
            return no_fire
        run = 0.0
        for i in range(S):
            run += agg[i]
            if run >= total / 2:
                return grid[i]
        return grid[S - 1]
    top = 0.0
    for i in range(S):
        top = max(top, agg[i])
    if not top > 0.0:
        return no_fire
    if kind == 2:  # mom
        total = 0.0
        count = 0
        for i in range(S):
            if agg[i] == top:
                total += grid[i]
                count += 1
        return total / count
    best = -1
    for i in range(S):  # som / lom: the first maximising sample of least / greatest |y|
        if agg[i] == top:
            if best < 0 or (kind == 3 and abs(grid[i]) < abs(grid[best])) or (kind == 4 and abs(grid[i]) > abs(grid[best])):
                best = i
    return grid[best]


BLOCK = 128
"""Rows per pass: each stage runs over a block of rows in its innermost loop, so the compiler
can use SIMD lanes across rows; the block's scratch (about 300 rows of doubles) stays in L1/L2."""


@_jit
def _memberships(shape, p, x, out, n):
    if shape == 0 and p[0] < p[1] < p[2]:
        a, b, c = p[0], p[1], p[2]
        for r in range(n):
            out[r] = max(min((x[r] - a) / (b - a), (c - x[r]) / (c - b)), 0.0)
        return
    for r in range(n):
        out[r] = membership(shape, p, x[r])


@_jit
def _centroid_min_max(strength, cover_unit, cover_mu, grid, num, den, n):
    """The toolbox's defaults (min implication, max aggregation, centroid) with at most two
    units per sample: each sample's aggregate stays in a register on its way into the sums."""
    for i in range(grid.shape[0]):
        yi = grid[i]
        s0, m0, s1, m1 = strength[cover_unit[i, 0]], cover_mu[i, 0], strength[cover_unit[i, 1]], cover_mu[i, 1]
        for r in range(n):
            t = max(min(s0[r], m0), min(s1[r], m1))
            num[r] += yi * t
            den[r] += t


@_jit
def evaluate(X, OUT, lo, hi, row_input, row_shape, row_params, atom_row, atom_power, atom_negated,
             node_op, node_a, node_b, codes, output_units, unit_members, member_root, member_weight,
             cover_unit, cover_mu, grid, no_fire):
    """X [n_inputs, B] raw inputs, clipped here to [lo, hi] per input (+-inf for none); OUT
    [n_outputs, B] written. Returns -1, or the first row with a NaN input (nothing else is then
    guaranteed about OUT: the caller raises)."""
    n_in, B = X.shape
    R = row_input.shape[0]
    A = atom_row.shape[0]
    M = node_op.shape[0]
    U = unit_members.shape[0] - 1
    S = grid.shape[1]
    D = cover_unit.shape[2]
    and_prod, or_probor, impl_prod, agg_kind, combine_add, defuzz = codes[0], codes[1], codes[2], codes[3], codes[4], codes[5]
    x = np.empty((n_in, BLOCK))
    mu = np.empty((R, BLOCK))
    W = np.empty((A + M, BLOCK))
    strength = np.zeros((U + 1, BLOCK))  # row U stays zero: the covers' padding
    agg = np.empty((S, BLOCK))
    spare = np.empty(BLOCK)
    num = np.empty(BLOCK)
    den = np.empty(BLOCK)
    one = np.empty(S)
    for start in range(0, B, BLOCK):
        n = min(BLOCK, B - start)
        for k in range(n_in):
            for r in range(n):
                v = X[k, start + r]
                if v != v:
                    return start + r
                x[k, r] = min(max(v, lo[k]), hi[k])
        for j in range(R):
            _memberships(row_shape[j], row_params[j], x[row_input[j]], mu[j], n)
        for a in range(A):
            src, dst, power, negated = mu[atom_row[a]], W[a], atom_power[a], atom_negated[a]
            for r in range(n):
                v = src[r] if power == 1.0 else src[r] ** power
                dst[r] = 1.0 - v if negated else v
        for m in range(M):
            op = node_op[m]
            p, dst = W[node_a[m]], W[A + m]
            if op == 2:
                for r in range(n):
                    dst[r] = 1.0 - p[r]
                continue
            q = W[node_b[m]]
            if op == 0 and and_prod:
                for r in range(n):
                    dst[r] = p[r] * q[r]
            elif op == 0:
                for r in range(n):
                    dst[r] = min(p[r], q[r])
            elif op == 1 and or_probor:
                for r in range(n):
                    dst[r] = (p[r] + q[r]) - p[r] * q[r]
            else:
                for r in range(n):
                    dst[r] = max(p[r], q[r])
        for u in range(U):
            # ping-pong between two rows, ending in the unit's: combining in place would be a
            # masked store per SIMD lane
            first, last = unit_members[u], unit_members[u + 1]
            if last == first:
                strength[u, :n] = 0.0
            for e in range(first, last):
                src, wt = W[member_root[e]], member_weight[e]
                dst = strength[u] if (last - 1 - e) % 2 == 0 else spare
                if e == first:
                    for r in range(n):
                        dst[r] = wt * src[r]
                    continue
                prev = spare if (last - 1 - e) % 2 == 0 else strength[u]
                if combine_add:
                    for r in range(n):
                        dst[r] = prev[r] + wt * src[r]
                else:
                    for r in range(n):
                        dst[r] = max(prev[r], wt * src[r])
        for o in range(output_units.shape[0] - 1):
            centroid = defuzz == 0
            if centroid:
                num[:n] = 0.0
                den[:n] = 0.0
            if centroid and D == 2 and agg_kind == 0 and not impl_prod:
                _centroid_min_max(strength, cover_unit[o], cover_mu[o], grid[o], num, den, n)
                for r in range(n):
                    OUT[o, start + r] = num[r] / den[r] if den[r] > 0.0 else no_fire[o]
                continue
            for i in range(S):
                yi, cu, cm = grid[o, i], cover_unit[o, i], cover_mu[o, i]
                g = agg[i]
                # each sample's aggregate in a register over its cover (one or two units in a
                # table of triangles): accumulating into memory would be a masked store per lane
                if D == 1:
                    s0, m0 = strength[cu[0]], cm[0]
                    for r in range(n):
                        g[r] = s0[r] * m0 if impl_prod else min(s0[r], m0)
                elif D == 2:
                    s0, m0, s1, m1 = strength[cu[0]], cm[0], strength[cu[1]], cm[1]
                    for r in range(n):
                        a = s0[r] * m0 if impl_prod else min(s0[r], m0)
                        b = s1[r] * m1 if impl_prod else min(s1[r], m1)
                        if agg_kind == 0:
                            g[r] = max(a, b)
                        elif agg_kind == 1:
                            g[r] = a + b
                        else:
                            g[r] = (a + b) - a * b
                else:
                    for r in range(n):
                        t = 0.0
                        for d in range(D):
                            v = strength[cu[d], r] * cm[d] if impl_prod else min(strength[cu[d], r], cm[d])
                            if agg_kind == 0:
                                t = max(t, v)
                            elif agg_kind == 1:
                                t = t + v
                            else:
                                t = (t + v) - t * v
                        g[r] = t
                if centroid:
                    for r in range(n):
                        num[r] += yi * g[r]
                        den[r] += g[r]
            if centroid:
                for r in range(n):
                    OUT[o, start + r] = num[r] / den[r] if den[r] > 0.0 else no_fire[o]
            else:
                for r in range(n):
                    for i in range(S):
                        one[i] = agg[i, r]
                    OUT[o, start + r] = _defuzzify(defuzz, one, grid[o], no_fire[o])
    return -1
