"""The torch interpreter over the lowered tables (``lowered.Tables``): the same system as
differentiable tensor code, float64 or float32.

Membership parameters are leaf tensors (``kernel.parameters()``, by ``(variable, term)`` in
``kernel.membership``), input terms' and output terms' alike, so a rulebook can be tuned by
gradient; inputs are differentiable too. So are the rule weights (``kernel.rule_weights``) of a
plan built with ``merge_rules=False``. The tables say what to compute; the parameters are read
from the leaves at each call, so the sampled and closed-form numbers the tables hold for the
output sets (``cover_mu``, the bands) are recomputed here from the output terms (``term_*``).

Vectorised as the numpy interpreter (``interpret_numpy``) is: membership rows one shape kind at a
time (``membership_array`` on ``TorchOps``), the antecedent DAG one (level, op) run at a time, unit
strengths by one padded reduce, the output set of all units on MATLAB's grid at once. Exact mode
is ``exact_per_row``'s code on ``TorchOps``, numpy's adaptive mesh included. torch is imported
only here.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch

from fuzzyc.compiler import exact_per_row, lowered
from fuzzyc.compiler import membership_array as mfa
from fuzzyc.compiler.defuzzify import MATLAB_DEFUZZIFIERS
from fuzzyc.compiler.input_policy import InputPolicies
from fuzzyc.compiler.interpret_numpy import _runs, check_names, expression_program, run_expression, unit_form
from fuzzyc.compiler.kernel import KernelInput, KernelOutput
from fuzzyc.compiler.lowered import DEFUZZIFIERS, NODE_OPS, OUTPUT_KINDS, SHAPES
from fuzzyc.compiler.plan import Plan

CHUNK = 4096
MEMBERSHIP_SHAPES = frozenset(mfa.FUNCTIONS)
"""The shapes the torch kernel evaluates (``fuzzyc fit`` refuses a term of any other)."""


class TorchOps:
    """The array operations the shapes of ``membership_array`` use, and the row-wise ones on
    [B, K] tensors that ``exact_per_row`` writes its code over (numpy: ``exact_per_row.NumpyRows``),
    for torch tensors of one dtype: Python numbers become tensors of that dtype, so float32 stays
    float32."""

    def __init__(self, dtype):
        self.dtype = dtype
        self._constants: dict[float, torch.Tensor] = {}  # 0.0, 0.5, 1.0: made once, read only

    def _t(self, v):
        if isinstance(v, torch.Tensor):
            return v
        found = self._constants.get(v)
        if found is None:
            found = self._constants[v] = torch.tensor(float(v), dtype=self.dtype)
        return found

    def where(self, c, a, b):
        return torch.where(c, self._t(a), self._t(b))

    def minimum(self, a, b):
        return torch.minimum(self._t(a), self._t(b))

    def maximum(self, a, b):
        return torch.maximum(self._t(a), self._t(b))

    exp = staticmethod(torch.exp)
    abs = staticmethod(torch.abs)
    # for expression outputs
    sqrt, log, tanh = staticmethod(torch.sqrt), staticmethod(torch.log), staticmethod(torch.tanh)
    logistic = staticmethod(torch.sigmoid)  # its backward stays finite where exp overflows

    safe = staticmethod(lambda d: torch.where(d == 0, torch.ones_like(d), d))  # as ``NumpyOps.safe``

    @staticmethod
    def clip(x, lo, hi):
        return torch.clamp(x, lo, hi)

    def interp(self, x, xs, ys):
        """Piecewise-linear through (xs, ys), constant beyond the ends (segment by segment:
        ``points`` terms are rare, and torch has no interp)."""
        y = torch.zeros_like(x) + ys[0]
        for i in range(len(xs) - 1):
            inside = (x >= xs[i]) & (x <= xs[i + 1])
            t = (x - xs[i]) / self.safe(xs[i + 1] - xs[i])
            y = torch.where(inside, ys[i] + (ys[i + 1] - ys[i]) * t, y)
        return torch.where(x >= xs[-1], ys[-1] + 0 * x, y)

    isfinite = staticmethod(torch.isfinite)
    rowsum = staticmethod(lambda x: x.sum(dim=1))
    rowmax = staticmethod(lambda x: x.amax(dim=1, keepdim=True))
    rowmin = staticmethod(lambda x: x.amin(dim=1, keepdim=True))
    rowany = staticmethod(lambda x: x.any(dim=1))
    cumsum = staticmethod(lambda x: torch.cumsum(x, dim=1))
    cat = staticmethod(lambda xs: torch.cat(xs, dim=1))
    sort = staticmethod(lambda x: torch.sort(x, dim=1).values)
    rows = staticmethod(lambda v, B: v.expand(B, -1))
    first = staticmethod(lambda mask: torch.argmax(mask.to(torch.int8), dim=1))
    pick = staticmethod(lambda x, k: x.gather(1, (k % x.shape[1])[:, None])[:, 0])
    index = staticmethod(lambda v: torch.as_tensor(np.asarray(v, dtype=np.int64)))
    values = staticmethod(lambda p: p.detach().tolist())
    detach = staticmethod(lambda x: x.detach())
    numpy = staticmethod(lambda x: x.detach().cpu().numpy())

    def vector(self, values):
        return torch.stack([self._t(v) for v in values])

    def array(self, v):
        return torch.as_tensor(np.asarray(v, dtype=np.float64), dtype=self.dtype)


_long = TorchOps.index


def _by_shape(codes, keys):
    """Rows grouped by shape kind: [(shape name, positions, their keys)], and the order that puts
    the groups' concatenated columns back in row order (None where it already is)."""
    groups, order = [], []
    for code in sorted({int(c) for c in codes}):
        rows = [r for r, c in enumerate(codes) if int(c) == code]
        if SHAPES[code] == "points":  # a variable number of parameters: one group per row
            groups.extend(("points", [r], [keys[r]]) for r in rows)
        else:
            groups.append((SHAPES[code], rows, [keys[r] for r in rows]))
        order.extend(rows)
    back = np.argsort(order)
    return groups, None if np.array_equal(back, np.arange(len(back))) else _long(back)


class TorchKernel:
    """``kernel(X)`` or ``kernel(**tensors)`` like the numpy Kernel; returns a tensor. Built once
    per kernel: the constructor turns the tables into the index tensors each call uses."""

    def __init__(self, plan: Plan, defuzz: str = "matlab", dtype=None, requires_grad: bool = True):
        self.plan, self.defuzz, self.backend = plan, defuzz, "torch"
        self.dtype = dtype or torch.float64
        self._ops = TorchOps(self.dtype)
        self.inputs = tuple(KernelInput(i.name, i.signal, i.range, i.policy) for i in plan.inputs)
        self.outputs = tuple(KernelOutput(o.name, o.range) for o in plan.outputs)
        self.source = None
        self._names = tuple(i.name for i in plan.inputs)
        self._policies = pol = InputPolicies.from_plan(plan)
        self._policy_bounds = tuple(self._ops.array(b) for b in (pol.lo, pol.clip_lo, pol.clip_hi))
        t = self.tables = lowered.tables(plan, defuzz)
        codes = [int(c) for c in t.codes]
        self.and_prod, self.or_probor, self.impl_prod, self.aggregation, self.add, self.defuzzifier = codes
        # Leaves: the input terms the rules read (their shapes as the plan has them: ``row_params``
        # holds the compiled loop's form of a triangle shoulder), then the output terms units use.
        # Evaluation reads ``self.membership[key]``, so replacing an entry evaluates other parameters.
        self.membership: dict[tuple[str, str], torch.Tensor] = {}

        def leaf(key, values):
            if key not in self.membership:
                self.membership[key] = torch.tensor(values, dtype=self.dtype, requires_grad=requires_grad)
            return key

        row_keys = [leaf((plan.inputs[r.input].name, r.term), [float(v) for v in r.shape.params()]) for r in plan.rows]
        term_keys = [(out.name, term.name) for out in plan.fuzzy_outputs for term in out.terms]  # ``term_*`` order
        for r in t.unit_term:
            leaf(term_keys[r], [float(v) for v in t.term_params[r, : t.term_n_params[r]]])
        self._unit_keys = [term_keys[int(r)] for r in t.unit_term]
        # membership rows, one stacked call per shape kind, then atoms
        self._kinds, self._row_order = _by_shape(t.row_shape, row_keys)
        self._kind_inputs = [_long(t.row_input[rows]) for _, rows, _ in self._kinds]
        A, M = len(t.atom_row), len(t.node_op)
        self._plain = A == len(t.row_input) and np.array_equal(t.atom_row, np.arange(A))
        self._atom_row = _long(t.atom_row)
        self._power = self._ops.array(t.atom_power).reshape(-1, 1) if np.any(t.atom_power != 1.0) else None
        self._negated = torch.as_tensor(t.atom_negated != 0).reshape(-1, 1) if np.any(t.atom_negated) else None
        # antecedent nodes: runs of one (level, op), each one stacked operation
        self._groups = []
        for k, j in _runs(M, lambda k, j: t.node_level[j] == t.node_level[k] and t.node_op[j] == t.node_op[k]):
            op = NODE_OPS[int(t.node_op[k])]
            self._groups.append((op, _long(t.node_a[k:j]), _long(t.node_b[k:j]) if op != "not" else None))
        # unit strengths: members [slot, unit] padded to the largest unit with the zero row after the work rows
        self.n_units = len(t.unit_members) - 1
        (index,), scale = unit_form(t, [[(int(r),)] for r in t.member_root])
        self._member_index = _long(index)
        self._member_scale = None if scale is None else self._ops.array(scale)
        # rule weights as one leaf tensor where every member is one rule (merge_rules=False);
        # merged plans keep their weights as constants
        self.rule_weights = None
        if all(o.unit_rules is not None for o in plan.fuzzy_outputs):
            weights = [r.weight for r in plan.rules]
            self.rule_weights = torch.tensor(weights, dtype=self.dtype, requires_grad=requires_grad)
            rules = np.zeros_like(index)  # padding reads rule 0, times the zero row's 0
            rules.T[index.T != A + M] = t.member_rule  # members in unit order, as the mask reads them
            self._member_rule = _long(rules)
        self._exact_tables = exact_per_row.tables(plan) if defuzz == "exact" else {}
        self._units = [slice(int(a), int(b)) for a, b in zip(t.output_units[:-1], t.output_units[1:])]
        self._steps = [self._output(int(o)) for o in t.output_order]

    def _output(self, o):
        """(method, output, what it reads) for output ``o``."""
        t = self.tables
        kind = OUTPUT_KINDS[int(t.output_kind[o])]
        units = self._units[o]
        if kind != "expression" and units.stop == units.start:
            return self._constant, o, None
        keys = self._unit_keys[units]
        shapes = [SHAPES[int(t.term_shape[r])] for r in t.unit_term[units]]
        if kind == "expression":
            return self._expression, o, expression_program(t, o)
        if kind == "sugeno":
            return self._sugeno, o, (units, keys, [s == "linear" for s in shapes])
        data = (units, _by_shape(t.term_shape[t.unit_term[units]], keys), shapes, keys)
        if kind == "grid":
            singletons = [u for u, s in enumerate(shapes) if s == "singleton"]
            return self._grid, o, (*data, self._ops.array(t.grid[o]), singletons)
        return self._exact, o, data  # bands or rows: the closed form needs the terms' vertices here

    def parameters(self):
        return list(self.membership.values())

    def __repr__(self):
        return f"<fuzzyc TorchKernel {self.plan.name!r}, {self.defuzz}>"

    # --- binding and policies ---

    def __call__(self, *args, **signals):
        Xp, blank = self._bind(args, signals)
        outs = [self._evaluate(Xp[:, s : s + CHUNK]) for s in range(0, Xp.shape[1], CHUNK)]
        Y = torch.cat(outs, dim=0) if outs else torch.zeros((0, len(self.outputs)), dtype=self.dtype)
        if bool(blank.any()):
            Y = torch.where(blank[:, None], torch.full_like(Y, float("nan")), Y)
        return Y[:, 0] if len(self.outputs) == 1 else Y

    def unit_strengths(self, *args, **signals):
        """(inputs after their policies [B, n], rows the 'nan' policy blanks [B], {fuzzy output
        index: unit strengths [B, units]}): what a Sugeno output's consequents are weighted by
        (ANFIS's least-squares step)."""
        Xp, blank = self._bind(args, signals)
        S = self._strengths(Xp)
        units = {o.index: self._units[o.index] for o in self.plan.fuzzy_outputs}
        return Xp.T, blank, {j: S[u].T for j, u in units.items() if u.stop > u.start}

    def _bind(self, args, signals):
        """Inputs as one tensor [n, B] after the range policies, and the rows the 'nan' policy blanks."""
        if args and signals:
            raise TypeError("pass either one tensor X of shape [B, n_inputs] or keyword tensors, not both")
        n = len(self._names)
        if args:
            X = torch.as_tensor(args[0], dtype=self.dtype)
            if X.ndim != 2 or X.shape[1] != n:
                raise ValueError(f"X must have shape [B, {n}] (inputs: {', '.join(self._names)}), got {tuple(X.shape)}")
        else:
            check_names(self._names, signals)
            cols = [torch.as_tensor(signals[k], dtype=self.dtype) for k in self._names]
            cols = torch.broadcast_tensors(*cols)
            X = torch.stack([c.reshape(-1) for c in cols], dim=1)
        Xp, blank = self._policies.apply(self._ops, X.T, self._policy_bounds)
        return Xp, torch.zeros(X.shape[0], dtype=torch.bool) if blank is None else blank

    # --- evaluation: X [n, B] after the policies ---

    def _shapes(self, groups, x):
        """Membership of each group's rows at x ([rows, B] per group, or one shared [P, 1]) ->
        [rows, ...], rows in the order the groups were made from."""
        kinds, back = groups
        vals = []
        for (name, rows, keys), xs in zip(kinds, x):
            params = torch.stack([self.membership[k] for k in keys], dim=0)[:, :, None]  # [rows, k, 1]
            vals.append(mfa.FUNCTIONS[name](self._ops, xs, *params.unbind(1)).expand(len(rows), -1))
        out = torch.cat(vals, dim=0) if len(vals) > 1 else vals[0]
        return out if back is None else out[back]

    def _strengths(self, X):
        """Unit strengths [U, B]: memberships, atoms, the antecedent nodes, each unit's members."""
        B = X.shape[1]
        if len(self._kinds):
            W = self._shapes((self._kinds, self._row_order), [X[inputs] for inputs in self._kind_inputs])
        else:
            W = torch.zeros((0, B), dtype=self.dtype)
        if not self._plain:
            W = W[self._atom_row]
        if self._power is not None:
            W = W**self._power
        if self._negated is not None:
            W = torch.where(self._negated, 1.0 - W, W)
        for op, a, b in self._groups:
            left = W[a]
            if op == "not":
                val = 1.0 - left
            elif op == "max" or (op == "or" and not self.or_probor):
                val = torch.maximum(left, W[b])
            elif op == "or":
                right = W[b]
                val = left + right - left * right
            elif self.and_prod:
                val = left * W[b]
            else:
                val = torch.minimum(left, W[b])
            W = torch.cat([W, val], dim=0)
        if not self.n_units:
            return W[:0]
        F = torch.cat([W, torch.zeros((1, B), dtype=self.dtype)], dim=0)[self._member_index]  # [slot, U, B]
        if self.rule_weights is not None:  # each member's own rule's weight (padding: 0 already)
            F = F * self.rule_weights[self._member_rule][:, :, None]
        elif self._member_scale is not None:
            F = F * self._member_scale
        return F.sum(dim=0) if self.add else F.amax(dim=0)

    def _evaluate(self, X):
        S = self._strengths(X)
        OUT = [None] * len(self.outputs)
        for step, o, data in self._steps:
            OUT[o] = step(o, data, X, S, OUT)
        return torch.stack(OUT, dim=1)

    def _no_fire(self, o, B):
        return torch.full((B,), float(self.tables.no_fire[o]), dtype=self.dtype)

    def _constant(self, o, data, X, S, OUT):
        return self._no_fire(o, X.shape[1])

    def _unit_mu(self, groups, Y):
        """Each unit's membership at points Y [..., P] -> [..., units, P]."""
        flat = Y.reshape(1, -1)
        mu = self._shapes(groups, [flat] * len(groups[0]))  # [units, N]
        return mu.reshape(mu.shape[0], *Y.shape).movedim(0, -2)

    def _aggregate(self, S, M):
        """S [B, U], M [B or 1, U, P] -> aggregated set [B, P]: max and sum by one reduce over
        the units (a fold costs 10-30 % more), probabilistic OR folded as numpy folds it."""
        if self.aggregation == 2:
            return exact_per_row.aggregate(self._ops, S, M.unbind(1), self.impl_prod, "probor")
        V = S[:, :, None] * M if self.impl_prod else torch.minimum(S[:, :, None], M)
        return V.amax(dim=1) if self.aggregation == 0 else V.sum(dim=1)

    def _grid(self, o, data, X, S, OUT):
        units, groups, _, keys, grid, singletons = data
        M = self._unit_mu(groups, grid)  # [U, G]
        if singletons:  # a singleton is a spike at its nearest sample
            at = torch.stack([self.membership[keys[u]][0] for u in singletons]).detach()
            spikes = torch.zeros((len(singletons), len(grid)), dtype=self.dtype)
            spikes[torch.arange(len(singletons)), torch.argmin(torch.abs(grid[None, :] - at[:, None]), dim=1)] = 1.0
            M = M.index_copy(0, _long(singletons), spikes)
        AGG = self._aggregate(S[units].T, M[None])  # [B, G]
        method = DEFUZZIFIERS[self.defuzzifier]
        no_fire = self._no_fire(o, X.shape[1])
        if method == "centroid":
            value, fired = exact_per_row.centre(self._ops, AGG @ grid, AGG.sum(dim=1), 0.0)
            return torch.where(fired, value, no_fire)
        res = np.empty(AGG.shape[0])  # read off the grid in numpy: no gradient
        MATLAB_DEFUZZIFIERS[method](AGG.detach().numpy().T, grid.numpy(), float(self.tables.no_fire[o]), res)
        return torch.as_tensor(res, dtype=self.dtype)

    def _sugeno(self, o, data, X, S, OUT):
        units, keys, linear = data
        Z = torch.stack(
            [
                X.T @ self.membership[k][:-1] + self.membership[k][-1]
                if lin
                else self.membership[k][0].expand(X.shape[1])
                for k, lin in zip(keys, linear)
            ]
        )  # each unit's output level [U, B]
        S = S[units]
        num, den = (S * Z).sum(dim=0), S.sum(dim=0)
        value = num if DEFUZZIFIERS[self.defuzzifier] == "wtsum" else num / self._ops.safe(den)
        return torch.where(den != 0, value, self._no_fire(o, X.shape[1]))

    def _expression(self, o, data, X, S, OUT):
        value = run_expression(data, X, OUT, self._ops, lambda v: torch.tensor(v, dtype=torch.float64))
        return value + torch.zeros(X.shape[1], dtype=self.dtype)

    def _exact(self, o, data, X, S, OUT):
        """Exact mode through ``exact_per_row``'s code on ``TorchOps``: the closed forms between
        breakpoints of piecewise-linear sets, numpy's adaptive mesh for the others."""
        units, groups, shapes, keys = data
        S, t = S[units].T, self._exact_tables[o]  # [B, U]
        params = [self.membership[k] for k in keys]
        xp = self._ops
        if t.segments is not None:
            segments = exact_per_row.segments(xp, shapes, params, t.lo, t.hi)
            P = exact_per_row.breakpoints(xp, S, segments, t.lo, t.hi, not self.impl_prod, self.aggregation == 0)
            value, fired = exact_per_row.pieces_value(xp, lambda Y: self._aggregate(S, self._unit_mu(groups, Y)), P, t)
            return torch.where(fired, value, self._no_fire(o, X.shape[1]))
        # the mesh is built on the current parameters' values, detached: where a mesh interval
        # starts changes no integral, so the gradient flows through the integrand alone
        current = []
        for s, prm in zip(t.shapes, params):
            values = [float(v) for v in prm.detach().tolist()]
            current.append(s if values == [float(v) for v in s.params()] else s.from_params(values))
        t = dataclasses.replace(t, shapes=tuple(current))
        S_np = S.detach().cpu().numpy().astype(float)
        a, h, f = exact_per_row.adaptive(S_np, t)
        if t.defuzzifier in exact_per_row.MAX_SET:  # positions on the set, read in numpy: no gradient
            value, fired = (torch.as_tensor(v) for v in exact_per_row.mesh_max_set(S_np, t, a, h, f))
        else:
            pts = self._ops.array(a[:, None] + h[:, None] * exact_per_row.FIVE)  # [K, 5]
            f = self._aggregate(S, self._unit_mu(groups, pts.reshape(-1))[None]).reshape(S.shape[0], *pts.shape)
            value, fired = exact_per_row.mesh_value(xp, self._ops.array(a), self._ops.array(h), f, t)
        return torch.where(fired, value.to(self.dtype), self._no_fire(o, X.shape[1]))
