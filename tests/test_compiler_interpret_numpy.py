"""The numpy interpreter over the lowered tables: equal to the compiled loop where both run,
tables for every kind of rulebook, and the standalone module it is embedded in equal to it."""

from pathlib import Path

import numpy as np
import pytest
from grid_rulebooks import grid_rulebook
from spec_paper import paper_rulebook
from test_compiler_conformance import _fixture

import fuzzyc
from fuzzyc.compiler import InputError, lowered
from fuzzyc.compiler.plan import build_plan
from fuzzyc.compiler.standalone import module_source

FOREIGN = Path(__file__).resolve().parent / "fixtures" / "foreign"

KINDS = """
rulebook kinds
system mamdani
input d [0, 10] out_of_range error
    near: points((0, 1), (3, 1), (6, 0))
    far: trapezoid(4, 7, 10, 10)
input v [-1, 1] out_of_range nan
    slow: triangle(-1, 0, 1)
output a [0, 1]
    lo: triangle(0, 0, 0.6)
    hi: triangle(0.3, 1, 1)
output twice = 2 * a + max(d, v, 0.5) - clip(v, -0.5, 0.5) ^ 2
if d is near and v is not very slow then a is lo
if d is far or v is slow then a is hi
"""


def _kinds(rb, defuzz="matlab"):
    return [lowered.OUTPUT_KINDS[k] for k in lowered.tables(build_plan(rb), defuzz).output_kind]


def test_tables_name_how_each_output_is_computed():
    rb = fuzzyc.loads(KINDS, path="kinds.fz")
    assert _kinds(rb) == ["grid", "expression"]
    assert _kinds(paper_rulebook(), "exact") == ["bands"]
    assert _kinds(fuzzyc.load(FOREIGN / "sugeno1.fis")) == ["sugeno"]
    bisector = paper_rulebook().model_copy(
        update={"operators": paper_rulebook().operators.model_copy(update={"defuzzifier": "bisector"})}
    )
    assert _kinds(bisector, "exact") == ["rows"]
    # the compiled loop takes grids, exact mode's closed form and Sugeno over shapes it has a
    # scalar form of, and expression outputs; not points or exact mode integrated row by row
    for rulebook, mode in (
        (paper_rulebook(), "matlab"),
        (paper_rulebook(), "exact"),
        (fuzzyc.load(FOREIGN / "sugeno1.fis"), "matlab"),
    ):
        assert lowered.loop_covers(lowered.tables(build_plan(rulebook), mode))
    for rulebook, mode in ((rb, "matlab"), (bisector, "exact")):
        assert not lowered.loop_covers(lowered.tables(build_plan(rulebook), mode))


@pytest.mark.parametrize("size", [(2, 3), (3, 5), (2, 7), (5, 2)])
def test_interpreter_equals_loop_on_grid_rulebooks(size):
    pytest.importorskip("numba")
    rb = fuzzyc.loads(grid_rulebook(*size), path="grid.fz")
    X = np.random.default_rng(sum(size)).uniform(-0.1, 1.1, (700, size[0]))
    loop, numpy = fuzzyc.compile(rb), fuzzyc.compile(rb, jit=False)
    assert loop.jit and not numpy.jit
    np.testing.assert_allclose(numpy(X), loop(X), rtol=0, atol=1e-12)
    # a small batch and one row take the AND chains (binary minimums up to 4 atoms, else a reduce)
    assert numpy._interpret.flat is not None
    np.testing.assert_allclose(numpy(X[:50]), loop(X[:50]), rtol=0, atol=1e-12)
    np.testing.assert_allclose([numpy.row(*x)[0] for x in X[:10]], loop(X[:10]), rtol=0, atol=1e-12)


@pytest.mark.parametrize("mode,column", [("matlab", 1), ("exact", 2)])
def test_interpreter_matches_the_conformance_set(mode, column):
    data = _fixture()
    k = fuzzyc.compile(paper_rulebook(), defuzz=mode, jit=False)
    np.testing.assert_allclose(k(data[0]), data[column], rtol=0, atol=1e-9)
    np.testing.assert_allclose(k(data[0]), fuzzyc.compile(paper_rulebook(), defuzz=mode)(data[0]), rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "rulebook",
    [lambda: fuzzyc.loads(KINDS, path="kinds.fz"), lambda: fuzzyc.load(FOREIGN / "sugeno1.fis")],
    ids=["points-expression-policies", "sugeno"],
)
def test_standalone_module_equals_the_interpreter(rulebook):
    rb = rulebook()
    k = fuzzyc.compile(rb, jit=False)  # (the compiled loop takes Sugeno: it sums in another order)
    assert not k.jit and k.source == module_source(rb)
    namespace = {}
    exec(module_source(rb), namespace)
    lo = np.array([v.range[0] for v in rb.inputs])
    hi = np.array([v.range[1] for v in rb.inputs])
    X = np.random.default_rng(4).uniform(lo, hi, (300, len(lo)))
    np.testing.assert_array_equal(namespace["evaluate"](X), k(X))
    assert namespace["evaluate_one"](*X[0]) == tuple(np.reshape(k(X[:1]), -1))


def test_policies_reach_the_interpreter():
    k = fuzzyc.compile(fuzzyc.loads(KINDS, path="kinds.fz"))
    out = k(np.array([[5.0, 3.0], [5.0, 0.5]]))
    assert np.isnan(out[0]).all() and not np.isnan(out[1]).any()  # v out of range: the nan policy
    with pytest.raises(InputError, match=r"input 'd' = 11.0 at row 0 is outside its range"):
        k(np.array([[11.0, 0.0]]))


def test_exact_mode_without_a_closed_form_is_refused_by_the_standalone_module():
    rb = paper_rulebook().model_copy(
        update={"operators": paper_rulebook().operators.model_copy(update={"defuzzifier": "bisector"})}
    )
    with pytest.raises(ValueError, match="closed form"):
        module_source(rb, "exact")
    k = fuzzyc.compile(rb, defuzz="exact")
    namespace = {}
    exec(k.source, namespace)  # the kernel's text still shows it all, and says what it cannot do
    with pytest.raises(ValueError, match="no per-row integration for exact mode"):
        namespace["evaluate"](np.array([[0.1, 0.0, 3.0]]))
    assert np.isfinite(k(np.array([[0.1, 0.0, 3.0]]))).all()


@pytest.mark.parametrize(
    "rulebook,defuzz",
    [
        (paper_rulebook, "matlab"),
        (paper_rulebook, "exact"),
        (lambda: fuzzyc.loads(KINDS, path="kinds.fz"), "matlab"),
        (lambda: fuzzyc.load(FOREIGN / "sugeno1.fis"), "matlab"),
    ],
    ids=["paper", "paper-exact", "points-expression-policies", "sugeno"],
)
def test_one_row_path_equals_the_batch(rulebook, defuzz):
    """A single row without the compiled loop takes the interpreter's one-row path (policies on
    floats, buffers kept per width, the centroid's division on floats): the batch's numbers."""
    rb = rulebook()
    k = fuzzyc.compile(rb, defuzz=defuzz, jit=False)
    lo = np.array([v.range[0] for v in rb.inputs])
    hi = np.array([v.range[1] for v in rb.inputs])
    X = np.random.default_rng(5).uniform(lo, hi, (50, len(lo)))
    X[0] = lo
    X[1] = hi
    batch = k(X)
    ones = np.array([k(x[None, :])[0] for x in X])
    np.testing.assert_allclose(ones, batch, rtol=0, atol=1e-12)
    rows = np.array([k.row(*x) for x in X]).reshape(batch.shape)
    np.testing.assert_array_equal(rows, ones)  # the same path
    named = np.array([k(**dict(zip(k._names, x))) for x in X]).reshape(batch.shape)
    np.testing.assert_array_equal(named, ones)


def test_one_row_path_keeps_policies_and_errors():
    k = fuzzyc.compile(fuzzyc.loads(KINDS, path="kinds.fz"), jit=False)
    assert np.isnan(k.row(5.0, 3.0)).all()  # v out of range: the nan policy blanks the row
    assert np.isnan(k(np.array([[5.0, 3.0]]))).all()
    with pytest.raises(InputError, match=r"input 'd' = 11.0 at row 0 is outside its range"):
        k.row(11.0, 0.0)
    with pytest.raises(InputError, match=r"input 'd' is NaN at row 0"):
        k(np.array([[np.nan, 0.0]]))
    assert k.row(5, 0) == k.row(5.0, 0.0)
