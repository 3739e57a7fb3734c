"""The vectorised numpy interpreter over the lowered tables (``lowered.Tables``): the kernel's
path without numba (``jit=False``) and for every rulebook the compiled loop does not cover, and
the code ``fuzzyc compile -o`` embeds, with the tables as literals, in a standalone module; with
the front both call (``bind``, then ``Interpreter.evaluate`` or ``.row``: the input policies,
chunks of ``CHUNK`` rows, numpy's warnings where values stay right).

Vectorised over rows: membership rows are evaluated one shape kind at a time (``membership_array``,
stacked rows against column parameters), the antecedent DAG one (level, op) run at a time, unit
strengths by one padded reduce, the sampled output set run by run of the grid (samples with the
same covering units), the defuzzifiers by ``defuzzify``; exact mode's closed form by one matrix
product, its general case by ``exact_per_row`` (passed in as ``integrate``). No loop runs per row
or per rule.

Up to ``SMALL`` rows numpy's per-call overhead (about 1.5 us) outweighs the arithmetic, so fewer,
larger calls win: the rules as AND chains of atoms (where min-AND and max aggregation make
that the same numbers) in one gather and two reductions instead of the DAG, and the output set
by one gather of the covering units instead of the runs (the paper at one row: 32 us, against 81
with the DAG and 123 with the runs; at 2048 rows the other way round: 1.7 ms, against 2.6 with the
cover and 3.2 with the chains). For the same reason the buffers of one batch width come in one
kit (one workspace lookup per call), and one row ends on floats: the centroid's one product, then
a float division.

Everything below the marker line uses only numpy and the names the standalone module defines
before it (the shapes, ``NUMPY``, ``InputPolicies``, ``Workspace``, ``MATLAB_DEFUZZIFIERS``, the
vocabularies of ``lowered``): the module copies that text as it is.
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


CHUNK = 2048
"""Rows per call of the interpreter: large enough that numpy's per-call overhead is small
against the arithmetic, small enough that the scratch buffers stay a few megabytes."""
SMALL = 384
MAX_CHAINS = 256  # AND chains per antecedent in the small-batch form
MAX_CHAIN_CELLS = 1 << 14  # [atom, chain, unit] cells of that form, past which the DAG runs
SHORT_CHAIN = 4  # AND chains up to this long take their minimum as binary calls, not a reduce


def _chains(t, A, or_max):
    """Each member root's AND chains of atoms (its disjunctive normal form: the planner factors
    rules into OR nodes, which max over a unit's members absorbs again), or None where that is
    not exact (NOT over a node, probabilistic OR) or too large."""
    memo = {}

    def chains(i):
        if i < A:
            return [(i,)]
        if i not in memo:
            op = NODE_OPS[int(t.node_op[i - A])]
            if op == "not" or (op == "or" and not or_max):
                raise LookupError
            left, right = chains(int(t.node_a[i - A])), chains(int(t.node_b[i - A]))
            found = [a + b for a in left for b in right] if op == "and" else left + right
            if len(found) > MAX_CHAINS:
                raise LookupError
            memo[i] = found
        return memo[i]

    try:
        return [[tuple(sorted(set(c))) for c in chains(int(root))] for root in t.member_root]
    except LookupError:
        return None


def check_names(names, signals) -> None:
    """A TypeError naming the inputs a call by name misses and the names it passes that are none."""
    missing = [name for name in names if name not in signals]
    extra = sorted(set(signals) - set(names))
    if missing or extra:
        parts = [f"{word} {', '.join(found)}" for word, found in (("missing", missing), ("unknown", extra)) if found]
        raise TypeError(f"kernel inputs are {', '.join(names)}: " + "; ".join(parts))


def bind(names, args, signals):
    """A call's inputs as an [n_inputs, B] float array (a view where possible) and the result's
    shape: one array X [B, n_inputs] (or one row [n_inputs]) in ``names`` order, or arrays by
    name (scalars or 1-D, broadcast together)."""
    n = len(names)
    if args and signals:
        raise TypeError("pass either one array X of shape [B, n_inputs] or keyword arrays, not both")
    if len(args) > 1:
        raise TypeError(f"expected one positional array X of shape [B, {n}], got {len(args)} arguments")
    if args:
        X = np.asarray(args[0], dtype=float)
        if X.ndim == 1 and X.shape[0] == n:
            X = X.reshape(1, n)
        if X.ndim != 2 or X.shape[1] != n:
            raise ValueError(f"X must have shape [B, {n}] (inputs: {', '.join(names)}), got {X.shape}")
        return X.T, (X.shape[0],)
    check_names(names, signals)
    arrays = [np.asarray(signals[name], dtype=float) for name in names]
    shapes = {a.shape for a in arrays}  # broadcast_shapes costs 3 us, equal shapes need none
    shape = next(iter(shapes)) if len(shapes) == 1 else np.broadcast_shapes(*shapes)
    if len(shape) > 1:
        raise ValueError(f"keyword inputs must be scalars or 1-D arrays, got shape {shape}")
    X = np.empty((n, shape[0] if shape else 1))
    for k, a in enumerate(arrays):
        X[k] = a
    return X, shape


def triangles_strict(x2, shift, slope, out):
    """``triangle`` for n stacked rows with ``a < b < c``, in place on numpy arrays, to the bit:
    ``max(min((x - a) / (b - a), (c - x) / (c - b)), 0)`` (each side is the other's value or
    above 1 wherever that one applies), with ``(c - x) / (c - b)`` written ``(x - c) / (b - c)``
    (negating both operands is exact), so both sides are one subtraction and one division over
    ``x2`` [2n, B], each row's input twice. ``shift`` [2n, 1] is the rows' a then their c,
    ``slope`` [2n, 1] their b - a then b - c; ``x2`` is overwritten, ``out`` [n, B] written. The
    numpy interpreter's form, as the compiled loop's."""
    n = len(x2) // 2
    np.subtract(x2, shift, out=x2)
    np.divide(x2, slope, out=x2)
    np.minimum(x2[:n], x2[n:], out=x2[:n])
    return np.maximum(x2[:n], 0.0, out=out)


def _runs(n, joins):
    """(start, stop) of consecutive runs over range(n): j extends the run from start where
    ``joins(start, j)``."""
    k = 0
    while k < n:
        j = k + 1
        while j < n and joins(k, j):
            j += 1
        yield k, j
        k = j


def _gather(W, rows, ws, name):
    """``W[rows]``: a view for a slice, else gathered into the scratch buffer ``name`` (no
    allocation; mode "clip" because "raise" copies through a buffer of its own)."""
    if isinstance(rows, slice):
        return W[rows]
    return W.take(rows, axis=0, out=ws(name, len(rows), W.shape[1]), mode="clip")


def _probor(a, b, out, prod=None):
    """out <- a + b - a * b (probabilistic OR; ``out`` may be ``a``), the product into ``prod``."""
    prod = np.multiply(a, b, out=prod)
    np.add(a, b, out=out)
    return np.subtract(out, prod, out=out)


def unit_form(t, chains):
    """Each unit's strength as the max (or sum) over its members' weighted AND chains of work
    rows (``chains[member]``: tuples of W rows): [atom, chain, unit] indices into W (padding:
    the row of ones for short chains, the row of zeros for short units) and the weights
    [chain, unit, 1], None where all are 1."""
    n_units, zero = len(t.unit_members) - 1, len(t.atom_row) + len(t.node_op)
    members = [range(t.unit_members[u], t.unit_members[u + 1]) for u in range(n_units)]
    per_unit = [[(c, float(t.member_weight[e])) for e in unit for c in chains[e]] for unit in members]
    arity = max((len(c) for slots in per_unit for c, _ in slots), default=1)
    depth = max((len(slots) for slots in per_unit), default=1)
    index = np.full((arity, depth, n_units), zero, dtype=np.intp)
    scale = np.zeros((depth, n_units, 1))
    for u, slots in enumerate(per_unit):
        for k, (c, wt) in enumerate(slots):
            index[:, k, u] = list(c) + [zero + 1] * (arity - len(c))
            scale[k, u, 0] = wt
    return index, None if not np.any(scale[index[0] != zero] != 1.0) else scale


def expression_program(t, o):
    """Output ``o``'s expression instructions (``lowered``'s ``expr_*``) as (its first
    instruction's id, [(op name, a, b, c, value)]), what ``run_expression`` runs."""
    first, last = int(t.output_exprs[o]), int(t.output_exprs[o + 1])
    program = [
        (EXPR_OPS[int(t.expr_op[k])], *(int(a) for a in t.expr_arg[k]), float(t.expr_value[k]))
        for k in range(first, last)
    ]
    return first, program


class Interpreter:
    """``Interpreter(tables, policies, integrate).evaluate(X, ws)`` (or ``.row(values, ws)``):
    ``policies`` an ``InputPolicies``, ``ws(name, *shape)`` scratch buffers (a ``Workspace``:
    fresh megabyte buffers per chunk cost more in page faults than the arithmetic).
    ``integrate(o, S, out)`` is exact mode's general case (``exact_per_row``) for output ``o``
    from its unit strengths S; None where the tables have no such output. Built once per kernel:
    the constructor turns the tables into the index arrays each call uses."""

    def __init__(self, t, policies, integrate=None):
        self.t, self.policies, self.integrate = t, policies, integrate
        # only far inputs (matlab policy) and shapes past triangles and trapezoids reach inf/0
        # limits, where numpy would warn about values that stay right; errstate costs 4 us a call
        curved = {SHAPES[int(s)] for s in t.row_shape} - {"triangle", "trapezoid"}
        self.errstate = bool(curved) or "matlab" in policies.policies
        codes = [int(c) for c in t.codes]
        self.and_prod, self.or_probor, self.impl_prod, self.aggregation, self.add, self.defuzzifier = codes
        self.aggregate = (np.maximum, np.add, _probor)[self.aggregation]
        self.n_rows, A, M = len(t.row_input), len(t.atom_row), len(t.node_op)
        self.A, self.n_work = A, A + M
        # membership rows, one stacked call per shape kind (points: one call per row)
        self.kinds, self.points = [], []
        p = t.row_params
        strict = (t.row_shape == SHAPES.index("triangle")) & (p[:, 0] < p[:, 1]) & (p[:, 1] < p[:, 2])
        self.triangles = None
        if strict.any():
            rows = np.flatnonzero(strict)
            a, b, c = (p[rows, k].reshape(-1, 1) for k in range(3))
            inputs = np.concatenate([t.row_input[rows], t.row_input[rows]]).astype(np.intp)
            self.triangles = (_rows(rows), inputs, np.concatenate([a, c]), np.concatenate([b - a, b - c]))
        for code in sorted({int(s) for s in t.row_shape[~strict]}):
            rows = np.flatnonzero((t.row_shape == code) & ~strict)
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
        for k, j in _runs(M, lambda k, j: t.node_level[j] == t.node_level[k] and t.node_op[j] == t.node_op[k]):
            op = NODE_OPS[int(t.node_op[k])]
            self.groups.append((A + k, A + j, op, _rows(t.node_a[k:j]), _rows(t.node_b[k:j]) if op != "not" else None))
        # unit strengths from their members' roots, and up to SMALL rows from their AND chains
        self.n_units = len(t.unit_members) - 1
        self.members = unit_form(t, [[(int(r),)] for r in t.member_root])
        chains = None if self.and_prod or self.add or not self.n_units else _chains(t, A, not self.or_probor)
        self.flat = None if chains is None else unit_form(t, chains)
        if self.flat is not None and self.flat[0].size > MAX_CHAIN_CELLS:
            self.flat = None
        # per output in evaluation order: the method for its kind and what it reads
        self.steps = []
        for o in t.output_order:
            kind, data = self._output(int(o))
            self.steps.append((getattr(self, "_" + kind), int(o), data))

    def _output(self, o):
        t = self.t
        kind = OUTPUT_KINDS[int(t.output_kind[o])]
        units = slice(int(t.output_units[o]), int(t.output_units[o + 1]))
        if kind == "grid":
            depth = max(1, int((t.cover_unit[o] != self.n_units).sum(axis=1).max()))
            cover = np.ascontiguousarray(t.cover_unit[o, :, :depth].T)
            mu = np.ascontiguousarray(t.cover_mu[o, :, :depth].T).reshape(depth, -1, 1)
            grid = t.grid[o].copy()
            runs = []  # runs of samples covered by the same units, each unit's memberships a column
            for k, j in _runs(len(grid), lambda k, j: np.array_equal(t.cover_unit[o, j], t.cover_unit[o, k])):
                units = [int(u) for u in t.cover_unit[o, k] if u != self.n_units]
                runs.append((k, j, units, [t.cover_mu[o, k:j, d].reshape(-1, 1).copy() for d in range(len(units))]))
            return kind, (cover, mu, grid, np.stack([grid, np.ones_like(grid)]), runs)
        if kind == "sugeno":
            return kind, (units, t.unit_level_coef[units], t.unit_level_const[units].reshape(-1, 1))
        if kind == "bands":
            n = units.stop - units.start
            p0, p1 = int(t.output_pairs[o]), int(t.output_pairs[o + 1])
            left, right = t.pair_left[p0:p1], t.pair_right[p0:p1]
            pairs = [  # one stacked minimum per run of pairs that reads no pair of the run
                (n + k, n + j, _rows(left[k:j]), _rows(right[k:j]))
                for k, j in _runs(p1 - p0, lambda k, j: left[j] < n + k and right[j] < n + k)
            ]
            b0, b1 = int(t.output_bands[o]), int(t.output_bands[o + 1])
            nb = b1 - b0
            coef = t.band_coef[b0:b1]
            degree = 3 if np.any(coef[:, :, 2]) else (2 if np.any(coef[:, :, 1]) else 1)  # powers the bands need
            coef = np.ascontiguousarray(coef[:, :, :degree].transpose(1, 2, 0).reshape(2, degree * nb))
            h0, width = t.band_h0[b0:b1].reshape(-1, 1), t.band_width[b0:b1].reshape(-1, 1)
            # (no offsets to take off, no widths to clip to: strengths are in [0, 1] already)
            band = (
                _rows(t.band_subset[b0:b1]),
                h0 if np.any(h0) else None,
                width if np.isfinite(width).any() else None,
            )
            return kind, (units, n + p1 - p0, pairs, band, coef, degree, float(t.band_center[o]))
        if kind == "expression":
            return kind, expression_program(t, o)
        return kind, units

    def _kit(self, B):
        """The buffers a call of B rows uses but for the DAG's and the closed forms' scratch, with
        their constant rows written: made once per workspace and width, since one
        ``ws(name, ...)`` lookup costs as much as a small numpy call."""
        form = self.flat if B <= SMALL and self.flat is not None else self.members
        W = np.empty((self.n_work + 2, B))  # atoms, antecedent nodes, then a row of zeros and one of ones
        W[self.n_work :] = [[0.0], [1.0]]
        strength = np.empty((self.n_units + 1, B))  # unit strengths, then a zero row (the covers' padding)
        strength[self.n_units] = 0.0
        MU = W if self.plain else np.empty((self.n_rows, B))
        FA = np.empty(form[0].shape + (B,))  # [atom, chain, unit, B]
        kit = {
            "form": form,
            "W": W,
            "MU": MU,
            "S:U": strength[: self.n_units],
            "MU:triangles": MU[self.triangles[0]] if self.triangles and isinstance(self.triangles[0], slice) else None,
            "LR": None if self.triangles is None else np.empty((len(self.triangles[1]), B)),
            "S": strength,
            "X": np.empty((len(self.policies.names), B)),  # for ``row``
            "OUT": np.empty((len(self.t.output_kind), B)),
            "FA": FA,
            "F": FA[0] if len(FA) == 1 else np.empty(FA.shape[1:]),  # [chain, unit, B]
            # short chains: the minimum as binary calls over these views (a reduce costs 3 of them)
            "FA:atoms": tuple(FA) if 1 < len(FA) <= SHORT_CHAIN else None,
        }
        for _, o, data in self.steps:
            if OUTPUT_KINDS[int(self.t.output_kind[o])] == "grid":
                cover, grid = data[0], data[2]
                # the aggregated set [S, B], the covering units' terms [D, S, B] (small batches
                # only), [moment, area] [2, B]
                H = np.empty(cover.shape + (B,)) if B <= SMALL else None
                kit[o] = (np.empty((len(grid), B)), H, np.empty((2, B)), None if H is None else tuple(H))
        return kit

    def evaluate(self, X, ws):
        """X [n_inputs, B] as given -> [B] for one output, else [B, n_outputs]: the input
        policies (raising ``InputError``), then ``CHUNK`` rows a call; the nan policy's rows NaN."""
        B, n_out = X.shape[1], len(self.t.output_kind)
        result = np.empty((B, n_out)) if n_out > 1 else np.empty(B)
        OUT = result.T if n_out > 1 else result.reshape(1, B)
        Xc, blank = self.policies.apply(NUMPY, X)
        for start in range(0, B, CHUNK):
            stop = start + CHUNK
            self._quiet(Xc[:, start:stop], OUT[:, start:stop], ws, ws.kit(min(B - start, CHUNK), self._kit))
        if blank is not None:
            OUT[:, blank] = np.nan
        return result

    def row(self, values, ws):
        """One row of floats -> a list of floats, one per output, the policies applied on floats
        (``InputPolicies.row``); None where the array form must answer."""
        xs = self.policies.row(values)
        if xs is None:
            return None
        kit = ws.kit(1, self._kit)
        X, OUT = kit["X"], kit["OUT"]
        X[:, 0] = xs
        self._quiet(X, OUT, ws, kit)
        return OUT.ravel().tolist()

    def _quiet(self, X, OUT, ws, kit):
        if not self.errstate:
            return self._evaluate(X, OUT, ws, kit)
        with np.errstate(all="ignore"):
            return self._evaluate(X, OUT, ws, kit)

    def _evaluate(self, X, OUT, ws, kit):
        B = X.shape[1]
        W, MU, strength = kit["W"], kit["MU"], kit["S"]
        if self.triangles is not None:
            rows, inputs, shift, slope = self.triangles
            x2 = X.take(inputs, axis=0, out=kit["LR"], mode="clip")
            if isinstance(rows, slice):
                triangles_strict(x2, shift, slope, kit["MU:triangles"])
            else:
                MU[rows] = triangles_strict(x2, shift, slope, x2[: len(inputs) // 2])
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
        index, scale = kit["form"]
        if index is self.members[0]:
            self._nodes(W, B, ws)
        FA, F, atoms = kit["FA"], kit["F"], kit["FA:atoms"]
        W.take(index, axis=0, out=FA, mode="clip")
        if atoms is not None:
            np.minimum(atoms[0], atoms[1], out=F)
            for more in atoms[2:]:
                np.minimum(F, more, out=F)
        elif len(FA) > 1:
            np.minimum.reduce(FA, axis=0, out=F)
        if scale is not None:
            np.multiply(F, scale, out=F)
        (np.add if self.add else np.maximum).reduce(F, axis=0, out=kit["S:U"])
        for step, o, data in self.steps:
            step(o, data, X, OUT, strength, ws, kit)
        return OUT

    def _nodes(self, W, B, ws):
        """Antecedent nodes level by level (the chains' form has none)."""
        for start, stop, op, a, b in self.groups:
            dst = W[start:stop]
            left = _gather(W, a, ws, "G0")
            if op == "not":
                np.subtract(1.0, left, out=dst)
                continue
            right = _gather(W, b, ws, "G1")
            if op == "max" or (op == "or" and not self.or_probor):
                np.maximum(left, right, out=dst)
            elif op == "or":
                _probor(left, right, dst, ws("T", stop - start, B))
            elif self.and_prod:
                np.multiply(left, right, out=dst)
            else:
                np.minimum(left, right, out=dst)

    def _constant(self, o, units, X, OUT, strength, ws, kit):
        OUT[o] = self.t.no_fire[o]

    def _grid(self, o, data, X, OUT, strength, ws, kit):
        cover, mu, grid, grid_ones, runs = data
        B = X.shape[1]
        AGG, H, ND, H_units = kit[o]  # the aggregated output set on the grid, ...
        implication = np.multiply if self.impl_prod else np.minimum
        if B > SMALL:
            self._grid_runs(runs, strength, AGG, implication, ws)
        else:
            self._grid_cover(cover, mu, strength, H, H_units, AGG, implication)
        name = DEFUZZIFIERS[self.defuzzifier]
        if name != "centroid":
            MATLAB_DEFUZZIFIERS[name](AGG, grid, self.t.no_fire[o], OUT[o])
            return
        if B == 1:
            np.matmul(grid_ones, AGG, out=ND)
        else:  # two matrix-vector products beat one [2, S] @ [S, B] and a column sum
            np.matmul(grid, AGG, out=ND[0])
            np.matmul(grid_ones[1], AGG, out=ND[1])
        self._centroid(ND, o, OUT)

    def _centroid(self, ND, o, OUT, center=None):
        """OUT[o] <- moment / area (+ ``center``) from ND [moment, area], or the no-fire value
        where the area is 0; one row on floats (a division on floats beats three calls)."""
        if OUT.shape[1] == 1:
            num, den = ND.ravel().tolist()
            OUT[o, 0] = (num / den if center is None else num / den + center) if den > 0.0 else self.t.no_fire[o]
            return
        OUT[o] = self.t.no_fire[o]
        fired = ND[1] > 0.0
        np.divide(ND[0], ND[1], out=OUT[o], where=fired)
        if center is not None:
            np.add(OUT[o], center, out=OUT[o], where=fired)

    def _grid_runs(self, runs, strength, AGG, implication, ws):
        """The output set run by run: one broadcast operation per covering unit, no gather."""
        widest = max([0] + [stop - start for start, stop, units, _ in runs if len(units) > 1])
        T = ws("T", widest, AGG.shape[1]) if widest else None
        for start, stop, units, mus in runs:
            if not units:
                AGG[start:stop] = 0.0
                continue
            implication(strength[units[0] : units[0] + 1], mus[0], out=AGG[start:stop])
            for u, m in zip(units[1:], mus[1:]):
                other = T[: stop - start]
                implication(strength[u : u + 1], m, out=other)
                self.aggregate(AGG[start:stop], other, out=AGG[start:stop])

    def _grid_cover(self, cover, mu, strength, H, H_units, AGG, implication):
        """The output set at every sample at once: the covering units' strengths gathered into
        H [covering unit, sample, B] (``H_units``: its rows, as views made once)."""
        strength.take(cover, axis=0, out=H, mode="clip")
        implication(H, mu, out=H)
        if len(H) == 1:
            AGG[...] = H[0]
        elif len(H) == 2 or self.aggregation == 2:  # a binary call costs a third of a reduce's
            self.aggregate(H_units[0], H_units[1], out=AGG)
            for more in H_units[2:]:
                self.aggregate(AGG, more, out=AGG)
        else:
            self.aggregate.reduce(H, axis=0, out=AGG)

    def _sugeno(self, o, data, X, OUT, strength, ws, kit):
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

    def _bands(self, o, data, X, OUT, strength, ws, kit):
        units, n_sub, pairs, (subset, h0, width), coef, degree, center = data
        n, B = units.stop - units.start, X.shape[1]
        SUB = ws("SUB", n_sub, B)  # unit strengths, then min over overlapping subsets
        SUB[:n] = strength[units]
        for start, stop, left, right in pairs:
            np.minimum(_gather(SUB, left, ws, "G0"), _gather(SUB, right, ws, "G1"), out=SUB[start:stop])
        nb = coef.shape[1] // degree
        if nb == 0:
            OUT[o] = self.t.no_fire[o]  # no term has any area in the range
            return
        P = ws("P", degree * nb, B)  # band offsets v, then v^2, v^3
        v = P[:nb]
        if isinstance(subset, slice):
            v[...] = SUB[subset]
        else:
            SUB.take(subset, axis=0, out=v, mode="clip")
        if h0 is not None:
            np.subtract(v, h0, out=v)
            np.maximum(v, 0.0, out=v)
        if width is not None:
            np.minimum(v, width, out=v)
        if degree >= 2:
            np.multiply(v, v, out=P[nb : 2 * nb])
        if degree >= 3:
            np.multiply(P[nb : 2 * nb], v, out=P[2 * nb :])
        self._centroid(np.matmul(coef, P, out=ws("ND", 2, B)), o, OUT, center)  # [moment about the centre, area]

    def _rows(self, o, units, X, OUT, strength, ws, kit):
        if self.integrate is None:
            raise ValueError("this module has no per-row integration for exact mode; use defuzz='matlab'")
        self.integrate(o, strength[units], OUT[o])

    def _expression(self, o, data, X, OUT, strength, ws, kit):
        OUT[o] = run_expression(data, X, OUT, NUMPY, np.float64)  # numpy scalars: NaN, not complex


def run_expression(data, X, OUT, xp, number):
    """An expression output's instructions (``lowered``'s ``expr_op``, ``expr_arg``,
    ``expr_value``) over the array namespace ``xp``: numpy's here and in the standalone module,
    the torch backend's there, whose ``number`` makes a tensor of a constant."""
    first, program = data
    values = []
    for op, a, b, c, value in program:
        if op == "number":
            v = number(value)
        elif op == "input":
            v = X[a]
        elif op == "output":
            v = OUT[a]
        else:
            a, b, c = (values[i - first] if i >= 0 else None for i in (a, b, c))
            v = _EXPRESSION_OPS[op](xp, a, b, c)
        values.append(v)
    return values[-1]


_EXPRESSION_OPS = {
    "negate": lambda xp, a, b, c: -a,
    "+": lambda xp, a, b, c: a + b,
    "-": lambda xp, a, b, c: a - b,
    "*": lambda xp, a, b, c: a * b,
    "/": lambda xp, a, b, c: a / b,
    "^": lambda xp, a, b, c: a**b,
    "abs": lambda xp, a, b, c: xp.abs(a),
    "sqrt": lambda xp, a, b, c: xp.sqrt(a),
    "exp": lambda xp, a, b, c: xp.exp(a),
    "log": lambda xp, a, b, c: xp.log(a),
    "tanh": lambda xp, a, b, c: xp.tanh(a),
    "min": lambda xp, a, b, c: xp.minimum(a, b),
    "max": lambda xp, a, b, c: xp.maximum(a, b),
    "clip": lambda xp, a, b, c: xp.minimum(xp.maximum(a, b), c),
}
