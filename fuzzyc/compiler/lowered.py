"""The lowered form: a plan as flat tables with named fields (``Tables``), for every rulebook the
model accepts. Two interpreters read it: the compiled loop (``loop_numba``, numba; block and row)
for the tables it covers (``loop_covers``), and the vectorised numpy interpreter
(``interpret_numpy``) for all of them, which ``fuzzyc compile -o`` embeds with the tables.

Why tables and a generic interpreter: numba compiles the loop once per machine (``cache=True``),
not once per rulebook, and the standalone module is the same interpreter text for every rulebook
with the tables as literals (nothing generated per rulebook but numbers).

Fields (``R`` membership rows, ``A`` atoms, ``M`` antecedent nodes, ``U`` units over all outputs,
``E`` unit members, ``S`` grid samples, ``D`` cover depth, ``n`` inputs, ``m`` outputs):

``row_input``, ``row_shape``, ``row_params`` [R, P], ``row_n_params`` [R]
    One membership degree per row: shape ``SHAPES[row_shape]`` of input ``row_input`` with its
    first ``row_n_params`` parameters, MATLAB order, zero padded (``P`` is 4, or the longest
    ``points`` list). A triangle shoulder the input cannot pass (its policy keeps values in
    range and the shoulder sits at the range's end) is stored as a slope that stays >= 1 there:
    the same values, and the loop's one-division form applies.
``atom_row``, ``atom_power``, ``atom_negated`` [A]
    ``x is [not] [hedges] t``: ``mu[atom_row] ** atom_power``, then ``1 - .`` where negated.
``node_op``, ``node_a``, ``node_b``, ``node_level`` [M]
    Antecedent nodes (``NODE_OPS``) over ids: atoms ``0..A-1``, then nodes ``A..A+M-1``;
    ``node_b`` is -1 for ``not``. Nodes are ordered by level (a node's children are on lower
    levels), then by op, so each run of one (level, op) is one stacked operation.
``codes``
    ``and`` (0 min, 1 prod), ``or`` (0 max, 1 probor), implication (0 min, 1 prod),
    aggregation (0 max, 1 sum, 2 probor), how a unit combines its members (0 max, 1 add), and
    the defuzzifier (``DEFUZZIFIERS`` index); ``loop_numba`` names the positions.
``output_kind`` [m], ``output_order`` [m]
    How each output is computed (``OUTPUT_KINDS``), and the order outputs are computed in
    (an expression output after the outputs it reads).
``output_units`` [m + 1], ``unit_members`` [U + 1], ``member_root``, ``member_weight`` [E]
    Offsets: output ``o``'s units are ``output_units[o]:output_units[o + 1]``, unit ``u``'s members
    ``unit_members[u]:unit_members[u + 1]``; a unit's strength is ``combine(weight * firing)``
    over its members (antecedent ids).
``member_rule`` [E]
    The rule behind each member, -1 where rules were merged (then a member may stand for several
    rules): the torch kernel of an unmerged plan weighs a member by ``rule_weights[member_rule]``.
``term_shape``, ``term_params`` [T, Q], ``term_n_params`` [T], ``unit_term`` [U]
    Every term of the fuzzy outputs, output by output, as the rows: shape ``SHAPES[term_shape]``
    (``constant`` and ``linear`` for Sugeno) with its first ``term_n_params`` parameters, MATLAB
    order, zero padded; ``unit_term`` is each unit's term. What the sampled and closed-form fields
    below are computed from: the torch kernel recomputes them from these, so the output terms'
    parameters stay differentiable.
``cover_unit``, ``cover_mu`` [m, S, D], ``grid`` [m, S]
    The sampled output sets (``grid`` kind): at each grid sample the units whose membership is
    nonzero there and that membership, padded with unit ``U`` (strength 0) and 0.
``no_fire`` [m]
    An output's value where no rule fires (NaN for expression outputs).
``unit_level_coef`` [U, n], ``unit_level_const`` [U]
    Sugeno: each unit's output level, ``coef @ x + const`` (a constant term has zero coefficients).
``output_pairs`` [m + 1], ``pair_left``, ``pair_right``
    Exact mode's closed form (``bands`` kind): an output's subset rows after its unit rows,
    each ``min(sub[pair_left], sub[pair_right])`` (indices into that output's units then pairs).
``output_bands`` [m + 1], ``band_subset``, ``band_h0``, ``band_width``, ``band_coef`` [., 2, 3], ``band_center`` [m]
    Its bands: ``v = clip(sub[band_subset] - band_h0, 0, band_width)``; moment about
    ``band_center`` and area are ``sum band_coef[b, :, d] * v^(d+1)`` (``exact_closed_form``).
``output_exprs`` [m + 1], ``expr_op``, ``expr_arg`` [K, 3], ``expr_value`` [K]
    Expression outputs as instructions, each output's a run of them ending in its value:
    ``EXPR_OPS[expr_op]`` over earlier instructions ``expr_arg`` (or, for ``input``/``output``,
    that index; for ``number``, ``expr_value``). Inputs are read after their policy.

Exact mode's general case (kind ``rows``) is integrated by ``exact_per_row`` on the output's unit
strengths; its tables hold term shapes, so the interpreter takes it as a function.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from fuzzyc import expression as ex
from fuzzyc.compiler import defuzzify as dz
from fuzzyc.compiler import exact_closed_form as exact
from fuzzyc.compiler.plan import ExpressionOutputPlan, Plan

SHAPES = (
    "triangle",
    "trapezoid",
    "gaussian",
    "gaussian2",
    "bell",
    "sigmoid",
    "dsigmoid",
    "psigmoid",
    "s",
    "z",
    "pi",
    "singleton",
    "linear_s",
    "linear_z",
    "points",
    "constant",
    "linear",
)
"""Membership shapes; ``constant`` and ``linear`` are Sugeno output terms only."""
LOOP_SHAPES = frozenset(range(SHAPES.index("points")))
"""The shapes the compiled loop has a scalar form of (all but ``points``)."""
NODE_OPS = ("and", "or", "not", "max")
DEFUZZIFIERS = ("centroid", "bisector", "mom", "som", "lom", "wtaver", "wtsum")
OUTPUT_KINDS = ("constant", "grid", "sugeno", "bands", "rows", "expression")
CONSTANT, GRID, SUGENO, BANDS, ROWS, EXPRESSION = range(len(OUTPUT_KINDS))
EXPR_OPS = (
    "number",
    "input",
    "output",
    "negate",
    "+",
    "-",
    "*",
    "/",
    "^",
    "abs",
    "sqrt",
    "exp",
    "log",
    "tanh",
    "min",
    "max",
    "clip",
)

BLOCK = 128
"""Rows per pass of the compiled loop: each stage runs over a block of rows in its innermost
loop, so the compiler can use SIMD lanes across rows; the block's scratch (a few hundred rows of
doubles) stays in L1/L2."""


class Tables(NamedTuple):
    """The plan as flat arrays; every field is described in the module docstring."""

    row_input: np.ndarray
    row_shape: np.ndarray
    row_params: np.ndarray
    row_n_params: np.ndarray
    atom_row: np.ndarray
    atom_power: np.ndarray
    atom_negated: np.ndarray
    node_op: np.ndarray
    node_a: np.ndarray
    node_b: np.ndarray
    node_level: np.ndarray
    codes: np.ndarray
    output_kind: np.ndarray
    output_order: np.ndarray
    output_units: np.ndarray
    unit_members: np.ndarray
    member_root: np.ndarray
    member_weight: np.ndarray
    member_rule: np.ndarray
    term_shape: np.ndarray
    term_params: np.ndarray
    term_n_params: np.ndarray
    unit_term: np.ndarray
    cover_unit: np.ndarray
    cover_mu: np.ndarray
    grid: np.ndarray
    no_fire: np.ndarray
    unit_level_coef: np.ndarray
    unit_level_const: np.ndarray
    output_pairs: np.ndarray
    pair_left: np.ndarray
    pair_right: np.ndarray
    output_bands: np.ndarray
    band_subset: np.ndarray
    band_h0: np.ndarray
    band_width: np.ndarray
    band_coef: np.ndarray
    band_center: np.ndarray
    output_exprs: np.ndarray
    expr_op: np.ndarray
    expr_arg: np.ndarray
    expr_value: np.ndarray


def _i64(v, shape=None):
    a = np.ascontiguousarray(v, dtype=np.int64)
    return a.reshape(shape) if shape is not None else a


def _f64(v, shape=None):
    a = np.ascontiguousarray(v, dtype=np.float64)
    return a.reshape(shape) if shape is not None else a


def _parameter_rows(shapes):
    """Shapes' parameters, MATLAB order, as zero-padded rows [len(shapes), max(4, longest)]
    and each row's count."""
    values = [[float(v) for v in s.params()] for s in shapes]
    params = np.zeros((len(values), max([4] + [len(v) for v in values])))
    for r, v in enumerate(values):
        params[r, : len(v)] = v
    return params, _i64([len(v) for v in values])


def _widen_shoulders(plan, params) -> None:
    """A triangle's shoulder the input never passes (its policy keeps values in range and the
    shoulder sits at or beyond the range's end) made a slope that stays >= 1 there, in
    ``params`` [rows, .]: the toolbox's values exactly, and the loop's one-division form applies."""
    for r, row in enumerate(plan.rows):
        a, b, c = params[r, :3]
        inp = plan.inputs[row.input]
        left, right = a == b, b == c
        if row.shape.type != "triangle" or inp.policy == "matlab" or not a <= b <= c or left == right:
            continue
        if left and a <= inp.lo:
            params[r, 0] = a - 1.0
        elif right and c >= inp.hi:
            params[r, 2] = c + 1.0


def _bands(plan: Plan, out, shapes):
    """Exact mode's closed form for this output, or None (then ``exact_per_row``)."""
    if plan.defuzzifier != "centroid" or not shapes:
        return None
    if plan.implication == "min" and plan.aggregation == "max":
        return exact.min_max_bands(shapes, out.lo, out.hi)
    if plan.implication == "prod" and plan.aggregation == "sum":
        return exact.linear_bands(shapes, out.lo, out.hi)
    return None


def _expression(e, plan: Plan, ops: list, args: list, values: list) -> int:
    """Append ``e``'s instructions; returns the id of the one holding its value."""

    def emit(op, a=-1, b=-1, c=-1, value=0.0):
        ops.append(EXPR_OPS.index(op))
        args.append((a, b, c))
        values.append(float(value))
        return len(ops) - 1

    if isinstance(e, ex.Number):
        return emit("number", value=e.value)
    if isinstance(e, ex.Negate) and isinstance(e.operand, ex.Number):  # a literal: -1 in x ^ -1 is a constant
        return emit("number", value=-e.operand.value)
    if isinstance(e, ex.Name):
        for inp in plan.inputs:  # a name is an input's before an output's
            if inp.name == e.name:
                return emit("input", inp.index)
        return emit("output", next(o.index for o in plan.outputs if o.name == e.name))
    if isinstance(e, ex.Negate):
        return emit("negate", _expression(e.operand, plan, ops, args, values))
    if isinstance(e, ex.Binary):
        a = _expression(e.left, plan, ops, args, values)
        return emit(e.op, a, _expression(e.right, plan, ops, args, values))
    if isinstance(e, ex.Call):
        ids = [_expression(a, plan, ops, args, values) for a in e.args]
        if e.function in ("min", "max"):
            acc = ids[0]
            for i in ids[1:]:
                acc = emit(e.function, acc, i)
            return acc
        if e.function not in EXPR_OPS:
            raise ValueError(f"unknown function {e.function!r}")
        return emit(e.function, *ids)
    raise TypeError(type(e))


def tables(plan: Plan, defuzz: str) -> Tables:
    """The plan's tables (``defuzz``: ``matlab`` or ``exact``)."""
    n_in, n_out = len(plan.inputs), len(plan.outputs)
    params, n_params = _parameter_rows([r.shape for r in plan.rows])
    _widen_shoulders(plan, params)
    sugeno = plan.system == "sugeno"
    kinds, units_at, members_at, roots, weights, covers, grids, no_fire = [], [0], [0], [], [], [], [], []
    pairs_at, left, right, bands_at, subset, h0, band_width, coef, center = [0], [], [], [0], [], [], [], [], []
    exprs_at, expr_ops, expr_args, expr_values = [0], [], [], []
    term_shapes, member_rule, unit_term = [], [], []
    for out in plan.outputs:
        first = units_at[-1]  # an output's units are numbered on from the previous outputs'
        cover, grid, kind, bands = [[] for _ in range(plan.samples)], np.zeros(plan.samples), CONSTANT, None
        if isinstance(out, ExpressionOutputPlan):
            kind = EXPRESSION
            _expression(out.expression, plan, expr_ops, expr_args, expr_values)
            no_fire.append(np.nan)
            n_units = 0
        else:
            unit_term.extend(len(term_shapes) + t for t in out.unit_terms)  # numbered on from earlier outputs'
            term_shapes.extend(term.shape for term in out.terms)
            for u, (_, members) in enumerate(out.units):
                member_rule.extend(out.unit_rules[u] if out.unit_rules is not None else [-1] * len(members))
                roots.extend(root for root, _ in members)
                weights.extend(float(wt) for _, wt in members)
                members_at.append(len(roots))
            n_units = len(out.units)
            shapes = [out.terms[t].shape for t in out.unit_terms]
            if sugeno:
                kind = SUGENO if n_units else CONSTANT
            elif defuzz == "matlab":
                kind = GRID
                grid, mu = dz.grid_tables(plan, out)
                cover = [[(first + u, mu[u, i]) for u in np.flatnonzero(mu[:, i])] for i in range(mu.shape[1])]
            elif n_units:
                bands = _bands(plan, out, shapes)
                kind = ROWS if bands is None else BANDS
            no_fire.append(float(out.no_fire))
        if bands is not None:
            left.extend(bands.pair_left)
            right.extend(bands.pair_right)
            subset.extend(bands.subset)
            h0.extend(bands.h0)
            band_width.extend(bands.width)
            coef.extend(bands.coef)
        center.append(0.0 if bands is None else float(bands.center))
        pairs_at.append(len(left))
        bands_at.append(len(subset))
        exprs_at.append(len(expr_ops))
        units_at.append(first + n_units)
        covers.append(cover)
        grids.append(grid)
        kinds.append(kind)
    U = units_at[-1]
    depth = max([1] + [len(at) for cover in covers for at in cover])
    cover_unit = np.full((n_out, plan.samples, depth), U, dtype=np.int64)
    cover_mu = np.zeros((n_out, plan.samples, depth))
    for o, cover in enumerate(covers):
        for i, at in enumerate(cover):
            for d, (u, m) in enumerate(at):
                cover_unit[o, i, d], cover_mu[o, i, d] = u, m
    combine = 1 if sugeno or plan.aggregation == "sum" else 0
    codes = [
        0 if plan.and_ == "min" else 1,
        0 if plan.or_ == "max" else 1,
        0 if plan.implication == "min" else 1,
        {"max": 0, "sum": 1, "probor": 2}[plan.aggregation],
        combine,
        DEFUZZIFIERS.index(plan.defuzzifier),
    ]
    nodes = plan.nodes
    term_params, term_n_params = _parameter_rows(term_shapes)
    # Sugeno levels from the units' terms: linear (coefficients, then the constant) or constant
    level_coef, level_const = np.zeros((U, n_in)), np.zeros(U)
    if sugeno and U:
        P = term_params[unit_term]
        linear = np.array([term_shapes[r].type == "linear" for r in unit_term])
        level_coef[linear] = P[linear, :n_in]
        level_const = np.where(linear, P[:, n_in] if linear.any() else 0.0, P[:, 0])
    return Tables(
        row_input=_i64([r.input for r in plan.rows]),
        row_shape=_i64([SHAPES.index(r.shape.type) for r in plan.rows]),
        row_params=_f64(params),
        row_n_params=_i64(n_params),
        atom_row=_i64([a.row for a in plan.atoms]),
        atom_power=_f64([float(a.power) for a in plan.atoms]),
        atom_negated=_i64([1 if a.negated else 0 for a in plan.atoms]),
        node_op=_i64([NODE_OPS.index(n.op) for n in nodes]),
        node_a=_i64([n.children[0] for n in nodes]),
        node_b=_i64([n.children[1] if len(n.children) > 1 else -1 for n in nodes]),
        node_level=_i64(list(plan.node_levels)),
        codes=_i64(codes),
        output_kind=_i64(kinds),
        output_order=_i64(list(plan.order)),
        output_units=_i64(units_at),
        unit_members=_i64(members_at),
        member_root=_i64(roots),
        member_weight=_f64(weights),
        member_rule=_i64(member_rule),
        term_shape=_i64([SHAPES.index(s.type) for s in term_shapes]),
        term_params=term_params,
        term_n_params=term_n_params,
        unit_term=_i64(unit_term),
        cover_unit=cover_unit,
        cover_mu=cover_mu,
        grid=_f64(np.array(grids).reshape(n_out, plan.samples)),
        no_fire=_f64(no_fire),
        unit_level_coef=_f64(level_coef),
        unit_level_const=_f64(level_const),
        output_pairs=_i64(pairs_at),
        pair_left=_i64(left),
        pair_right=_i64(right),
        output_bands=_i64(bands_at),
        band_subset=_i64(subset),
        band_h0=_f64(h0),
        band_width=_f64(band_width),
        band_coef=_f64(coef, (len(subset), 2, 3)),
        band_center=_f64(center),
        output_exprs=_i64(exprs_at),
        expr_op=_i64(expr_ops),
        expr_arg=_i64(expr_args, (len(expr_ops), 3)),
        expr_value=_f64(expr_values),
    )


LOOP_KINDS = frozenset((CONSTANT, GRID, SUGENO, BANDS, EXPRESSION))
"""The output kinds the compiled loop computes: all but exact mode's integration row by row
(``rows``)."""


def loop_covers(t: Tables) -> bool:
    """Whether the compiled loop takes these tables: every output on the sampled grid (matlab
    mode, with a Mamdani defuzzifier), in exact mode's closed form, Sugeno, constant or an
    expression (no exact mode integrated row by row), and every row a shape with a scalar form
    in the loop."""
    kinds = {int(k) for k in t.output_kind}
    return (
        bool(kinds)
        and kinds <= LOOP_KINDS
        and all(int(s) in LOOP_SHAPES for s in t.row_shape)
        and (GRID not in kinds or int(t.codes[5]) < DEFUZZIFIERS.index("wtaver"))
    )


@functools.cache  # one compiled loop per process, every caller the same: not state
def loop():
    """The compiled loop (a batch function and a one-row function), or None without numba.
    Compiled (or read from numba's cache) on the first call, so ``import fuzzyc`` never
    imports numba."""
    try:
        from fuzzyc.compiler import loop_numba
    except (ImportError, RuntimeError) as error:  # no numba, or numba without a writable cache location
        import warnings

        # once per process (the result is cached): a kernel 5-10x slower must not be silent
        warnings.warn(
            f"fuzzyc: the compiled kernel loop is unavailable ({type(error).__name__}: "
            f"{(str(error).strip().splitlines() or [''])[0]}); rulebooks run on the numpy path, "
            "5-10x slower (pip install 'numba>=0.59')",
            RuntimeWarning,
            stacklevel=2,
        )
        return None
    return loop_numba.evaluate, loop_numba.evaluate_row
