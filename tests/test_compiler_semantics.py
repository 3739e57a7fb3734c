"""The kernel against the slow reference evaluator and scikit-fuzzy on generated rulebooks, and
the behaviour a reward needs: finite and in range everywhere, each input policy, no-fire
default, row-by-row equal to the whole batch, NaN errors naming the input and row."""

import math

import numpy as np
import pytest
import reference_evaluator as reference
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from rulebook_strategies import SAMPLE_SIZE, compiled, sample, with_operators
from spec_paper import paper_rulebook

import fuzzyc
from fuzzyc.compiler import InputError, interpret_numpy
from fuzzyc.compiler import membership_array as mfn
from fuzzyc.expression import Binary, Name, Number
from fuzzyc.membership import (
    Bell,
    Constant,
    Gaussian,
    Linear,
    PiShape,
    ProdSigmoid,
    Sigmoid,
    SShape,
    Trapezoid,
    Triangle,
    ZShape,
)
from fuzzyc.model import ExpressionOutput, FuzzyOutput, Input, Operators, Rulebook, Term
from fuzzyc.rules import Consequent, Is, Rule

# No shrinking: a failing example is reported as found, so the suite stays within its time budget.
SETTINGS = settings(
    max_examples=12,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    phases=[Phase.explicit, Phase.reuse, Phase.generate],
)


def _points(rb, n, seed):
    rng = np.random.default_rng(seed)
    cols = []
    for var in rb.inputs:
        lo, hi = var.range
        span = hi - lo
        edges = np.array([lo, hi, lo - span, hi + span, (lo + hi) / 2])
        cols.append(np.concatenate([edges, rng.uniform(lo - 0.3 * span, hi + 0.3 * span, n)]))
    return np.column_stack(cols)


def _reference(rb, X, mode="matlab"):
    names = [v.name for v in rb.inputs]
    return np.array(
        [[reference.evaluate(rb, dict(zip(names, row)), mode)[o.name] for o in rb.outputs] for row in X]
    ).squeeze(-1)


@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_matlab_mode_equals_reference(i):
    rb = sample()[i]
    X = _points(rb, 12, i)
    got = compiled(rb)(X)
    want = _reference(rb, X)
    if rb.operators.defuzzifier in ("mom", "som", "lom", "bisector"):
        # the maximising samples (or the half-area sample) are a discontinuous function of the
        # curve: where two samples tie up to rounding (operators applied in another order),
        # either answer is MATLAB's
        keep = np.array([not _near_tie(rb, row) for row in X])
        got, want = got[keep], want[keep]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def _near_tie(rb, row):
    values, _ = reference._apply_policy(rb, {v.name: row[i] for i, v in enumerate(rb.inputs)})
    out = rb.outputs[0]
    mu = reference._aggregated(rb, out, values, reference.firing(rb, values))
    ms = np.array([mu(y) for y in reference._grid(*out.range, 101)])
    if rb.operators.defuzzifier == "bisector":
        cum = np.cumsum(ms)
        return bool(np.any(np.abs(cum - cum[-1] / 2) <= 1e-9 * max(cum[-1], 1e-300)))
    top = ms.max()
    # a plateau counts too: probor of strengths near 1 rounds several samples to exactly 1.0
    # in one evaluation order and to 1 - 1e-16 in another
    return np.count_nonzero(ms >= top - 1e-9) > 1


@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_exact_centroid_equals_reference_integral(i):
    rb = with_operators(sample()[i], defuzzifier="centroid")
    X = _points(rb, 4, i)
    got = compiled(rb, defuzz="exact")(X)
    span = rb.outputs[0].range[1] - rb.outputs[0].range[0]
    want = _reference(rb, X, "exact")
    keep = ~np.isnan(want)  # the reference declines sets of vanishing area
    np.testing.assert_allclose(got[keep], want[keep], rtol=0, atol=1e-7 * span)


@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_exact_mode_finite_and_in_range(i):
    rb = sample(smooth_out=False)[i]
    X = _points(rb, 12, i)
    y = compiled(rb, defuzz="exact")(X)
    lo, hi = rb.outputs[0].range
    assert np.all(np.isfinite(y))
    assert np.all((y >= lo - 1e-9) & (y <= hi + 1e-9))


@pytest.mark.parametrize("mode", ["matlab", "exact"])
@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_row_by_row_equals_batch(i, mode):
    rb = sample(smooth_out=False)[i]
    if mode == "exact" and rb.operators.aggregation == "probor":
        # the adaptive mesh is shared by a chunk's rows: equal within its error bound, not bitwise
        rb = with_operators(rb, aggregation="max")
    X = _points(rb, 5, i)
    k = compiled(rb, defuzz=mode)
    batch = k(X)
    rows = np.array([k(row[None, :])[0] for row in X])
    named = np.array([k(**{v.name: row[i] for i, v in enumerate(rb.inputs)}) for row in X])
    np.testing.assert_allclose(rows, batch, rtol=0, atol=1e-12)
    np.testing.assert_allclose(named, batch, rtol=0, atol=1e-12)


@pytest.mark.parametrize("mode", ["matlab", "exact"])
@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_interpreter_across_chunks_equals_small_batches(i, mode):
    # the reference comparisons above run a few rows at a time; this one runs the numpy
    # interpreter over more rows than one chunk (its workspace buffers change width between
    # chunks) against the same rows in small batches
    rb = sample(smooth_out=False)[i]
    if mode == "exact" and rb.operators.aggregation == "probor":
        rb = with_operators(rb, aggregation="max")
    k = compiled(rb, defuzz=mode, jit=False)  # the numpy interpreter, not the fused loop
    P = _points(rb, 20, i)
    X = np.repeat(P, -(-(interpret_numpy.CHUNK + 40) // len(P)), axis=0)[: interpret_numpy.CHUNK + 40]
    large = k(X)
    small = np.concatenate([k(X[j : j + 61]) for j in range(0, len(X), 61)])
    np.testing.assert_allclose(large, small, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("jit", [False, None])
def test_chunked_batch_equals_small_batches(jit):
    k = fuzzyc.compile(paper_rulebook(), jit=jit)
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(-0.1, 0.4, 10_000), rng.uniform(-0.4, 0.4, 10_000), rng.uniform(-1, 16, 10_000)])
    whole = k(X)
    parts = np.concatenate([k(X[i : i + 777]) for i in range(0, len(X), 777)])
    # equal to the last bit but for BLAS: its dot products may round a row at the tail of a
    # block differently (FMA in the vector body, not in the tail)
    np.testing.assert_allclose(whole, parts, rtol=4e-15, atol=0)  # a few ulp


# --- scikit-fuzzy, where its semantics coincide with MATLAB's ---


skfuzzy = pytest.importorskip("skfuzzy")


@SETTINGS
@given(st.floats(-3, 3), st.floats(0.1, 2), st.floats(0.5, 3), st.floats(1, 10))
def test_memberships_equal_scikit_fuzzy(c, w, b, a):
    x = np.linspace(-6, 6, 301)
    pairs = [
        (Triangle(a=c - w, b=c, c=c + 2 * w), skfuzzy.trimf(x, [c - w, c, c + 2 * w])),
        (
            Trapezoid(a=c - 2 * w, b=c - w, c=c + w, d=c + 2 * w),
            skfuzzy.trapmf(x, [c - 2 * w, c - w, c + w, c + 2 * w]),
        ),
        (Gaussian(sigma=w, c=c), skfuzzy.gaussmf(x, c, w)),
        (Bell(a=w, b=b, c=c), skfuzzy.gbellmf(x, w, b, c)),
        (Sigmoid(a=a, c=c), skfuzzy.sigmf(x, c, a)),
        (SShape(a=c - w, b=c + w), skfuzzy.smf(x, c - w, c + w)),
        (ZShape(a=c - w, b=c + w), skfuzzy.zmf(x, c - w, c + w)),
        (PiShape(a=c - 2 * w, b=c - w, c=c + w, d=c + 2 * w), skfuzzy.pimf(x, c - 2 * w, c - w, c + w, c + 2 * w)),
        (ProdSigmoid(a1=a, c1=c - w, a2=-a, c2=c + w), skfuzzy.psigmf(x, c - w, a, c + w, -a)),
    ]
    for shape, theirs in pairs:
        np.testing.assert_allclose(mfn.evaluate(shape, x), theirs, rtol=0, atol=1e-12, err_msg=shape.type)


@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_paper_style_systems_equal_scikit_fuzzy_pipeline(i):
    """Min/max Mamdani, triangle and trapezoid terms, centroid: scikit-fuzzy's functions give
    the same aggregated set; its centroid of that set on a fine universe is our exact centroid,
    and MATLAB's sum on 101 samples of its set is our MATLAB mode."""
    rb, seed = sample(smooth_out=False)[i].model_copy(update={"operators": Operators()}), i
    rb = rb.model_copy(
        update={
            "inputs": tuple(
                v.model_copy(
                    update={
                        "terms": tuple(t for t in v.terms if t.membership.type in ("triangle", "trapezoid"))
                        or (
                            Term(
                                name=v.terms[0].name,
                                membership=Triangle(a=v.range[0], b=(v.range[0] + v.range[1]) / 2, c=v.range[1]),
                            ),
                        )
                    }
                )
                for v in rb.inputs
            )
        }
    )
    rb = rb.model_copy(update={"rules": tuple(r for r in rb.rules if _terms_exist(rb, r))})
    out = rb.outputs[0]
    # fewer terms may leave an input interval where nothing fires: MATLAB's value there, said
    rb = rb.model_copy(update={"outputs": (out.model_copy(update={"default": out.no_fire_value}),)})
    if not rb.rules or any(t.membership.type not in ("triangle", "trapezoid") for t in out.terms):  # skfuzzy's
        return
    X = _points(rb, 5, seed)
    X = np.column_stack([np.clip(X[:, i], *v.range) for i, v in enumerate(rb.inputs)])
    lo, hi = out.range
    ours_matlab = fuzzyc.compile(rb)(X)
    ours_exact = fuzzyc.compile(rb, defuzz="exact")(X)
    fine = np.linspace(lo, hi, 200_001)  # jumps (shoulders) cost O(h) in its trapezoid rule
    grid = lo + np.arange(101) * (hi - lo) / 100
    for row, m, e in zip(X, ours_matlab, ours_exact):
        values = {v.name: row[i] for i, v in enumerate(rb.inputs)}
        strengths = reference.firing(rb, values)

        def aggregated(universe, strengths):
            agg = np.zeros_like(universe)
            for w, r in zip(strengths, rb.expanded_rules()):
                term = next(t for t in out.terms if t.name == r.consequents[0].term).membership
                p = list(term.params())
                mfv = skfuzzy.trimf(universe, p) if term.type == "triangle" else skfuzzy.trapmf(universe, p)
                agg = np.fmax(agg, np.fmin(w, mfv))
            return agg

        coarse = aggregated(grid, strengths)
        if coarse.sum() > 0:
            assert abs(m - (grid * coarse).sum() / coarse.sum()) < 1e-9
        fine_agg = aggregated(fine, strengths)
        if np.count_nonzero(fine_agg) > 2 and coarse.sum() > 0:  # a set of positive area
            assert abs(e - skfuzzy.defuzz(fine, fine_agg, "centroid")) < 1e-5 * (hi - lo)


def _terms_exist(rb, rule):
    from fuzzyc.rules import leaves

    for leaf in leaves(rule.antecedent):
        var = rb.input(leaf.variable)
        if leaf.term not in [t.name for t in var.terms]:
            return False
    return True


# --- behaviour a reward needs ---


@pytest.mark.parametrize("mode", ["matlab", "exact"])
def test_paper_output_finite_and_in_range_everywhere(mode):
    k = fuzzyc.compile(paper_rulebook(), defuzz=mode)
    edges = {
        "linear_speed": [0, 0.3, -1e9, 1e9, -np.inf, np.inf, 0.15, 0.075],
        "angular_speed": [-0.3, 0.3, 0.0, -np.inf, np.inf, 1e300, -1e300],
        "obstacle_distance": [0, 15, -np.inf, np.inf, 4, 8, 1e12],
    }
    grid = np.array(np.meshgrid(*edges.values(), indexing="ij")).reshape(3, -1).T
    y = k(grid)
    assert np.all(np.isfinite(y)) and np.all((y >= 0) & (y <= 0.6))
    assert np.all(np.isfinite([k(*[]) if False else k(**dict(zip(edges, row))) for row in grid[:50]]))


def _policy_rulebook(policy, default=None):
    rb = paper_rulebook()
    inputs = tuple(
        v.model_copy(update={"out_of_range": policy}) if v.name == "obstacle_distance" else v for v in rb.inputs
    )
    outputs = tuple(o.model_copy(update={"default": default}) for o in rb.outputs)
    return rb.model_copy(update={"inputs": inputs, "outputs": outputs})


def test_clip_policy_clips():
    k = fuzzyc.compile(paper_rulebook())
    assert k(linear_speed=0.1, angular_speed=0.0, obstacle_distance=99.0) == k(
        linear_speed=0.1, angular_speed=0.0, obstacle_distance=15.0
    )
    X = np.array([[0.1, 0.0, -5.0], [0.1, 0.0, 0.0]])
    assert k(X)[0] == k(X)[1]


def test_error_policy_names_input_and_first_row():
    k = fuzzyc.compile(_policy_rulebook("error"))
    X = np.array([[0.1, 0.0, 5.0], [0.1, 0.0, 15.5], [0.1, 0.0, -1.0]])
    with pytest.raises(InputError, match=r"obstacle_distance.*row 1"):
        k(X)
    with pytest.raises(InputError, match="obstacle_distance"):
        k(linear_speed=0.1, angular_speed=0.0, obstacle_distance=16.0)
    assert np.isfinite(k(X[:1])).all()


def test_nan_policy_blanks_only_offending_rows():
    k = fuzzyc.compile(_policy_rulebook("nan"))
    X = np.array([[0.1, 0.0, 5.0], [0.1, 0.0, 15.5], [0.1, 0.0, np.nan], [0.1, 0.0, 15.0]])
    y = k(X)
    assert np.isfinite(y[0]) and np.isnan(y[1]) and np.isnan(y[2]) and np.isfinite(y[3])
    assert math.isnan(k(linear_speed=0.1, angular_speed=0.0, obstacle_distance=20.0))


def test_matlab_policy_fires_nothing_past_the_last_term():
    k = fuzzyc.compile(_policy_rulebook("matlab"))
    # past 15 m no obstacle_distance term fires: MATLAB's middle of the range
    assert k(linear_speed=0.1, angular_speed=0.0, obstacle_distance=15.5) == pytest.approx(0.3, abs=0)
    assert k(np.array([[0.1, 0.0, np.inf]]))[0] == 0.3


def test_no_fire_default():
    k = fuzzyc.compile(_policy_rulebook("matlab", default=0.0))
    assert k(linear_speed=0.1, angular_speed=0.0, obstacle_distance=-1.0) == 0.0
    ke = fuzzyc.compile(_policy_rulebook("matlab", default=0.05), defuzz="exact")
    assert ke(np.array([[0.1, 0.0, 100.0]]))[0] == 0.05


@pytest.mark.parametrize("policy", ["clip", "error", "matlab"])
def test_nan_input_raises_naming_input_and_row(policy):
    k = fuzzyc.compile(_policy_rulebook(policy))
    X = np.array([[0.1, 0.0, 5.0], [0.1, 0.0, 5.0], [0.1, 0.0, np.nan]])
    with pytest.raises(InputError, match=r"obstacle_distance.*NaN.*row 2"):
        k(X)
    with pytest.raises(InputError, match="obstacle_distance"):
        k(linear_speed=0.1, angular_speed=0.0, obstacle_distance=float("nan"))


def test_binding_errors():
    k = fuzzyc.compile(paper_rulebook())
    with pytest.raises(TypeError, match="missing obstacle_distance"):
        k(linear_speed=[0.1], angular_speed=[0.0])
    with pytest.raises(TypeError, match="unknown speed"):
        k(linear_speed=[0.1], angular_speed=[0.0], obstacle_distance=[1.0], speed=[1.0])
    with pytest.raises(ValueError, match=r"shape \[B, 3\]"):
        k(np.zeros((4, 2)))


def test_expression_outputs_sugeno_and_crisp_inputs():
    """A Sugeno output with constant and linear terms, a crisp input read only by an
    expression, and expression outputs that read each other in any order."""
    inputs = (
        Input(
            name="d",
            range=(0, 10),
            terms=(
                Term(name="near", membership=Triangle(a=0, b=0, c=5)),
                Term(name="far", membership=Triangle(a=0, b=10, c=10)),
            ),
        ),
        Input(name="v", range=(-1, 1)),
    )
    outputs = (
        ExpressionOutput(
            name="total",
            expression=Binary(
                op="+", left=Name(name="base"), right=Binary(op="*", left=Number(value=2.0), right=Name(name="v"))
            ),
        ),
        FuzzyOutput(
            name="base",
            range=(0, 1),
            terms=(
                Term(name="low", membership=Constant(value=0.1)),
                Term(name="lin", membership=Linear(coefficients=(0.05, 0.5), constant=0.2)),
            ),
        ),
        ExpressionOutput(name="half", expression=Binary(op="/", left=Name(name="total"), right=Number(value=2.0))),
    )
    rules = (
        Rule(antecedent=Is(variable="d", term="near"), consequents=(Consequent(variable="base", term="low"),)),
        Rule(
            antecedent=Is(variable="d", term="far"), consequents=(Consequent(variable="base", term="lin"),), weight=0.5
        ),
    )
    for defuzzifier in ("wtaver", "wtsum"):
        rb = Rulebook(
            name="s",
            system="sugeno",
            operators=Operators(defuzzifier=defuzzifier),
            inputs=inputs,
            outputs=outputs,
            rules=rules,
        )
        k = fuzzyc.compile(rb)
        X = np.array([[0.0, 0.5], [2.5, -1.0], [7.0, 0.3], [10.0, 1.0], [20.0, 5.0]])
        got = k(X)
        assert got.shape == (5, 3)
        np.testing.assert_allclose(
            got, np.array([list(reference.evaluate(rb, {"d": a, "v": b}).values()) for a, b in X]), atol=1e-12
        )
        np.testing.assert_allclose(np.array([k(d=a, v=b) for a, b in X]), got, atol=1e-12)


def test_exact_mode_survives_near_flat_output_pieces():
    # A piece rising by 1e-200 over 4 units has slope^-1 ~ 1e200: its band polynomial once
    # squared that (overflow -> NaN). Found by hypothesis on generated points() terms.
    rb = fuzzyc.loads("""
rulebook flat
input x [0, 1]
    lo: triangle(0, 0, 1)
    hi: triangle(0, 1, 1)
output y [0, 10]
    creep: points((0, 0), (4, 1e-200), (6, 1), (10, 0))
    top: triangle(5, 10, 10)
if x is lo then y is creep
if x is hi then y is top
""")
    X = np.linspace(0, 1, 11)[:, None]
    exact = fuzzyc.compile(rb, defuzz="exact")(X)
    want = _reference(rb, X, "exact")
    assert np.all(np.isfinite(exact))
    np.testing.assert_allclose(exact, want, rtol=0, atol=1e-7)


@pytest.mark.parametrize("name", ["paper.fz", "constant.fz"])
def test_row_equals_array_call(name):
    import rulebooks

    k = fuzzyc.compile(fuzzyc.load(rulebooks.path(name)))
    rng = np.random.default_rng(11)
    X = np.column_stack([rng.uniform(-0.1, 0.4, 200), rng.uniform(-0.4, 0.4, 200), rng.uniform(-1, 16, 200)])
    want = k(X)
    got = np.array([k.row(*map(float, x))[0] for x in X])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    with pytest.raises(TypeError, match="takes 3 values"):
        k.row(0.1, 0.0)


def test_row_keeps_the_policies():
    k = fuzzyc.compile(_policy_rulebook("error"))
    with pytest.raises(InputError, match="obstacle_distance"):
        k.row(0.1, 0.0, 15.5)
    with pytest.raises(InputError, match="NaN"):
        k.row(0.1, float("nan"), 3.0)
    assert np.isnan(fuzzyc.compile(_policy_rulebook("nan")).row(0.1, 0.0, -1.0)[0])
