"""The compiled loop (numba) over the lowered tables (``lowered.Tables``): ``evaluate`` for a
batch, ``evaluate_row`` for one row. Importing this module imports numba. It computes the output
kinds ``lowered.loop_covers`` names: the sampled grid (matlab mode), exact mode's closed form
(unit strengths -> subset strengths -> clipped band polynomials -> moment / area), Sugeno,
constant and expression outputs.

The loop takes the tables as one int64 and one float64 array (``pack``): one argument costs
about 0.15 us in numba's dispatcher, and the simulator calls the one-row function every step.
The header of ``ints`` says where each ``Tables`` field starts and stops, in ``ints`` or in
``floats`` by its dtype; ``FIELD`` names its index.
"""

from __future__ import annotations

import math
import zlib

import numba
import numpy as np

from fuzzyc.compiler.lowered import BANDS, BLOCK, CONSTANT, DEFUZZIFIERS, EXPR_OPS, EXPRESSION, SUGENO, Tables

# error_model="numpy": a float division by zero gives inf/NaN as numpy does, never an exception
# (the shapes branch on their parameters so that none happens in range anyway).
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")

# numba's cache is keyed by this file's text alone, and compiles what it imports from ``lowered``
# in as literals: their checksum here makes a change to them change this file, so no stale
# loop is loaded (one read the wrong fields and failed in reshape)
_LOWERED = (Tables._fields, BLOCK, BANDS, CONSTANT, EXPRESSION, SUGENO, DEFUZZIFIERS, EXPR_OPS)
if zlib.crc32(repr(_LOWERED).encode()) != 2381640623:
    raise AssertionError("lowered's fields or codes changed: update their checksum in loop_numba.py")

# The header of ``ints``: the sizes ``evaluate`` reshapes by, then (start, stop) of each field.
N_IN, N_SAMPLES, COVER_DEPTH = range(3)
HEAD = 3
FIELD = Tables(*range(len(Tables._fields)))
"""Each field's index: numba compiles ``FIELD.grid`` in as a literal."""
# ``Tables.codes``, in this order (``lowered.tables`` writes them)
AND_PROD, OR_PROBOR, IMPL_PROD, AGG_KIND, COMBINE_ADD, DEFUZZ = range(6)
WTSUM = DEFUZZIFIERS.index("wtsum")
POWER, SQRT = EXPR_OPS.index("^"), EXPR_OPS.index("sqrt")
SQUARE, RECIPROCAL = len(EXPR_OPS), len(EXPR_OPS) + 1  # numpy's array ** 2.0 and ** -1.0


def pack(t, lo, hi) -> tuple[np.ndarray, np.ndarray, int, int]:
    """The tables as (ints, floats) in the layout above, ``floats`` starting with the inputs'
    clip bounds ``lo`` then ``hi`` (+-inf for none), and the doubles of scratch ``evaluate``
    needs per thread and ``evaluate_row`` needs."""
    header = np.zeros(HEAD + 2 * len(t), dtype=np.int64)
    header[N_IN], header[N_SAMPLES], header[COVER_DEPTH] = len(lo), t.grid.shape[1], t.cover_unit.shape[2]
    parts = {"i": [header], "f": [np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)]}
    at = {"i": len(header), "f": 2 * len(lo)}
    for k, table in enumerate(t):
        a = np.ravel(table)
        header[HEAD + 2 * k] = at[a.dtype.kind]
        at[a.dtype.kind] += len(a)
        header[HEAD + 2 * k + 1] = at[a.dtype.kind]
        parts[a.dtype.kind].append(a)
    # values per row of work: inputs, memberships, atoms and nodes, unit strengths, samples, subsets
    U, S = len(t.unit_members) - 1, t.grid.shape[1]
    work = len(lo) + len(t.row_input) + len(t.atom_row) + len(t.node_op) + U + S + U + len(t.pair_left)
    K = int(np.diff(t.output_exprs).max(initial=0))  # the longest expression's instructions
    # a block of each, the covers' padding, a spare, num, den, the samples and the expression
    # values; one row, with the padding
    return np.concatenate(parts["i"]), np.concatenate(parts["f"]), (work + 4 + K) * BLOCK + S, work + 1 + K


@_jit
def _at(ints, field):
    """Where field ``field`` (a ``FIELD``) starts, in ``ints`` or ``floats``."""
    return ints[HEAD + 2 * field]


@_jit
def _size(ints, field):
    return ints[HEAD + 2 * field + 1] - ints[HEAD + 2 * field]


@_jit
def _table(a, ints, field):
    """Field ``field`` (a ``FIELD``) of ``a``, ``ints`` or ``floats``, flat."""
    return a[ints[HEAD + 2 * field] : ints[HEAD + 2 * field + 1]]


@_jit
def _block_rows(scratch, at, k):
    """``k`` rows of a block, from ``scratch[at]`` on, and where the next part starts."""
    return scratch[at : at + k * BLOCK].reshape((k, BLOCK)), at + k * BLOCK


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
def membership(shape, p, o, x):
    """Degree of shape ``shape`` (``lowered.SHAPES`` index) with parameters ``p[o:o + 4]`` at ``x``,
    as ``membership_array`` computes it (an offset, not a slice: a slice is an array object)."""
    if shape == 0:  # triangle
        a, b, c = p[o + 0], p[o + 1], p[o + 2]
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
        a, b, c, d = p[o + 0], p[o + 1], p[o + 2], p[o + 3]
        y1 = 1.0 if x >= b else 0.0
        if a != b and a <= x < b:
            y1 = (x - a) / (b - a)
        y2 = 1.0 if x <= c else 0.0
        if c != d and c < x <= d:
            y2 = (d - x) / (d - c)
        return min(y1, y2)
    if shape == 2:  # gaussian
        return math.exp(-((x - p[o + 1]) ** 2) / (2 * p[o + 0] ** 2))
    if shape == 3:  # gaussian2
        y1 = math.exp(-((min(x, p[o + 1]) - p[o + 1]) ** 2) / (2 * p[o + 0] ** 2)) if x <= p[o + 1] else 1.0
        y2 = math.exp(-((max(x, p[o + 3]) - p[o + 3]) ** 2) / (2 * p[o + 2] ** 2)) if x >= p[o + 3] else 1.0
        return y1 * y2
    if shape == 4:  # bell
        tmp = ((x - p[o + 2]) / p[o + 0]) ** 2
        return 1.0 / (1.0 + tmp ** p[o + 1])
    if shape == 5:
        return _sigmoid(x, p[o + 0], p[o + 1])
    if shape == 6:
        return abs(_sigmoid(x, p[o + 0], p[o + 1]) - _sigmoid(x, p[o + 2], p[o + 3]))
    if shape == 7:
        return _sigmoid(x, p[o + 0], p[o + 1]) * _sigmoid(x, p[o + 2], p[o + 3])
    if shape == 8:
        return _s(x, p[o + 0], p[o + 1])
    if shape == 9:
        return _z(x, p[o + 0], p[o + 1])
    if shape == 10:
        return _s(x, p[o + 0], p[o + 1]) * _z(x, p[o + 2], p[o + 3])
    if shape == 12:  # linear_s
        a, b = p[o + 0], p[o + 1]
        if a == b:
            return 1.0 if x >= a else 0.0
        return min(max((x - a) / (b - a), 0.0), 1.0)
    if shape == 13:  # linear_z
        a, b = p[o + 0], p[o + 1]
        if a == b:
            return 1.0 if x < a else 0.0
        return min(max((b - x) / (b - a), 0.0), 1.0)
    return 1.0 if x == p[o + 0] else 0.0  # singleton


@_jit
def _defuzzify(kind, agg, grid, no_fire):
    """MATLAB's defuzzifiers but the centroid (its sums run in the callers' loops over the samples)."""
    S = agg.shape[0]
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
            if (
                best < 0
                or (kind == 3 and abs(grid[i]) < abs(grid[best]))
                or (kind == 4 and abs(grid[i]) > abs(grid[best]))
            ):
                best = i
    return grid[best]


@_jit
def _memberships(shape, params, j, x, k, mu, n):
    """mu[j, :n] <- shape ``shape`` with ``params[j]`` at x[k, :n]. Rows are indexed in place, not
    sliced: a slice is an array object with a reference count, which costs more than one row's
    arithmetic when a call has one row."""
    a, b, c = params[j, 0], params[j, 1], params[j, 2]
    if shape == 0 and a < b < c:
        for r in range(n):
            mu[j, r] = max(min((x[k, r] - a) / (b - a), (c - x[k, r]) / (c - b)), 0.0)
        return
    p = params[j]
    for r in range(n):
        mu[j, r] = membership(shape, p, 0, x[k, r])


@_jit
def _centroid_min_max(strength, cover_unit, cover_mu, grid, o, num, den, n):
    """The toolbox's defaults (min implication, max aggregation, centroid) with at most two
    units per sample: each sample's aggregate stays in a register on its way into the sums."""
    for i in range(grid.shape[1]):
        yi = grid[o, i]
        u0, m0, u1, m1 = cover_unit[o, i, 0], cover_mu[o, i, 0], cover_unit[o, i, 1], cover_mu[o, i, 1]
        for r in range(n):
            t = max(min(strength[u0, r], m0), min(strength[u1, r], m1))
            num[r] += yi * t
            den[r] += t


@_jit
def _expression_op(op, work, dst, a, b, c, n):
    """work[dst:dst + n] <- one instruction past ``output`` (an ``EXPR_OPS`` index, or
    ``SQUARE``/``RECIPROCAL``) of the n values from ``a``, ``b`` and ``c``, as numpy computes it on
    arrays: a NaN wins ``min``, ``max`` and ``clip``, and of two equal values the second is
    returned (np.minimum's signed zeros). One loop per operation over slices: a branch per row, or
    an index numba must check for wrapping, costs more than the arithmetic (and blocks SIMD)."""
    d, x, y, z = work[dst : dst + n], work[a : a + n], work[b : b + n], work[c : c + n]
    if op == 3:
        for r in range(n):
            d[r] = -x[r]
    elif op == 4:
        for r in range(n):
            d[r] = x[r] + y[r]
    elif op == 5:
        for r in range(n):
            d[r] = x[r] - y[r]
    elif op == 6:
        for r in range(n):
            d[r] = x[r] * y[r]
    elif op == 7:
        for r in range(n):
            d[r] = x[r] / y[r]
    elif op == POWER:
        for r in range(n):
            d[r] = x[r] ** y[r]
    elif op == 9:
        for r in range(n):
            d[r] = abs(x[r])
    elif op == SQRT:
        for r in range(n):
            d[r] = math.sqrt(x[r])
    elif op == 11:
        for r in range(n):
            d[r] = math.exp(x[r])
    elif op == 12:
        for r in range(n):
            d[r] = math.log(x[r])
    elif op == 13:
        for r in range(n):
            d[r] = math.tanh(x[r])
    elif op == SQUARE:
        for r in range(n):
            d[r] = x[r] * x[r]
    elif op == RECIPROCAL:
        for r in range(n):
            d[r] = 1.0 / x[r]
    elif op == 14:
        for r in range(n):
            p, q = x[r], y[r]
            d[r] = p if p < q or p != p else q
    else:  # max, and clip: max, then min
        for r in range(n):
            p, q = x[r], y[r]
            p = p if p > q or p != p else q
            q = z[r] if op == 16 else p
            d[r] = p if p < q or p != p else q


@_jit
def _expression(ints, floats, o, xs, x0, x_step, outs, o0, o_step, work, w0, w_step, n):
    """Output ``o``'s expression instructions (``lowered``'s ``expr_*``) over ``n`` rows into
    ``outs[o0 + o * o_step + r]``: ``interpret_numpy.run_expression``'s operations in its order,
    for the block and the row function alike. Input ``k`` of row ``r`` is
    ``xs[x0 + k * x_step + r]``, output ``j``'s ``outs[o0 + j * o_step + r]``; instruction ``i``'s
    value goes to ``work[w0 + (i - first) * w_step + r]``."""
    op_at, arg_at, value_at = _at(ints, FIELD.expr_op), _at(ints, FIELD.expr_arg), _at(ints, FIELD.expr_value)
    first, last = ints[_at(ints, FIELD.output_exprs) + o], ints[_at(ints, FIELD.output_exprs) + o + 1]
    dst = w0
    for i in range(first, last):
        op, ia, ib, ic = ints[op_at + i], ints[arg_at + 3 * i], ints[arg_at + 3 * i + 1], ints[arg_at + 3 * i + 2]
        dst = w0 + (i - first) * w_step
        # an unused operand (-1) reads the first value: a valid index, never used
        a, b, c = w0 + max(ia - first, 0) * w_step, w0 + max(ib - first, 0) * w_step, w0 + max(ic - first, 0) * w_step
        if op == POWER and ints[op_at + ib] == 0:  # numpy's fast paths for an array to a constant power
            e = floats[value_at + ib]
            op = SQUARE if e == 2.0 else (SQRT if e == 0.5 else (RECIPROCAL if e == -1.0 else op))
        if op == 0:
            for r in range(n):
                work[dst + r] = floats[value_at + i]
        elif op == 1:
            for r in range(n):
                work[dst + r] = xs[x0 + ia * x_step + r]
        elif op == 2:
            for r in range(n):
                work[dst + r] = outs[o0 + ia * o_step + r]
        else:
            _expression_op(op, work, dst, a, b, c, n)
    for r in range(n):
        outs[o0 + o * o_step + r] = work[dst + r]


@_jit
def evaluate(X, OUT, ints, floats, scratch):
    """X [n_inputs, B] raw inputs, clipped here to the bounds at the head of ``floats`` (+-inf
    for none); OUT [n_outputs, B] written; ``ints``/``floats`` are ``pack``'s tables,
    ``scratch`` at least ``pack``'s doubles for it. Returns -1, or the first row with a
    NaN input (OUT is then incomplete: the caller raises)."""
    n_in, S, D = ints[N_IN], ints[N_SAMPLES], ints[COVER_DEPTH]
    row_input, row_shape = _table(ints, ints, FIELD.row_input), _table(ints, ints, FIELD.row_shape)
    atom_row, atom_negated = _table(ints, ints, FIELD.atom_row), _table(ints, ints, FIELD.atom_negated)
    node_op, node_a = _table(ints, ints, FIELD.node_op), _table(ints, ints, FIELD.node_a)
    node_b, codes = _table(ints, ints, FIELD.node_b), _table(ints, ints, FIELD.codes)
    unit_members, output_order = _table(ints, ints, FIELD.unit_members), _table(ints, ints, FIELD.output_order)
    output_units, output_kind = _table(ints, ints, FIELD.output_units), _table(ints, ints, FIELD.output_kind)
    output_pairs, output_bands = _table(ints, ints, FIELD.output_pairs), _table(ints, ints, FIELD.output_bands)
    pair_left, pair_right = _table(ints, ints, FIELD.pair_left), _table(ints, ints, FIELD.pair_right)
    band_subset, member_root = _table(ints, ints, FIELD.band_subset), _table(ints, ints, FIELD.member_root)
    R, A, M, U = len(row_input), len(atom_row), len(node_op), len(unit_members) - 1
    P, n_out = len(pair_left), len(output_kind)
    cover_unit = _table(ints, ints, FIELD.cover_unit).reshape((n_out, S, D))
    lo, hi = floats[0:n_in], floats[n_in : 2 * n_in]
    row_params = _table(floats, ints, FIELD.row_params).reshape((R, 4))
    atom_power, member_weight = _table(floats, ints, FIELD.atom_power), _table(floats, ints, FIELD.member_weight)
    cover_mu = _table(floats, ints, FIELD.cover_mu).reshape((n_out, S, D))
    grid, no_fire = _table(floats, ints, FIELD.grid).reshape((n_out, S)), _table(floats, ints, FIELD.no_fire)
    level_coef = _table(floats, ints, FIELD.unit_level_coef).reshape((U, n_in))
    level_const = _table(floats, ints, FIELD.unit_level_const)
    band_h0, band_width = _table(floats, ints, FIELD.band_h0), _table(floats, ints, FIELD.band_width)
    band_coef = _table(floats, ints, FIELD.band_coef).reshape((len(band_h0), 2, 3))
    band_center = _table(floats, ints, FIELD.band_center)
    B = X.shape[1]
    x, at = _block_rows(scratch, 0, n_in)
    mu, at = _block_rows(scratch, at, R)
    W, at = _block_rows(scratch, at, A + M)
    # row U stays zero (the covers' padding), row U + 1 is the spare for combining members
    strength, at = _block_rows(scratch, at, U + 2)
    strength[U, :] = 0.0
    agg, at = _block_rows(scratch, at, S)
    sub, at = _block_rows(scratch, at, U + P)  # exact mode's subset strengths
    num, den = scratch[at : at + BLOCK], scratch[at + BLOCK : at + 2 * BLOCK]
    one = scratch[at + 2 * BLOCK : at + 2 * BLOCK + S]
    values, outs = at + 2 * BLOCK + S, OUT.reshape(OUT.size)  # the expression values; OUT flat
    and_prod, or_probor, impl_prod = codes[AND_PROD], codes[OR_PROBOR], codes[IMPL_PROD]
    agg_kind, combine_add, defuzz = codes[AGG_KIND], codes[COMBINE_ADD], codes[DEFUZZ]
    for start in range(0, B, BLOCK):
        n = min(BLOCK, B - start)
        for k in range(n_in):
            for r in range(n):
                v = X[k, start + r]
                if v != v:
                    return start + r
                v = v if v > lo[k] else lo[k]  # np.clip's: -0.0 at a bound of 0.0 reads +0.0
                x[k, r] = v if v < hi[k] else hi[k]
        for j in range(R):
            _memberships(row_shape[j], row_params, j, x, row_input[j], mu, n)
        for a in range(A):
            src, power, negated = atom_row[a], atom_power[a], atom_negated[a]
            for r in range(n):
                v = mu[src, r] if power == 1.0 else mu[src, r] ** power
                W[a, r] = 1.0 - v if negated else v
        for m in range(M):
            op, p, q, dst = node_op[m], node_a[m], node_b[m], A + m
            if op == 2:
                for r in range(n):
                    W[dst, r] = 1.0 - W[p, r]
            elif op == 0 and and_prod:
                for r in range(n):
                    W[dst, r] = W[p, r] * W[q, r]
            elif op == 0:
                for r in range(n):
                    W[dst, r] = min(W[p, r], W[q, r])
            elif op == 1 and or_probor:
                for r in range(n):
                    W[dst, r] = (W[p, r] + W[q, r]) - W[p, r] * W[q, r]
            else:
                for r in range(n):
                    W[dst, r] = max(W[p, r], W[q, r])
        spare = U + 1
        for u in range(U):
            # ping-pong with the spare row, ending in the unit's: combining in place would be a
            # masked store per SIMD lane
            first, last = unit_members[u], unit_members[u + 1]
            if last == first:
                for r in range(n):
                    strength[u, r] = 0.0
            for e in range(first, last):
                src, wt = member_root[e], member_weight[e]
                dst = u if (last - 1 - e) % 2 == 0 else spare
                if e == first:
                    for r in range(n):
                        strength[dst, r] = wt * W[src, r]
                    continue
                prev = spare if dst == u else u
                if combine_add:
                    for r in range(n):
                        strength[dst, r] = strength[prev, r] + wt * W[src, r]
                else:
                    for r in range(n):
                        strength[dst, r] = max(strength[prev, r], wt * W[src, r])
        for o in output_order:
            kind, u0 = output_kind[o], output_units[o]
            for r in range(n):
                num[r] = 0.0
                den[r] = 0.0
            if kind == CONSTANT:
                for r in range(n):
                    OUT[o, start + r] = no_fire[o]
                continue
            if kind == EXPRESSION:  # x is the head of scratch
                _expression(ints, floats, o, scratch, 0, BLOCK, outs, start, B, scratch, values, BLOCK, n)
                continue
            if kind == BANDS or kind == SUGENO:
                if kind == SUGENO:  # num = sum strength * (coef @ x + const), den = sum strength
                    for u in range(u0, output_units[o + 1]):
                        for r in range(n):
                            level = 0.0
                            for k in range(n_in):
                                level += level_coef[u, k] * x[k, r]
                            level += level_const[u]
                            num[r] += strength[u, r] * level
                            den[r] += strength[u, r]
                    for r in range(n):
                        value = num[r] if defuzz == WTSUM else num[r] / den[r]
                        OUT[o, start + r] = value if den[r] != 0.0 else no_fire[o]
                else:  # exact mode's closed form (``lowered``): num [moment about the centre], den [area]
                    # unit strengths, then the subsets' minimums, then the clipped band polynomials summed
                    n_units, p0 = output_units[o + 1] - u0, output_pairs[o]
                    for k in range(n_units):
                        for r in range(n):
                            sub[k, r] = strength[u0 + k, r]
                    for p in range(p0, output_pairs[o + 1]):
                        dst, left, right = n_units + p - p0, pair_left[p], pair_right[p]
                        for r in range(n):
                            sub[dst, r] = min(sub[left, r], sub[right, r])
                    for band in range(output_bands[o], output_bands[o + 1]):
                        k, h0, width = band_subset[band], band_h0[band], band_width[band]
                        m0, m1, m2 = band_coef[band, 0, 0], band_coef[band, 0, 1], band_coef[band, 0, 2]
                        a0, a1, a2 = band_coef[band, 1, 0], band_coef[band, 1, 1], band_coef[band, 1, 2]
                        for r in range(n):
                            v = min(max(sub[k, r] - h0, 0.0), width)
                            num[r] += v * (m0 + v * (m1 + v * m2))
                            den[r] += v * (a0 + v * (a1 + v * a2))
                    for r in range(n):
                        OUT[o, start + r] = num[r] / den[r] + band_center[o] if den[r] > 0.0 else no_fire[o]
                continue
            centroid = defuzz == 0
            if centroid and D == 2 and agg_kind == 0 and not impl_prod:
                _centroid_min_max(strength, cover_unit, cover_mu, grid, o, num, den, n)
            else:
                for i in range(S):
                    yi = grid[o, i]
                    # each sample's aggregate in a register over its cover (one or two units in a
                    # table of triangles): accumulating into memory would be a masked store per lane
                    if D == 1:
                        u0, m0 = cover_unit[o, i, 0], cover_mu[o, i, 0]
                        for r in range(n):
                            agg[i, r] = strength[u0, r] * m0 if impl_prod else min(strength[u0, r], m0)
                    elif D == 2:
                        u0, m0, u1, m1 = cover_unit[o, i, 0], cover_mu[o, i, 0], cover_unit[o, i, 1], cover_mu[o, i, 1]
                        for r in range(n):
                            a = strength[u0, r] * m0 if impl_prod else min(strength[u0, r], m0)
                            b = strength[u1, r] * m1 if impl_prod else min(strength[u1, r], m1)
                            if agg_kind == 0:
                                agg[i, r] = max(a, b)
                            elif agg_kind == 1:
                                agg[i, r] = a + b
                            else:
                                agg[i, r] = (a + b) - a * b
                    else:
                        for r in range(n):
                            t = 0.0
                            for d in range(D):
                                u, mud = cover_unit[o, i, d], cover_mu[o, i, d]
                                v = strength[u, r] * mud if impl_prod else min(strength[u, r], mud)
                                if agg_kind == 0:
                                    t = max(t, v)
                                elif agg_kind == 1:
                                    t = t + v
                                else:
                                    t = (t + v) - t * v
                            agg[i, r] = t
                    if centroid:
                        for r in range(n):
                            num[r] += yi * agg[i, r]
                            den[r] += agg[i, r]
            if centroid:
                for r in range(n):
                    OUT[o, start + r] = num[r] / den[r] if den[r] > 0.0 else no_fire[o]
            else:
                for r in range(n):
                    for i in range(S):
                        one[i] = agg[i, r]
                    OUT[o, start + r] = _defuzzify(defuzz, one, grid[o], no_fire[o])
    return -1


@_jit
def evaluate_row(values, ints, floats, work, out):
    """One row, the values a tuple of floats, into ``out`` [n_outputs]: the arithmetic of
    ``evaluate`` for one row, every table read at its offset (no slices, so no array objects:
    the simulator calls this once per step for one robot). ``work`` has at least
    ``pack``'s doubles for it. Returns -1, or 0 if a value is NaN."""
    n_in, S, D = ints[N_IN], ints[N_SAMPLES], ints[COVER_DEPTH]
    row_input, row_shape = _at(ints, FIELD.row_input), _at(ints, FIELD.row_shape)
    row_params, atom_row = _at(ints, FIELD.row_params), _at(ints, FIELD.atom_row)
    atom_negated, atom_power = _at(ints, FIELD.atom_negated), _at(ints, FIELD.atom_power)
    node_op, node_a, node_b = _at(ints, FIELD.node_op), _at(ints, FIELD.node_a), _at(ints, FIELD.node_b)
    codes, unit_members = _at(ints, FIELD.codes), _at(ints, FIELD.unit_members)
    member_root, member_weight = _at(ints, FIELD.member_root), _at(ints, FIELD.member_weight)
    output_units, output_kind = _at(ints, FIELD.output_units), _at(ints, FIELD.output_kind)
    output_pairs, pair_left = _at(ints, FIELD.output_pairs), _at(ints, FIELD.pair_left)
    pair_right, output_bands = _at(ints, FIELD.pair_right), _at(ints, FIELD.output_bands)
    band_subset, band_h0 = _at(ints, FIELD.band_subset), _at(ints, FIELD.band_h0)
    band_width, band_coef = _at(ints, FIELD.band_width), _at(ints, FIELD.band_coef)
    band_center, cover_unit = _at(ints, FIELD.band_center), _at(ints, FIELD.cover_unit)
    cover_mu, grid, level_coef = _at(ints, FIELD.cover_mu), _at(ints, FIELD.grid), _at(ints, FIELD.unit_level_coef)
    level_const, no_fire_at = _at(ints, FIELD.unit_level_const), _at(ints, FIELD.no_fire)
    output_order = _at(ints, FIELD.output_order)
    R, A, M = _size(ints, FIELD.row_input), _size(ints, FIELD.atom_row), _size(ints, FIELD.node_op)
    U, n_out = _size(ints, FIELD.unit_members) - 1, _size(ints, FIELD.output_kind)
    and_prod, or_probor, impl_prod = ints[codes + AND_PROD], ints[codes + OR_PROBOR], ints[codes + IMPL_PROD]
    agg_kind, combine_add, defuzz = ints[codes + AGG_KIND], ints[codes + COMBINE_ADD], ints[codes + DEFUZZ]
    xs, mu = 0, n_in  # offsets into work
    W, strength = mu + R, mu + R + A + M
    agg = strength + U + 1
    sub = agg + S
    for k in range(n_in):
        v = values[k]
        if v != v:
            return 0
        v = v if v > floats[k] else floats[k]  # as np.clip (signed zeros)
        work[xs + k] = v if v < floats[n_in + k] else floats[n_in + k]
    for j in range(R):
        work[mu + j] = membership(ints[row_shape + j], floats, row_params + 4 * j, work[xs + ints[row_input + j]])
    for a in range(A):
        v = work[mu + ints[atom_row + a]]
        power = floats[atom_power + a]
        if power != 1.0:
            v = v**power
        work[W + a] = 1.0 - v if ints[atom_negated + a] else v
    for m in range(M):
        op, p = ints[node_op + m], work[W + ints[node_a + m]]
        if op == 2:
            work[W + A + m] = 1.0 - p
            continue
        q = work[W + ints[node_b + m]]
        if op == 0:
            work[W + A + m] = p * q if and_prod else min(p, q)
        elif op == 1 and or_probor:
            work[W + A + m] = (p + q) - p * q
        else:
            work[W + A + m] = max(p, q)
    for u in range(U):
        s = 0.0
        for e in range(ints[unit_members + u], ints[unit_members + u + 1]):
            v = floats[member_weight + e] * work[W + ints[member_root + e]]
            if e == ints[unit_members + u]:
                s = v
            elif combine_add:
                s = s + v
            else:
                s = max(s, v)
        work[strength + u] = s
    work[strength + U] = 0.0
    for oi in range(n_out):
        o = ints[output_order + oi]
        kind, u0, u1 = ints[output_kind + o], ints[output_units + o], ints[output_units + o + 1]
        no_fire = floats[no_fire_at + o]
        num = 0.0
        den = 0.0
        if kind == CONSTANT:
            out[o] = no_fire
            continue
        if kind == EXPRESSION:
            _expression(ints, floats, o, work, xs, 1, out, 0, 1, work, sub + U + _size(ints, FIELD.pair_left), 1, 1)
            continue
        if kind == SUGENO:
            for u in range(u0, u1):
                level = 0.0
                for k in range(n_in):
                    level += floats[level_coef + u * n_in + k] * work[xs + k]
                level += floats[level_const + u]
                s = work[strength + u]
                num += s * level
                den += s
            out[o] = (num if defuzz == WTSUM else num / den) if den != 0.0 else no_fire
            continue
        if kind == BANDS:
            n_units, p0 = u1 - u0, ints[output_pairs + o]
            for k in range(n_units):
                work[sub + k] = work[strength + u0 + k]
            for p in range(p0, ints[output_pairs + o + 1]):
                work[sub + n_units + p - p0] = min(work[sub + ints[pair_left + p]], work[sub + ints[pair_right + p]])
            for b in range(ints[output_bands + o], ints[output_bands + o + 1]):
                v = work[sub + ints[band_subset + b]] - floats[band_h0 + b]
                if v > 0.0:  # a band below its subset's strength adds nothing
                    v = min(v, floats[band_width + b])
                    c = band_coef + 6 * b
                    num += v * (floats[c] + v * (floats[c + 1] + v * floats[c + 2]))
                    den += v * (floats[c + 3] + v * (floats[c + 4] + v * floats[c + 5]))
            out[o] = num / den + floats[band_center + o] if den > 0.0 else no_fire
            continue
        for i in range(S):
            at = (o * S + i) * D
            t = 0.0
            for d in range(D):
                s, mud = work[strength + ints[cover_unit + at + d]], floats[cover_mu + at + d]
                v = s * mud if impl_prod else min(s, mud)
                if d == 0:
                    t = v
                elif agg_kind == 0:
                    t = max(t, v)
                elif agg_kind == 1:
                    t = t + v
                else:
                    t = (t + v) - t * v
            if defuzz == 0:
                num += floats[grid + o * S + i] * t
                den += t
            else:
                work[agg + i] = t
        if defuzz == 0:
            out[o] = num / den if den > 0.0 else no_fire
        else:
            out[o] = _defuzzify(defuzz, work[agg : agg + S], floats[grid + o * S : grid + (o + 1) * S], no_fire)
    return -1
