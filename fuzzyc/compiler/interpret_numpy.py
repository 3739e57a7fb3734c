"""The vectorised numpy interpreter over the lowered tables (``lowered.Tables``): the kernel's
path without numba (``jit=False``) and for every rulebook the compiled loop does not cover, and
the code ``fuzzyc compile -o`` embeds, with the tables as literals, in a standalone module.

Vectorised over rows: membership rows are evaluated one shape kind at a time (``membership_array``,
stacked rows against column parameters), the antecedent DAG one (level, op) run at a time, unit
strengths by one padded reduce, the sampled output set by one gather of the covering units per
output, the defuzzifiers by ``defuzzify``; exact mode's closed form by one matrix product, its
general case by ``exact_per_row`` (passed in as ``integrate``). No loop runs per row or per rule.

Everything below the marker line uses only numpy and the names the standalone module defines
before it (the shapes, ``NUMPY``, ``MATLAB_DEFUZZIFIERS``, the vocabularies of ``lowered``): the
module copies that text as it is.
"""

from __future__ import annotations

import numpy as np

from fuzzyc.compiler.defuzzify import MATLAB_DEFUZZIFIERS
from fuzzyc.compiler.lowered import DEFUZZIFIERS, EXPR_OPS, NODE_OPS, OUTPUT_KINDS, SHAPES
from fuzzyc.compiler.membership_array import FUNCTIONS, NUMPY

# --- the interpreter (a standalone module embeds the text from here on) ---


def _rows(index):
    """``index`` as a slice where it is a run (a view, no gather), else as it is."""
    index = np.asarray(index, dtype=np.intp)
    if len(index) and np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return index


def _probor_into(acc, other):
    """acc <- acc + other - acc * other (probabilistic OR), in place."""
    prod = acc * other
    np.add(acc, other, out=acc)
    np.subtract(acc, prod, out=acc)


class Interpreter:
    """``Interpreter(tables, integrate)(X, OUT, ws)``: X [n_inputs, B] after the input policies,
    OUT [n_outputs, B] written, ``ws(name, *shape)`` scratch buffers (a ``Workspace``: fresh
    megabyte buffers per chunk cost more in page faults than the arithmetic). ``integrate(o, S,
    out)`` is exact mode's general case (``exact_per_row``) for output ``o`` from its unit
    strengths S; None where the tables have no such output. Built once per kernel: the
    constructor turns the tables into the index arrays each call uses."""

    def __init__(self, t, integrate=None):
        self.t, self.integrate = t, integrate
        codes = [int(c) for c in t.codes]
        self.and_prod, self.or_probor, self.impl_prod, self.aggregation, self.add, self.defuzzifier = codes
        self.n_rows, A, M = len(t.row_input), len(t.atom_row), len(t.node_op)
        self.A, self.n_work = A, A + M
        # membership rows, one stacked call per shape kind (points: one call per row)
        self.kinds, self.points = [], []
        for code in sorted({int(s) for s in t.row_shape}):
            rows = np.flatnonzero(t.row_shape == code)
            if SHAPES[code] == "points":
                for r in rows:
                    flat = t.row_params[r, : t.row_n_params[r]]
                    self.points.append((int(r), int(t.row_input[r]), flat[0::2].copy(), flat[1::2].copy()))
                continue
            params = tuple(t.row_params[rows, k].reshape(-1, 1) for k in range(int(t.row_n_params[rows[0]])))
            self.kinds.append((_rows(rows), _rows(t.row_input[rows]), FUNCTIONS[SHAPES[code]], params))
        # atoms: the rows themselves where no hedge or negation changes them (then written in place)
        self.plain = A == self.n_rows and np.array_equal(t.atom_row, np.arange(A))
        self.plain = self.plain and not np.any(t.atom_power != 1.0) and not np.any(t.atom_negated)
        self.atom_row = _rows(t.atom_row)
        self.powered = np.flatnonzero(t.atom_power != 1.0)
        self.power = t.atom_power[self.powered].reshape(-1, 1)
        self.negated = np.flatnonzero(t.atom_negated)
        # antecedent nodes: runs of one (level, op), each one stacked operation
        self.groups = []
        k = 0
        while k < M:
            j = k
            while j < M and t.node_level[j] == t.node_level[k] and t.node_op[j] == t.node_op[k]:
                j += 1
            op = NODE_OPS[int(t.node_op[k])]
            self.groups.append((A + k, A + j, op, _rows(t.node_a[k:j]), _rows(t.node_b[k:j]) if op != "not" else None))
            k = j
        # unit strengths: members padded to the largest unit with the zero row after the work rows
        U = len(t.unit_members) - 1
        self.n_units = U
        sizes = np.diff(t.unit_members)
        depth = int(sizes.max()) if U else 0
        index = np.full((depth, U), self.n_work, dtype=np.intp)
        scale = np.zeros((depth, U, 1))
        for u in range(U):
            first, last = t.unit_members[u], t.unit_members[u + 1]
            index[: last - first, u] = t.member_root[first:last]
            scale[: last - first, u, 0] = t.member_weight[first:last]
        self.member_index = index
        self.member_scale = None if not np.any(scale[index != self.n_work] != 1.0) else scale
        self.outputs = [self._output(o) for o in range(len(t.output_kind))]

    def _output(self, o):
        t = self.t
        kind = OUTPUT_KINDS[int(t.output_kind[o])]
        units = slice(int(t.output_units[o]), int(t.output_units[o + 1]))
        if kind == "grid":
            depth = max(1, int((t.cover_unit[o] != self.n_units).sum(axis=1).max()))
            cover = np.ascontiguousarray(t.cover_unit[o, :, :depth].T)
            mu = np.ascontiguousarray(t.cover_mu[o, :, :depth].T).reshape(depth, -1, 1)
            grid = t.grid[o].copy()
            return kind, o, (cover, mu, grid, np.ones_like(grid))
        if kind == "sugeno":
            return kind, o, (units, t.unit_level_coef[units], t.unit_level_const[units].reshape(-1, 1))
        if kind == "bands":
            n = units.stop - units.start
            p0, p1 = int(t.output_pairs[o]), int(t.output_pairs[o + 1])
            pairs, k = [], p0
            while k < p1:  # one stacked minimum per run of pairs that reads no pair of the run
                j = k + 1
                while j < p1 and t.pair_left[j] < n + k - p0 and t.pair_right[j] < n + k - p0:
                    j += 1
                pairs.append((n + k - p0, n + j - p0, _rows(t.pair_left[k:j]), _rows(t.pair_right[k:j])))
                k = j
            b0, b1 = int(t.output_bands[o]), int(t.output_bands[o + 1])
            nb = b1 - b0
            coef = np.ascontiguousarray(t.band_coef[b0:b1].transpose(1, 2, 0).reshape(2, 3 * nb))
            band = (_rows(t.band_subset[b0:b1]), t.band_h0[b0:b1].reshape(-1, 1), t.band_width[b0:b1].reshape(-1, 1))
            return kind, o, (units, n + p1 - p0, pairs, band, coef, float(t.band_center[o]))
        if kind == "expression":
            first, last = int(t.output_exprs[o]), int(t.output_exprs[o + 1])
            program = [
                (EXPR_OPS[int(t.expr_op[k])], *(int(a) for a in t.expr_arg[k]), float(t.expr_value[k]))
                for k in range(first, last)
            ]
            return kind, o, (first, program)
        return kind, o, units

    def __call__(self, X, OUT, ws):
        t = self.t
        B = X.shape[1]
        order = t.output_order
        W = ws("W", self.n_work + 1, B)  # atoms, antecedent nodes, then a zero row
        W[self.n_work] = 0.0
        MU = W if self.plain else ws("MU", self.n_rows, B)
        for rows, inputs, shape, params in self.kinds:
            MU[rows] = shape(NUMPY, X[inputs], *params)
        for r, k, xs, ys in self.points:
            MU[r] = np.interp(X[k], xs, ys)
        if not self.plain:
            V = MU[self.atom_row]
            if len(self.powered):
                V[self.powered] = V[self.powered] ** self.power
            if len(self.negated):
                V[self.negated] = 1.0 - V[self.negated]
            W[: self.A] = V
        for start, stop, op, a, b in self.groups:
            dst = W[start:stop]
            if op == "not":
                np.subtract(1.0, W[a], out=dst)
            elif op == "max" or (op == "or" and not self.or_probor):
                np.maximum(W[a], W[b], out=dst)
            elif op == "or":
                left, right = W[a], W[b]
                np.add(left, right, out=dst)
                np.subtract(dst, left * right, out=dst)
            elif self.and_prod:
                np.multiply(W[a], W[b], out=dst)
            else:
                np.minimum(W[a], W[b], out=dst)
        strength = ws("S", self.n_units + 1, B)  # unit strengths, then a zero row (the covers' padding)
        strength[self.n_units] = 0.0
        if len(self.member_index) == 1 and self.member_scale is None:
            np.take(W, self.member_index[0], axis=0, out=strength[: self.n_units])
        elif self.n_units:
            F = ws("F", *self.member_index.shape, B)  # [member slot, unit, B]
            np.take(W, self.member_index, axis=0, out=F)
            if self.member_scale is not None:
                np.multiply(F, self.member_scale, out=F)
            (np.add if self.add else np.maximum).reduce(F, axis=0, out=strength[: self.n_units])
        for o in order:
            kind, _, data = self.outputs[o]
            getattr(self, "_" + kind)(o, data, X, OUT, strength, ws)
        return OUT

    def _constant(self, o, units, X, OUT, strength, ws):
        OUT[o] = self.t.no_fire[o]

    def _grid(self, o, data, X, OUT, strength, ws):
        cover, mu, grid, ones = data
        B = X.shape[1]
        H = ws("H", *cover.shape, B)  # [covering unit, sample, B]
        np.take(strength, cover, axis=0, out=H)
        (np.multiply if self.impl_prod else np.minimum)(H, mu, out=H)
        AGG = ws("AGG", len(grid), B)  # the aggregated output set on the grid
        if len(H) == 1:
            AGG[...] = H[0]
        elif self.aggregation == 2:
            AGG[...] = H[0]
            for d in range(1, len(H)):
                _probor_into(AGG, H[d])
        else:
            (np.add if self.aggregation == 1 else np.maximum).reduce(H, axis=0, out=AGG)
        name = DEFUZZIFIERS[self.defuzzifier]
        if name != "centroid":
            MATLAB_DEFUZZIFIERS[name](AGG, grid, self.t.no_fire[o], OUT[o])
            return
        ND = ws("ND", 2, B)  # two matrix-vector products beat one [2, S] @ [S, B] and a column sum
        np.matmul(grid, AGG, out=ND[0])
        np.matmul(ones, AGG, out=ND[1])
        OUT[o] = self.t.no_fire[o]
        np.divide(ND[0], ND[1], out=OUT[o], where=ND[1] > 0.0)

    def _sugeno(self, o, data, X, OUT, strength, ws):
        units, coef, const = data
        S = strength[units]
        Z = coef @ X
        np.add(Z, const, out=Z)  # each term's output level
        np.multiply(S, Z, out=Z)
        num, den = Z.sum(axis=0), S.sum(axis=0)
        OUT[o] = self.t.no_fire[o]
        if DEFUZZIFIERS[self.defuzzifier] == "wtsum":
            np.copyto(OUT[o], num, where=den != 0.0)
        else:
            np.divide(num, den, out=OUT[o], where=den != 0.0)

    def _bands(self, o, data, X, OUT, strength, ws):
        units, n_sub, pairs, (subset, h0, width), coef, center = data
        n = units.stop - units.start
        SUB = ws("SUB", n_sub, X.shape[1])  # unit strengths, then min over overlapping subsets
        SUB[:n] = strength[units]
        for start, stop, left, right in pairs:
            np.minimum(SUB[left], SUB[right], out=SUB[start:stop])
        nb = len(h0)
        if nb == 0:
            OUT[o] = self.t.no_fire[o]  # no term has any area in the range
            return
        P = ws("P", 3 * nb, X.shape[1])  # band offsets v, then v^2, v^3
        np.subtract(SUB[subset], h0, out=P[:nb])
        np.maximum(P[:nb], 0.0, out=P[:nb])
        np.minimum(P[:nb], width, out=P[:nb])
        np.multiply(P[:nb], P[:nb], out=P[nb : 2 * nb])
        np.multiply(P[nb : 2 * nb], P[:nb], out=P[2 * nb :])
        ND = coef @ P  # [moment about the centre, area]
        OUT[o] = self.t.no_fire[o]
        np.divide(ND[0], ND[1], out=OUT[o], where=ND[1] > 0.0)
        np.add(OUT[o], center, out=OUT[o], where=ND[1] > 0.0)

    def _rows(self, o, units, X, OUT, strength, ws):
        if self.integrate is None:
            raise ValueError("this module has no per-row integration for exact mode; use defuzz='matlab'")
        self.integrate(o, strength[units], OUT[o])

    def _expression(self, o, data, X, OUT, strength, ws):
        first, program = data
        values = []
        for op, a, b, c, number in program:
            if op == "number":
                v = number
            elif op == "input":
                v = X[a]
            elif op == "output":
                v = OUT[a]
            else:
                a, b, c = (values[i - first] if i >= 0 else None for i in (a, b, c))
                v = _EXPRESSION_OPS[op](a, b, c)
            values.append(v)
        OUT[o] = values[-1]


_EXPRESSION_OPS = {
    "negate": lambda a, b, c: -a,
    "+": lambda a, b, c: a + b,
    "-": lambda a, b, c: a - b,
    "*": lambda a, b, c: a * b,
    "/": lambda a, b, c: a / b,
    "^": lambda a, b, c: a**b,
    "abs": lambda a, b, c: np.abs(a),
    "sqrt": lambda a, b, c: np.sqrt(a),
    "exp": lambda a, b, c: np.exp(a),
    "log": lambda a, b, c: np.log(a),
    "tanh": lambda a, b, c: np.tanh(a),
    "min": lambda a, b, c: np.minimum(a, b),
    "max": lambda a, b, c: np.maximum(a, b),
    "clip": lambda a, b, c: np.minimum(np.maximum(a, b), c),
}
