"""Exact-mode bisector, mom, som and lom against the reference's quadrature of the aggregated set
(``tests/reference_evaluator.py``, independent of the compiler's closed forms and meshes): on the
paper rulebook and on generated rulebooks. The reference itself is held to sets whose answers
are known by hand."""

import ast
import math
from pathlib import Path

import numpy as np
import pytest
import reference_evaluator as reference
from rulebook_strategies import SAMPLE_SIZE, compiled, sample, with_operators
from spec_paper import paper_rulebook
from test_compiler_semantics import _points

import fuzzyc
from fuzzyc.membership import LinearZ, Points, Sigmoid, Trapezoid, Triangle
from fuzzyc.model import FuzzyOutput, Input, Rulebook, Term
from fuzzyc.rules import Consequent, Is, Not, Rule

METHODS = ("bisector", "mom", "som", "lom")


def _reference(rb, X):
    names = [v.name for v in rb.inputs]
    return np.array([reference.evaluate(rb, dict(zip(names, row)), "exact")[rb.outputs[0].name] for row in X])


def _one_rule(shape, method, lo=-1.0, hi=1.0):
    """x in [0, 1] fires 'y is t' with strength x (a ramp), so each x clips ``shape`` at x."""
    return Rulebook(
        name="one",
        operators={"defuzzifier": method},
        inputs=(Input(name="x", range=(0, 1), terms=(Term(name="up", membership=Triangle(a=0, b=1, c=1)),)),),
        outputs=(
            FuzzyOutput(name="y", range=(lo, hi), default=(lo + hi) / 2, terms=(Term(name="t", membership=shape),)),
        ),
        rules=(Rule(antecedent=Is(variable="x", term="up"), consequents=(Consequent(variable="y", term="t"),)),),
    )


@pytest.mark.parametrize(
    ("method", "shape", "strength", "want"),
    [
        ("bisector", Triangle(a=0, b=0.5, c=1), 1.0, 0.5),
        ("bisector", Triangle(a=0, b=0, c=1), 1.0, 1 - 0.5**0.5),  # (1 - y)^2 = 1/2
        ("bisector", Triangle(a=0, b=0.5, c=1), 0.5, 0.5),
        ("mom", Trapezoid(a=0.2, b=0.4, c=0.6, d=0.9), 1.0, 0.5),
        ("som", Trapezoid(a=0.2, b=0.4, c=0.6, d=0.9), 1.0, 0.4),
        ("lom", Trapezoid(a=0.2, b=0.4, c=0.6, d=0.9), 1.0, 0.6),
        ("mom", Triangle(a=0, b=0.5, c=1), 0.5, 0.5),  # clipped: the plateau [0.25, 0.75]
        ("som", Triangle(a=0, b=0.5, c=1), 0.5, 0.25),
        ("lom", Triangle(a=0, b=0.5, c=1), 0.5, 0.75),
        ("som", Trapezoid(a=-0.8, b=-0.3, c=0.4, d=0.9), 1.0, 0.0),  # the top holds 0
        ("lom", Triangle(a=-0.9, b=-0.6, c=0.2), 1.0, -0.6),
    ],
)
def test_reference_exact_values_known_by_hand(method, shape, strength, want):
    got = reference.evaluate(_one_rule(shape, method), {"x": strength}, "exact")["y"]
    assert got == pytest.approx(want, abs=1e-10)


# A rise of 1 over 1e-5, a slow fall to 0.8 and 0.8 on to the range's end (points keep their last
# value): a line over the steep piece misses its end by its slope times y's rounding (~1e-11),
# more than the 1e-12 below the top that the top set allows. Strengths up to 0.75, under 0.8:
# min clips the set into the plateau [2 + 1e-5 s, 2.4], prod keeps its one top at the vertex.
STEEP = Points(points=((2.0, 0.0), (2.00001, 1.0), (2.2, 0.8)))
STRENGTHS = np.linspace(0.05, 0.75, 15)
STEEP_TOPS = [
    ("min", "som", 2.0 + 1e-5 * STRENGTHS),
    ("min", "lom", np.full_like(STRENGTHS, 2.4)),
    ("min", "mom", (2.0 + 1e-5 * STRENGTHS + 2.4) / 2),
    ("prod", "som", np.full_like(STRENGTHS, 2.00001)),
    ("prod", "lom", np.full_like(STRENGTHS, 2.00001)),
    ("prod", "mom", np.full_like(STRENGTHS, 2.00001)),
]


@pytest.mark.parametrize(("implication", "method", "want"), STEEP_TOPS)
def test_maxima_of_a_steep_rise_known_by_hand(implication, method, want):
    rb = with_operators(_one_rule(STEEP, method, lo=1.5, hi=2.4), implication=implication)
    got = [reference.evaluate(rb, {"x": s}, "exact")["y"] for s in STRENGTHS]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10)
    np.testing.assert_allclose(compiled(rb, defuzz="exact")(STRENGTHS[:, None]), want, rtol=0, atol=1e-10)
    torch = pytest.importorskip("torch", reason="the torch backend is optional")
    kernel = fuzzyc.compile(rb, defuzz="exact", backend="torch", dtype=torch.float64)
    np.testing.assert_allclose(kernel(torch.tensor(STRENGTHS[:, None])).detach().numpy(), want, rtol=0, atol=1e-10)


def _sigmoid_bisector_by_hand(w, a=60.0, c=0.8, lo=0.0, hi=1.0):
    """Bisector of min(w, sigmoid) on [lo, hi], the sigmoid rising through w inside: its area up
    to y is log(1 + exp(a (y - c))) / a, and half the area lies past the crossing."""
    area_to = lambda y: math.log1p(math.exp(a * (y - c))) / a  # noqa: E731
    crossing = c + math.log(w / (1 - w)) / a
    rise = area_to(crossing) - area_to(lo)
    total = rise + w * (hi - crossing)
    return crossing + (total / 2 - rise) / w


def test_bisector_of_a_weakly_fired_smooth_set_known_by_hand():
    # the adaptive mesh's error is relative to each row's height: absolute to the range, a rule
    # fired at 1e-9 had its bisector off by 6e-6 (the clip point's kink left coarse)
    rb = _one_rule(Sigmoid(a=60.0, c=0.8), "bisector", lo=0.0, hi=1.0)
    strengths = np.array([1e-9, 1e-7, 1e-5, 1e-3, 0.1, 0.5])
    want = [_sigmoid_bisector_by_hand(w) for w in strengths]
    got = [reference.evaluate(rb, {"x": w}, "exact")["y"] for w in strengths]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10)
    np.testing.assert_allclose(compiled(rb, defuzz="exact")(strengths[:, None]), want, rtol=0, atol=1e-10)


def test_reference_is_independent_of_the_compiler():
    tree = ast.parse(Path(reference.__file__).read_text())
    imported = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    imported += [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert imported and not [m for m in imported if m.startswith("fuzzyc.compiler")]


def test_reference_declines_a_top_in_two_places():
    # two rules, one strength: two separate plateaus at one height, mom is ill-posed there
    rb = _one_rule(Triangle(a=-1, b=-0.5, c=0), "mom")
    out = rb.outputs[0]
    out = out.model_copy(update={"terms": out.terms + (Term(name="u", membership=Triangle(a=0, b=0.5, c=1)),)})
    rule = rb.rules[0].model_copy(update={"consequents": (Consequent(variable="y", term="u"),)})
    rb = rb.model_copy(update={"outputs": (out,), "rules": rb.rules + (rule,)})
    assert np.isnan(reference.evaluate(rb, {"x": 0.5}, "exact")["y"])


@pytest.mark.parametrize(("fall", "want"), [(7e-6, 1e-12 / 7e-6), (7e-12, math.nan)])
def test_reference_declines_a_top_edge_that_rounding_places(fall, want):
    # the set falls from 1 by ``fall`` over [0, 1]; its top set ends 1e-12 below the top, at
    # 1e-12 / fall, give or take one rounding of the set (2e-16) over the fall: 3e-11 by 7e-6,
    # 3e-5 by 7e-12
    rb = _one_rule(Points(points=((0.0, 1.0), (1.0, 1.0 - fall))), "lom", lo=0.0, hi=1.0)
    got = reference.evaluate(rb, {"x": 1.0}, "exact")["y"]
    assert got == pytest.approx(want, abs=1e-10, nan_ok=True)


def _compare(rb, X, tolerance=1e-7):
    """Kernel against reference where the reference answers; ``tolerance`` relative to the output range."""
    got, want = compiled(rb, defuzz="exact")(X), _reference(rb, X)
    keep = ~np.isnan(want)  # the reference declines where the answer is ill-posed
    span = rb.outputs[0].range[1] - rb.outputs[0].range[0]
    np.testing.assert_allclose(got[keep], want[keep], rtol=0, atol=tolerance * span)
    return keep


@pytest.mark.parametrize("method", METHODS)
def test_paper_exact_defuzzifiers_equal_reference(method):
    rb = with_operators(paper_rulebook(), defuzzifier=method)
    rng = np.random.default_rng(7)
    X = np.column_stack([rng.uniform(0, 0.3, 8), rng.uniform(-0.3, 0.3, 8), rng.uniform(0, 15, 8)])
    assert _compare(rb, X).sum() >= 6


@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_generated_exact_defuzzifiers_equal_reference(i):
    # piecewise-linear outputs aggregated by max or sum, where exact mode is exact up to
    # rounding (breakpoints and Gauss-Legendre); each method 4 times
    rb = sample(smooth_out=False)[i]
    rb = with_operators(rb, defuzzifier=METHODS[i % len(METHODS)], aggregation=_not_probor(rb))
    _compare(rb, _points(rb, 4, i))


def _not_probor(rb):
    return "max" if rb.operators.aggregation == "probor" else rb.operators.aggregation


@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_generated_exact_bisector_on_the_mesh_equals_reference(i):
    # smooth shapes or probabilistic OR: exact mode integrates on an adaptive mesh to about
    # 1e-11 of the range and finds the half-area point inside its interval
    rb = with_operators(sample()[i], defuzzifier="bisector")
    _compare(rb, _points(rb, 3, i))


@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
@pytest.mark.parametrize("method", ("mom", "som", "lom"))
def test_generated_exact_maxima_on_the_mesh_equal_reference(method, i):
    # the set where mu >= top - 1e-12: at a smooth top its edges move by that 1e-12 over the
    # slope there, and the flattest tops drawn (bells of slope 2 b ~ 8) turn the top's rounding
    # (1e-16) into up to ~1e-7 of the range (seen: 6e-8); plateaus' edges agree to ~1e-12
    rb = with_operators(sample()[i], defuzzifier=method)
    _compare(rb, _points(rb, 3, i), tolerance=1e-6)


@pytest.mark.parametrize(("method", "want"), [("mom", 0.893945), ("som", 0.875), ("lom", 0.91289)])
def test_exact_maxima_of_a_plateau_on_the_mesh(method, want):
    # probabilistic OR sends exact mode to the mesh; at strength 1 o0 is 1 up to 0.91289, so the
    # set's top is the plateau [0.875, 0.91289]: by its length, not by the mesh points on it
    rb = with_operators(_one_rule(LinearZ(a=0.91289, b=1), method, lo=0.875), aggregation="probor")
    assert reference.evaluate(rb, {"x": 1.0}, "exact")["y"] == pytest.approx(want, abs=1e-9)
    assert compiled(rb, defuzz="exact")(np.array([[1.0]]))[0] == pytest.approx(want, abs=1e-12)


def test_double_negation_rounds_as_the_toolbox():
    # not (x is not very t): 1 - (1 - mu^2), which is 0 where mu^2 < 1e-16 (MATLAB's rounding);
    # folding the two nots into mu^2 would fire the rule and move the output off its default
    rb = _one_rule(Trapezoid(a=0.2, b=0.4, c=0.6, d=0.9), "centroid")
    rule = rb.rules[0].model_copy(
        update={"antecedent": Not(item=Is(variable="x", term="up", hedges=("very",), negated=True))}
    )
    rb = rb.model_copy(update={"rules": (rule,)})
    X = np.array([[1e-9], [0.5]])
    want = _reference(rb, X)
    assert want[0] == 0.0  # the default: the rule does not fire
    np.testing.assert_allclose(compiled(rb, defuzz="exact")(X), want, rtol=0, atol=1e-9)
    assert compiled(rb)(X)[0] == 0.0
