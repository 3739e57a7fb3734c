"""Generated rulebooks for the property tests: hypothesis strategies, and samples drawn from
them once per session and shared by the tests that compare backends and modes.

Every rulebook drawn passes the checker, as ``fuzzyc.compile`` requires: an input interval where
no rule can fire gets the output a default (``uncovered-no-default`` otherwise), and a draw the
checker still rejects (two rules with one condition concluding different terms, a term never
inside its range) is drawn again.

    SAMPLE_SIZE rulebooks per sample (default 16; FUZZYC_GENERATED_RULEBOOKS=N for more)
"""

import functools
import os
import zlib

import numpy as np
from hypothesis import HealthCheck, Phase, given, seed, settings
from hypothesis import strategies as st
from stable_draws import code_constants_ignored

import fuzzyc
from fuzzyc import expression as ex
from fuzzyc.checker import check
from fuzzyc.membership import (
    Bell,
    DiffSigmoid,
    Gaussian,
    Gaussian2,
    LinearS,
    LinearZ,
    PiShape,
    Points,
    ProdSigmoid,
    Sigmoid,
    SShape,
    Trapezoid,
    Triangle,
    ZShape,
)
from fuzzyc.model import ExpressionOutput, FuzzyOutput, Input, Operators, Rulebook, Term
from fuzzyc.rules import And, Consequent, Is, Not, Or, Rule

SAMPLE_SIZE = int(os.environ.get("FUZZYC_GENERATED_RULEBOOKS", "16"))


@st.composite
def shapes(draw, lo, hi, smooth=True, pl=True):
    span = hi - lo
    # parameters as a person writes them (6 decimals): no subnormal or 1e-300 corner values
    u = lambda: round(draw(st.floats(lo - 0.2 * span, hi + 0.2 * span, allow_nan=False)), 6)  # noqa: E731
    kinds = (["triangle", "trapezoid", "points", "linear_s", "linear_z"] if pl else []) + (
        ["gaussian", "gaussian2", "bell", "sigmoid", "dsigmoid", "psigmoid", "s", "z", "pi"] if smooth else []
    )
    kind = draw(st.sampled_from(kinds))
    width = lambda: round(draw(st.floats(0.05 * span, 0.6 * span)), 6)  # noqa: E731
    if kind == "triangle":
        a, b, c = sorted([u(), u(), u()])
        if draw(st.booleans()):
            a = b  # a shoulder
        return Triangle(a=a, b=b, c=max(c, a + 1e-3 * span))  # zero width has no area: the checker's case
    if kind == "trapezoid":
        a, b, c, d = sorted([u(), u(), u(), u()])
        return Trapezoid(a=a, b=b, c=c, d=max(d, a + 1e-3 * span))
    if kind == "points":
        xs = sorted({round(u(), 6) for _ in range(draw(st.integers(2, 4)))})
        return Points(points=tuple((x, draw(st.floats(0, 1))) for x in xs))
    if kind == "gaussian":
        return Gaussian(sigma=width(), c=u())
    if kind == "gaussian2":
        c1, c2 = u(), u()  # c1 > c2 too, as MATLAB allows: the peak is then below 1
        return Gaussian2(sigma1=width(), c1=c1, sigma2=width(), c2=c2)
    if kind in ("linear_s", "linear_z"):
        a, b = sorted([u(), u()])
        if draw(st.booleans()):
            a = b  # the step MATLAB documents for a == b
        return (LinearS if kind == "linear_s" else LinearZ)(a=a, b=b)
    if kind == "bell":
        return Bell(a=width(), b=draw(st.floats(0.5, 4)), c=u())
    slope = lambda: draw(st.floats(1, 30) if draw(st.booleans()) else st.floats(-30, -1)) / span  # noqa: E731
    if kind == "sigmoid":
        return Sigmoid(a=slope(), c=u())
    if kind in ("dsigmoid", "psigmoid"):
        cls = DiffSigmoid if kind == "dsigmoid" else ProdSigmoid
        return cls(a1=abs(slope()), c1=u(), a2=abs(slope()) * (1 if kind == "dsigmoid" else -1), c2=u())
    a, b = sorted([u(), u()])
    if kind == "s":
        return SShape(a=a, b=b + 1e-3 * span)
    if kind == "z":
        return ZShape(a=a, b=b + 1e-3 * span)
    c, d = sorted([u(), u()])
    return PiShape(a=min(a, c), b=min(b, c), c=max(c, b), d=max(d, b) + 1e-3 * span)


@st.composite
def antecedents(draw, inputs, depth=0):
    kind = draw(st.sampled_from(["is", "is", "and", "or", "not"] if depth < 2 else ["is"]))
    if kind == "is":
        var = draw(st.sampled_from(inputs))
        return Is(
            variable=var.name,
            term=draw(st.sampled_from([t.name for t in var.terms])),
            hedges=tuple(draw(st.lists(st.sampled_from(["very", "somewhat", "extremely"]), max_size=2))),
            negated=draw(st.booleans()),
        )
    if kind == "not":
        return Not(item=draw(antecedents(inputs, depth + 1)))
    items = tuple(draw(st.lists(antecedents(inputs, depth + 1), min_size=2, max_size=3)))
    return And(items=items) if kind == "and" else Or(items=items)


@st.composite
def _rulebooks(draw, smooth_out=True, defuzzifiers=("centroid", "bisector", "mom", "som", "lom"), operators=True):
    n_in = draw(st.integers(1, 3))
    inputs = []
    for i in range(n_in):
        lo = round(draw(st.floats(-5, 5)), 3)
        hi = round(lo + draw(st.floats(0.5, 10)), 3)
        terms = tuple(Term(name=f"t{k}", membership=draw(shapes(lo, hi))) for k in range(draw(st.integers(1, 3))))
        inputs.append(
            Input(name=f"x{i}", range=(lo, hi), terms=terms, out_of_range=draw(st.sampled_from(["clip", "matlab"])))
        )
    lo = round(draw(st.floats(-2, 2)), 3)
    hi = round(lo + draw(st.floats(0.5, 4)), 3)
    out_terms = tuple(
        Term(name=f"o{k}", membership=draw(shapes(lo, hi, smooth=smooth_out))) for k in range(draw(st.integers(1, 4)))
    )
    output = FuzzyOutput(
        name="y", range=(lo, hi), terms=out_terms, default=draw(st.one_of(st.none(), st.floats(lo, hi)))
    )
    rules = tuple(
        Rule(
            antecedent=draw(antecedents(inputs)),
            consequents=(Consequent(variable="y", term=draw(st.sampled_from([t.name for t in out_terms]))),),
            weight=draw(st.sampled_from([1.0, 1.0, 0.5, 0.25])),
        )
        for _ in range(draw(st.integers(1, 6)))
    )
    ops = Operators(defuzzifier=draw(st.sampled_from(defuzzifiers)))
    if operators:
        ops = Operators(
            **{"and": draw(st.sampled_from(["min", "prod"])), "or": draw(st.sampled_from(["max", "probor"]))},
            implication=draw(st.sampled_from(["min", "prod"])),
            aggregation=draw(st.sampled_from(["max", "sum", "probor"])),
            defuzzifier=ops.defuzzifier,
        )
    rulebook = Rulebook(name="generated", operators=ops, inputs=tuple(inputs), outputs=(output,), rules=rules)
    if any(d.code == "uncovered-no-default" for d in check(rulebook)):
        output = output.model_copy(update={"default": draw(st.floats(lo, hi))})
        rulebook = rulebook.model_copy(update={"outputs": (output,)})
    return rulebook


def passes_checker(rulebook: Rulebook) -> bool:
    return not any(d.severity == "error" for d in check(rulebook))


def rulebooks(smooth_out=True, defuzzifiers=("centroid", "bisector", "mom", "som", "lom"), operators=True):
    """Mamdani rulebooks of 1 to 3 inputs, one output, 1 to 6 rules, every shape (outputs: only
    piecewise-linear ones unless ``smooth_out``), hedges, ``not``, ``and``/``or``, weights and,
    with ``operators``, every operator; each passes the checker."""
    return _rulebooks(smooth_out, defuzzifiers, operators).filter(passes_checker)


DRAWN_TOGETHER = 8
"""Rulebooks per Hypothesis example in ``sample``: more and a list often outgrows Hypothesis's
buffer for one example."""


@functools.cache
def sample(smooth_out: bool = True) -> tuple[Rulebook, ...]:
    """``SAMPLE_SIZE`` rulebooks, drawn the first time a test asks and shared from then on; the
    first ``k`` are the same for any ``SAMPLE_SIZE >= k``.

    Independent draws: lists of ``DRAWN_TOGETHER``, one Hypothesis example each, not one
    example a rulebook, as Hypothesis makes most later examples by mutating earlier ones (a third
    of them were near copies). Derandomised like every property test here, from seeds that are the
    call's arguments, and without Hypothesis's literals from the imported modules' source
    (``stable_draws``): the same rulebooks in every process, whatever it imported or drew before.
    ``HYPOTHESIS_PROFILE=explore`` draws afresh."""
    lists = -(-SAMPLE_SIZE // DRAWN_TOGETHER)
    return tuple(rulebook for k in range(lists) for rulebook in _drawn_together(smooth_out, k))[:SAMPLE_SIZE]


def _drawn_together(smooth_out: bool, k: int) -> list[Rulebook]:
    drawn = []

    @settings(
        max_examples=2,
        phases=[Phase.generate],
        database=None,
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(st.lists(rulebooks(smooth_out=smooth_out), min_size=DRAWN_TOGETHER, max_size=DRAWN_TOGETHER))
    def draw(rulebooks):
        drawn[:] = rulebooks  # the last example's: the first is every choice at its simplest

    if settings().derandomize:
        draw = seed(zlib.crc32(f"sample(smooth_out={smooth_out}), list {k}".encode()))(draw)
    with code_constants_ignored():
        draw()
    return drawn


def expression(rng: np.random.Generator, names, depth: int = 0):
    """A random expression over ``names``: every operator and function, numbers that take numpy's
    fast paths for a power (2, 0.5, -1) and others, up to four levels deep."""
    kind = rng.integers(0, 3 if depth >= 3 else 10)
    if kind == 0:
        return ex.Number(value=float(rng.choice([0.0, 0.5, 1.0, 2.0, -1.0, 3.0, round(rng.uniform(-5, 5), 3)])))
    if kind <= 2:
        return ex.Name(name=str(rng.choice(names)))
    if kind == 3:
        return ex.Negate(operand=expression(rng, names, depth + 1))
    if kind <= 6:
        op = str(rng.choice(["+", "-", "*", "/", "^"]))
        right = expression(rng, names, depth + 1)
        if op == "^" and rng.random() < 0.7:  # mostly a constant power, as rulebooks write them
            right = ex.Number(value=float(rng.choice([2.0, 0.5, -1.0, 3.0, 1.5, 0.0, 1.0])))
        return ex.Binary(op=op, left=expression(rng, names, depth + 1), right=right)
    function = str(rng.choice(sorted(ex.FUNCTIONS)))
    n = {"min": rng.integers(2, 4), "max": rng.integers(2, 4), "clip": 3}.get(function, 1)
    return ex.Call(function=function, args=tuple(expression(rng, names, depth + 1) for _ in range(n)))


def with_expression_outputs(rulebook: Rulebook, seed: int) -> Rulebook:
    """The rulebook and two expression outputs: ``e0`` over the inputs and the fuzzy outputs, and
    ``e1`` over those and ``e0``, listed first (so computed out of the listed order)."""
    rng = np.random.default_rng(seed)
    names = [v.name for v in rulebook.inputs] + [o.name for o in rulebook.outputs]
    e0 = ExpressionOutput(name="e0", expression=expression(rng, names))
    e1 = ExpressionOutput(
        name="e1", expression=ex.Binary(op="+", left=ex.Name(name="e0"), right=expression(rng, names))
    )
    return rulebook.model_copy(update={"outputs": (e1, *rulebook.outputs, e0)})


def with_operators(rulebook: Rulebook, **operators) -> Rulebook:
    """The rulebook with some operators replaced (``defuzzifier="centroid"``, ...)."""
    return rulebook.model_copy(update={"operators": rulebook.operators.model_copy(update=operators)})


@functools.cache
def compiled(rulebook: Rulebook, **options):
    """``fuzzyc.compile(rulebook, **options)``, compiled once for every test that asks."""
    return fuzzyc.compile(rulebook, **options)
