"""Expression outputs in the compiled loop (numba), block and row function: the numpy
interpreter's operations in its order on the shipped rulebooks and on generated ones, with NaN,
infinite and out-of-range inputs under every policy, and the loop really taking them."""

from pathlib import Path

import numpy as np
import pytest
from rulebook_strategies import SAMPLE_SIZE, sample, with_expression_outputs
from test_compiler_fused import _covered
from test_compiler_semantics import _points

import fuzzyc
from fuzzyc import expression as ex
from fuzzyc.compiler import InputError, lowered
from fuzzyc.compiler.interpret_numpy import expression_program, run_expression
from fuzzyc.compiler.membership_array import NUMPY
from fuzzyc.model import ExpressionOutput

pytest.importorskip("numba")

RULEBOOKS = Path(__file__).resolve().parent.parent / "rulebooks"
SHIPPED = sorted(
    p.name for p in RULEBOOKS.glob("*.fz") if any(isinstance(o, ExpressionOutput) for o in fuzzyc.load(p).outputs)
)
# numpy's float64 tanh (and exp and log where it has AVX-512) is its own SIMD routine, within a
# few ulp of the libm one numba calls; every other operation is IEEE arithmetic, so bit-equal
LIBM = {"tanh", "exp", "log"}


def _libm(rb) -> bool:
    return any(
        isinstance(n, ex.Call) and n.function in LIBM
        for o in rb.outputs
        if isinstance(o, ExpressionOutput)
        for n in ex.walk(o.expression)
    )


def _check(rb, X):
    """The loop's outputs against the interpreter's (fuzzy ones within 1e-12: their sums run in
    another order), its expression outputs against the interpreter's expression program run on
    the loop's own fuzzy outputs and the inputs after their policy (bit-equal), and Kernel.row
    against the batch (bit-equal)."""
    k, numpy = fuzzyc.compile(rb), fuzzyc.compile(rb, jit=False)
    assert lowered.loop_covers(k.tables) and k.jit and k._fused is not None  # not the numpy path
    with np.errstate(all="ignore"):
        want = numpy(X).reshape(len(X), -1)
    got = k(X).reshape(len(X), -1)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    assert np.array_equal(np.isnan(got), np.isnan(want))
    rows = np.array([k.row(*x) for x in X])
    np.testing.assert_array_equal(rows, got)
    Xc, OUT = k.prepare_inputs(X).T, got.T
    blank = np.isnan(OUT).all(axis=0)  # the nan policy's rows: every output NaN, checked above
    for o in np.flatnonzero(k.tables.output_kind == lowered.EXPRESSION):
        with np.errstate(all="ignore"):
            again = np.broadcast_to(run_expression(expression_program(k.tables, o), Xc, OUT, NUMPY, np.float64), len(X))
        if _libm(rb):
            np.testing.assert_allclose(OUT[o][~blank], again[~blank], rtol=1e-12, atol=1e-12)
        else:
            np.testing.assert_array_equal(OUT[o][~blank], again[~blank])
    return got


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_expression_rulebooks_run_in_the_loop(name):
    rb = fuzzyc.load(RULEBOOKS / name)
    X = _points(rb, 400, 1)
    X[-3:] = 0.0  # where a division or a power of an input meets zero
    _check(rb, X)


def test_shipped_expression_rulebooks_are_there():
    assert {"constant.fz", "paper-clearance.fz", "paper-open-ahead.fz"} <= set(SHIPPED)


@pytest.mark.parametrize("policy", ["as drawn", "nan"])
@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_generated_expression_outputs_equal_the_interpreter(i, policy):
    rb = with_expression_outputs(sample()[i], seed=i)
    if policy == "nan":
        rb = rb.model_copy(update={"inputs": tuple(v.model_copy(update={"out_of_range": "nan"}) for v in rb.inputs)})
    if not _covered(rb):  # a points term: the numpy interpreter alone
        assert not fuzzyc.compile(rb).jit
        return
    X = _points(rb, 3 * 128, i)  # rows in four blocks
    X[-4:] = 0.0
    if policy == "nan":
        X[7, 0], X[-6, -1] = np.nan, np.inf
    else:  # infinite inputs: clipped, or evaluated as they are (matlab)
        X[7, 0], X[-6, -1] = np.inf, -np.inf
    got = _check(rb, X)
    if policy == "nan":
        assert np.isnan(got[7]).all()


def test_generated_sample_reaches_every_expression_operation():
    ops = set()
    for i, rb in enumerate(sample()):
        t = fuzzyc.compile(with_expression_outputs(rb, seed=i), jit=False).tables
        ops |= {lowered.EXPR_OPS[int(op)] for op in t.expr_op}
    assert ops == set(lowered.EXPR_OPS)


NAN_SEMANTICS = """
rulebook nan_semantics
input d [0, 10]
    near: triangle(0, 0, 5)
input v [-1, 1] out_of_range matlab
    fast: triangle(0, 1, 1)
output a [0, 1] default 0.5
    lo: triangle(0, 0, 0.6)
    hi: triangle(0.3, 1, 1)
output q = v / (d - 5)
output m = min(a, v / (d - d)) - max(0 / v, a)
output c = clip(v ^ 0.5, a, 2 - d) + min(q, 1, a)
output p = (v - d) ^ -1 + d ^ v + (-0.5) ^ 1.5
output mn = min(a, 0 / v)
output mx = max(a, 0 / v)
output cl = clip(0.5, 0, 0 / v) + clip(a, 0.2, 0.4)
output powers = v ^ 2 + d ^ 0.5 + (v + 2) ^ -1
if d is near and v is fast then a is hi
if d is near then a is lo
"""


def test_expression_nan_semantics_match_numpy():
    """Divisions by zero, NaN through min, max and clip, numpy's fast paths for ``^ 0.5`` and
    ``^ -1`` (at -0 and -inf), a power of a negative base, infinite inputs."""
    rb = fuzzyc.loads(NAN_SEMANTICS, path="nan.fz")
    X = np.array([[5, 0], [5, -0.0], [5, 1], [10, 1], [0, -1], [3, np.inf], [3, -np.inf], [7, 0.5], [0, -0.0]])
    q, m, c, p, mn, mx, cl = _check(rb, X)[:, 1:8].T
    # a NaN second argument wins, as in np.minimum (Python's and numba's min would return a)
    assert np.isnan([mn[[0, 1, 8]], mx[[0, 1, 8]], cl[[0, 1, 8]]]).all() and np.isfinite([mn[3], mx[3], cl[3]]).all()
    assert np.isnan(q[0]) and q[2] == np.inf and np.isnan(m[0]) and np.isnan(p).all()
    assert np.isnan(c[[4, 6]]).all() and np.isnan(c[0]) and np.isfinite(c[[3, 7]]).all()


def test_a_nan_input_names_the_input_as_the_interpreter_does():
    rb = fuzzyc.load(RULEBOOKS / "paper-open-ahead.fz")
    X = _points(rb, 200, 2)
    X[150, 1] = np.nan
    messages = []
    for jit in (True, False):
        with pytest.raises(InputError) as info:
            fuzzyc.compile(rb, jit=jit)(X)
        messages.append(str(info.value))
    assert messages[0] == messages[1] and "row 150" in messages[0]


def test_constant_powers_take_numpys_fast_paths():
    """numpy computes an array ``** 2.0``, ``** 0.5`` and ``** -1.0`` (a literal: ``-1`` is a
    number, not a negation) as a square, a square root and a reciprocal, which differ from pow()
    in about one value in a thousand: so must the loop."""
    rb = fuzzyc.loads(NAN_SEMANTICS, path="nan.fz")
    rng = np.random.default_rng(3)
    _check(rb, np.column_stack([rng.uniform(0, 10, 5000), rng.uniform(-1, 1, 5000)]))


def test_a_negative_zero_input_is_clipped_as_numpy_clips_it():
    """-0.0 at a range's low end of 0 reads +0.0, as np.clip gives it: 1 / x is +inf, not -inf."""
    rb = fuzzyc.loads(NAN_SEMANTICS.replace("output q = v / (d - 5)", "output q = 1 / d"), path="nan.fz")
    assert _check(rb, np.array([[-0.0, 0.5], [0.0, 0.5]]))[:, 1].tolist() == [np.inf, np.inf]
