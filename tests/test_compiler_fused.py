"""The compiled loop (numba) against the numpy interpreter it stands in for: same numbers on
generated rulebooks (matlab mode, and exact mode's closed form), Sugeno systems, across block
boundaries, with several outputs, and the same errors."""

from pathlib import Path

import numpy as np
import pytest
from rulebook_strategies import SAMPLE_SIZE, compiled, sample, with_operators
from spec_paper import paper_rulebook
from test_compiler_semantics import _near_tie, _points

import fuzzyc
from fuzzyc.compiler import InputError, lowered

FOREIGN = Path(__file__).resolve().parent / "fixtures" / "foreign"

pytest.importorskip("numba")

TWO_OUTPUTS = """
rulebook two
system mamdani
and min
or probor
implication prod
aggregation sum
defuzzify centroid
input d [0, 10]
    near: trapezoid(0, 0, 2, 5)
    far: gaussian(2, 10)
input v [-1, 1] out_of_range matlab
    slow: bell(0.5, 2, 0)
    fast: sigmoid(8, 0.5)
output a [0, 1]
    lo: triangle(0, 0, 0.6)
    hi: triangle(0.3, 1, 1)
output b [-2, 2] default 0
    neg: gaussian(0.8, -1)
    pos: gaussian(0.8, 1)
if d is near or v is very fast then a is lo, b is neg
if d is far and v is not slow then a is hi
if d is somewhat far then b is pos weight 0.5
"""


SUGENO = """
rulebook sugeno_two
system sugeno
and prod
or probor
defuzzify {defuzzifier}
input x [0, 10] out_of_range matlab
    low: z(0, 10)
    high: s(0, 10)
input v [-1, 1]
    slow: gaussian(0.5, 0)
    fast: psigmoid(6, 0.2, -6, 0.9)
output y [0, 20]
    flat: constant(2)
    rising: linear(1.5, -2, 3)
output z [-5, 5] default 0.5
    down: linear(-0.5, 1, 0)
if x is low or v is very fast then y is flat
if x is high and v is not slow then y is rising, z is down weight 0.5
if x is somewhat high then y is rising
"""


def _read(a):
    """(input, term) pairs an antecedent reads."""
    if hasattr(a, "term"):
        return {(a.variable, a.term)}
    items = a.items if hasattr(a, "items") else (a.item,)
    return set().union(*(_read(i) for i in items))


def _covered(rb) -> bool:
    shapes = {(v.name, t.name): t.membership.type for v in rb.inputs for t in v.terms}
    read = set().union(*(_read(r.antecedent) for r in rb.rules))
    return all(lowered.SHAPES.index(shapes[k]) in lowered.LOOP_SHAPES for k in read)


@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_fused_equals_generated_numpy(i):
    rb = sample()[i]
    X = _points(rb, 40, i)
    jit = compiled(rb)
    assert jit.jit == _covered(rb)  # otherwise this compares the numpy code with itself
    got, want = jit(X), compiled(rb, jit=False)(X)
    # the one-row function (Kernel.row, the simulator's path) is a separate loop: same numbers
    rows = np.array([jit.row(*r)[0] for r in X])
    np.testing.assert_allclose(rows, got, rtol=0, atol=1e-12)
    if rb.operators.defuzzifier in ("mom", "som", "lom", "bisector"):
        keep = np.array([not _near_tie(rb, row) for row in X])  # see the reference test
        got, want = got[keep], want[keep]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_fused_across_blocks_and_outputs():
    rb = fuzzyc.loads(TWO_OUTPUTS, path="two.fz")
    jit, numpy = fuzzyc.compile(rb), fuzzyc.compile(rb, jit=False)
    assert jit.jit and not numpy.jit
    rng = np.random.default_rng(1)
    B = 3 * 128 + 5  # rows in three full blocks and a partial one
    X = np.column_stack([rng.uniform(-1, 11, B), rng.uniform(-3, 3, B)])
    X[7] = [np.inf, -np.inf]  # far outside: the matlab policy evaluates them as they are
    got = jit(X)
    assert got.shape == (B, 2)
    np.testing.assert_allclose(got, numpy(X), rtol=0, atol=1e-12)
    np.testing.assert_allclose(jit(d=X[:, 0], v=X[:, 1]), got, rtol=0, atol=0)


def test_paper_kernel_fused_matches_conformance_order_of_magnitude_better_than_tolerance():
    rb = paper_rulebook()
    rng = np.random.default_rng(2)
    X = np.column_stack([rng.uniform(-0.1, 0.4, 5000), rng.uniform(-0.4, 0.4, 5000), rng.uniform(-1, 16, 5000)])
    k = fuzzyc.compile(rb)
    assert k.jit
    np.testing.assert_allclose(k(X), fuzzyc.compile(rb, jit=False)(X), rtol=0, atol=1e-14)


def test_fused_row_takes_ints_and_refuses_nan():
    k = fuzzyc.compile(paper_rulebook())
    assert k.row(0, 0, 3) == k.row(0.0, 0.0, 3.0)
    two = k(np.array([[0.1, 0.0, 3.0], [0.2, 0.1, 9.0]]))  # the block loop, not the one-row one
    assert k.row(0.1, 0.0, 3.0)[0] == pytest.approx(two[0], abs=1e-15)
    with pytest.raises(InputError, match="angular_speed"):
        k.row(0.1, float("nan"), 3.0)


def test_fused_nan_names_input_and_row():
    k = fuzzyc.compile(paper_rulebook())
    X = np.tile([0.1, 0.0, 3.0], (300, 1))
    X[200, 2] = np.nan  # in the second block
    with pytest.raises(InputError, match=r"obstacle_distance.* NaN at row 200"):
        k(X)


def test_jit_required_where_not_covered():
    bisector = with_operators(paper_rulebook(), defuzzifier="bisector")  # exact mode integrates it row by row
    with pytest.raises(ValueError, match="jit=True"):
        fuzzyc.compile(bisector, defuzz="exact", jit=True)
    assert not fuzzyc.compile(bisector, defuzz="exact").jit
    assert fuzzyc.compile(paper_rulebook(), jit=True).jit
    assert fuzzyc.compile(paper_rulebook(), defuzz="exact", jit=True).jit


def test_loop_takes_exact_closed_form_and_equals_interpreter():
    """Exact mode's closed form (min/max and prod/sum centroid, the ``bands`` tables) in the
    compiled loop, block and row function, against the interpreter on the generated rulebooks."""
    taken = 0
    for i, drawn in enumerate(sample()):
        operators = ("min", "max") if i % 2 else ("prod", "sum")
        rb = with_operators(drawn, defuzzifier="centroid", implication=operators[0], aggregation=operators[1])
        jit, numpy = compiled(rb, defuzz="exact"), compiled(rb, defuzz="exact", jit=False)
        kinds = {lowered.OUTPUT_KINDS[k] for k in numpy.tables.output_kind}
        assert jit.jit == (_covered(rb) and kinds <= {"bands", "constant"}), kinds
        if not jit.jit:
            continue
        taken += 1
        X = _points(rb, 300, i)  # past one block of 128 rows
        got = jit(X)
        np.testing.assert_allclose(got, numpy(X), rtol=0, atol=1e-12)
        rows = np.array([jit.row(*r)[0] for r in X[:60]])
        np.testing.assert_allclose(rows, got[:60], rtol=0, atol=1e-12)
    assert taken >= SAMPLE_SIZE // 4, taken  # otherwise the loop's exact mode went untested


@pytest.mark.parametrize("defuzzifier", ["wtaver", "wtsum"])
def test_loop_takes_sugeno_and_equals_interpreter(defuzzifier):
    rb = fuzzyc.loads(SUGENO.format(defuzzifier=defuzzifier), path="sugeno.fz")
    jit, numpy = fuzzyc.compile(rb), fuzzyc.compile(rb, jit=False)
    assert jit.jit and not numpy.jit
    rng = np.random.default_rng(3)
    B = 2 * 128 + 7
    X = np.column_stack([rng.uniform(-2, 12, B), rng.uniform(-1.5, 1.5, B)])
    X[:3] = [[0.0, 0.0], [15.0, -1.0], [-4.0, 1.0]]  # outside x's range: matlab policy, unclipped
    got = jit(X)
    assert got.shape == (B, 2)
    np.testing.assert_allclose(got, numpy(X), rtol=1e-12, atol=1e-12)
    rows = np.array([jit.row(*r) for r in X[:40]])
    np.testing.assert_allclose(rows, got[:40], rtol=1e-12, atol=1e-12)
    fis = fuzzyc.load(FOREIGN / "sugeno1.fis")
    x = np.linspace(-6, 6, 41)[:, None]
    assert fuzzyc.compile(fis).jit
    np.testing.assert_allclose(fuzzyc.compile(fis)(x), fuzzyc.compile(fis, jit=False)(x), rtol=1e-12, atol=1e-12)
