"""The torch backend equals the numpy kernel in float64 and is differentiable with respect to
inputs and membership parameters."""

import numpy as np
import pytest
from rulebook_strategies import SAMPLE_SIZE, compiled, sample, with_operators
from spec_paper import paper_rulebook
from test_compiler_semantics import _points

import fuzzyc
from fuzzyc.membership import Bell, Gaussian, Sigmoid
from fuzzyc.model import FuzzyOutput, Input, Operators, Rulebook, Term
from fuzzyc.rules import And, Consequent, Is, Or, Rule

torch = pytest.importorskip("torch")


@pytest.mark.parametrize("mode", ["matlab", "exact"])
def test_paper_torch_equals_numpy(mode):
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.uniform(-0.05, 0.35, 500), rng.uniform(-0.35, 0.35, 500), rng.uniform(-1, 16, 500)])
    ours = fuzzyc.compile(paper_rulebook(), defuzz=mode)(X)
    theirs = fuzzyc.compile(paper_rulebook(), backend="torch", defuzz=mode)(torch.tensor(X))
    np.testing.assert_allclose(theirs.detach().numpy(), ours, rtol=0, atol=1e-9)


@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_generated_torch_equals_numpy_matlab_mode(i):
    # points within 30% of the ranges: far out, firing strengths reach 1e-300 and the two
    # libraries' exp/sigmoid underflow to 0 at different places (a no-fire either way)
    rb = with_operators(sample()[i], defuzzifier="centroid")
    X = _points(rb, 10, i)[5:]
    ours = compiled(rb)(X)
    theirs = compiled(rb, backend="torch")(torch.tensor(X)).detach().numpy()
    np.testing.assert_allclose(theirs, ours, rtol=0, atol=1e-9)


@pytest.mark.parametrize("i", range(SAMPLE_SIZE))
def test_generated_torch_equals_numpy_exact_mode(i):
    # every shape, operator and defuzzifier: closed form on polylines, numpy's adaptive mesh
    # (integrated in torch) on smooth sets
    rb = sample()[i]
    X = _points(rb, 6, i)
    ours = compiled(rb, defuzz="exact")(X)
    theirs = compiled(rb, backend="torch", defuzz="exact")(torch.tensor(X)).detach().numpy()
    span = rb.outputs[0].range[1] - rb.outputs[0].range[0]
    np.testing.assert_allclose(theirs, ours, rtol=0, atol=1e-9 * max(1.0, span))


def _smooth_rulebook():
    """Smooth shapes and operators everywhere, so gradcheck's finite differences apply."""

    def T(n, m):
        return Term(name=n, membership=m)

    return Rulebook(
        name="smooth",
        operators=Operators(**{"and": "prod", "or": "probor"}, implication="prod", aggregation="sum"),
        inputs=(
            Input(
                name="x",
                range=(-1, 1),
                out_of_range="matlab",
                terms=(T("lo", Gaussian(sigma=0.5, c=-0.5)), T("hi", Bell(a=0.6, b=2.0, c=0.7))),
            ),
            Input(
                name="y",
                range=(0, 2),
                out_of_range="matlab",
                terms=(T("small", Sigmoid(a=-4.0, c=1.0)), T("big", Gaussian(sigma=0.7, c=1.6))),
            ),
        ),
        outputs=(
            FuzzyOutput(
                name="z", range=(0, 1), terms=(T("a", Gaussian(sigma=0.2, c=0.2)), T("b", Bell(a=0.2, b=1.5, c=0.7)))
            ),
        ),
        rules=(
            Rule(
                antecedent=And(items=(Is(variable="x", term="lo"), Is(variable="y", term="small"))),
                consequents=(Consequent(variable="z", term="a"),),
            ),
            Rule(
                antecedent=Or(items=(Is(variable="x", term="hi"), Is(variable="y", term="big", hedges=("very",)))),
                consequents=(Consequent(variable="z", term="b"),),
                weight=0.8,
            ),
        ),
    )


@pytest.mark.parametrize("mode", ["matlab", "exact"])
def test_gradcheck_inputs_and_membership_parameters(mode):
    k = fuzzyc.compile(_smooth_rulebook(), backend="torch", defuzz=mode)
    X = torch.tensor([[-0.3, 0.5], [0.4, 1.2], [0.9, 1.9]], dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda X: k(X), (X,), eps=1e-6, atol=1e-6)
    keys = list(k.membership)
    assert len(keys) == 6

    def by_params(*ps):
        for key, p in zip(keys, ps):
            k.membership[key] = p
        return k(X.detach())

    inputs = tuple(k.membership[key].detach().clone().requires_grad_(True) for key in keys)
    assert torch.autograd.gradcheck(by_params, inputs, eps=1e-6, atol=1e-6)


def test_gradcheck_exact_bisector_on_the_mesh():
    # smooth shapes: numpy finds the bisector on its adaptive mesh, one Newton step in torch
    # carries the gradient of "the running area is half the total"
    k = fuzzyc.compile(with_operators(_smooth_rulebook(), defuzzifier="bisector"), backend="torch", defuzz="exact")
    X = torch.tensor([[-0.3, 0.5], [0.4, 1.2], [0.9, 1.9]], dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda X: k(X), (X,), eps=1e-6, atol=1e-6)
    keys = list(k.membership)

    def by_params(*ps):
        for key, p in zip(keys, ps):
            k.membership[key] = p
        return k(X.detach())

    inputs = tuple(k.membership[key].detach().clone().requires_grad_(True) for key in keys)
    assert torch.autograd.gradcheck(by_params, inputs, eps=1e-6, atol=1e-6)


def test_paper_reward_has_gradients_for_tuning():
    k = fuzzyc.compile(paper_rulebook(), backend="torch", defuzz="exact")
    X = torch.tensor([[0.1, 0.05, 3.0], [0.25, -0.2, 9.0]], dtype=torch.float64)
    k(X).sum().backward()
    grads = [p.grad for p in k.parameters()]
    assert any(g is not None and torch.any(g != 0) for g in grads)


SHAPE_PARAMS = {
    "triangle": [(0.0, 0.5, 1.0), (0.0, 0.0, 1.0), (0.0, 1.0, 1.0), (0.5, 0.5, 0.5)],
    "trapezoid": [(0.0, 0.2, 0.6, 1.0), (0.0, 0.0, 0.5, 1.0), (0.0, 0.5, 1.0, 1.0)],
    "gaussian": [(0.2, 0.5)],
    "gaussian2": [(0.1, 0.3, 0.2, 0.6), (0.1, 0.6, 0.2, 0.3)],
    "bell": [(0.2, 2.0, 0.5)],
    "s": [(0.2, 0.8), (0.5, 0.5)],
    "z": [(0.2, 0.8), (0.5, 0.5)],
    "pi": [(0.0, 0.3, 0.6, 1.0)],
    "linear_s": [(0.2, 0.8), (0.5, 0.5)],
    "linear_z": [(0.2, 0.8), (0.5, 0.5)],
    "singleton": [(0.5,)],
    "points": [(0.0, 0.0, 0.4, 1.0, 1.0, 0.2)],
}


@pytest.mark.parametrize("shape", sorted(SHAPE_PARAMS))
def test_numpy_and_torch_evaluate_one_definition_of_each_shape(shape):
    # the same formula (membership_array) on both: equal to the last bit where it is IEEE arithmetic,
    # degenerate shoulders and vertices included; to a few ulp where exp, pow and interp are the
    # libraries' own (the sigmoids differ by design: torch's logistic keeps its gradient finite)
    from fuzzyc.compiler import membership_array as mfa
    from fuzzyc.compiler.interpret_torch import TorchOps

    x = np.concatenate([np.linspace(-0.5, 1.5, 401), [0.0, 0.2, 0.3, 0.5, 0.6, 0.8, 1.0]])
    for params in SHAPE_PARAMS[shape]:
        ours = np.broadcast_to(mfa.FUNCTIONS[shape](mfa.NUMPY, x, *params), x.shape)
        p = torch.tensor(params, dtype=torch.float64)
        theirs = mfa.FUNCTIONS[shape](TorchOps(torch.float64), torch.tensor(x), *p.unbind(0))
        if shape in ("gaussian", "gaussian2", "bell", "points"):
            np.testing.assert_allclose(theirs.numpy(), ours, rtol=1e-15, atol=1e-16, err_msg=f"{shape}{params}")
        else:
            np.testing.assert_array_equal(theirs.numpy(), ours, err_msg=f"{shape}{params}")


MIXED = """rulebook mixed
system {system}
defuzzify {defuzzifier}
aggregation {aggregation}
input x [0, 10]
    lo: gaussian(2, 2)
    mid: points((2, 0), (5, 1), (8, 0.3))
    hi: triangle(5, 10, 10)
input y [-1, 1] out_of_range matlab
    neg: z(-1, 0.5)
    pos: sigmoid(6, 0)
{outputs}
if x is lo and y is neg then z is a
if x is mid or y is very pos then z is b weight 0.7
if x is not hi then z is c
if x is hi and y is pos then z is a weight 0.4
output both = z * 2 + clip(x, 1, 9) - max(y, 0, -0.5) ^ 2 + sqrt(abs(z)) + tanh(y) + log(x + 1) + exp(-x)
"""
MAMDANI_Z = """output z [0, 1]
    a: singleton(0.23)
    b: trapezoid(0.1, 0.3, 0.5, 0.7)
    c: bell(0.2, 2, 0.8)"""
SUGENO_Z = """output z [-20, 20]
    a: constant(1.5)
    b: linear(0.5, -2, 3)
    c: linear(-1, 0.25, 0)"""


def _mixed(system="mamdani", defuzzifier="centroid", aggregation="max"):
    outputs = MAMDANI_Z if system == "mamdani" else SUGENO_Z
    return fuzzyc.loads(MIXED.format(system=system, defuzzifier=defuzzifier, aggregation=aggregation, outputs=outputs))


def _mixed_points(n=300):
    rng = np.random.default_rng(3)
    return np.column_stack([rng.uniform(-1, 11, n), rng.uniform(-1.5, 1.5, n)])


@pytest.mark.parametrize(
    "system, defuzzifier, aggregation, mode",
    [
        ("mamdani", "centroid", "max", "matlab"),  # a singleton output term: a spike on the grid
        ("mamdani", "centroid", "probor", "matlab"),
        ("mamdani", "mom", "sum", "matlab"),
        ("mamdani", "centroid", "max", "exact"),
        ("sugeno", "wtaver", "max", "matlab"),
        ("sugeno", "wtsum", "max", "exact"),
    ],
)
def test_sugeno_expression_outputs_and_every_set_kind_equal_numpy(system, defuzzifier, aggregation, mode):
    # what the generated rulebooks do not reach: Sugeno levels, an expression output over every
    # function, a points input term, an input under the matlab policy
    rb = _mixed(system, defuzzifier, aggregation)
    X = _mixed_points(300 if mode == "matlab" else 40)  # exact mode's adaptive mesh is slow in numpy too
    ours = fuzzyc.compile(rb, defuzz=mode)(X)
    theirs = fuzzyc.compile(rb, backend="torch", defuzz=mode)(torch.tensor(X)).detach().numpy()
    np.testing.assert_allclose(theirs, ours, rtol=0, atol=1e-9)


@pytest.mark.parametrize("mode", ["matlab", "exact"])
def test_float32_stays_float32_and_near_float64(mode):
    X = _mixed_points(300 if mode == "matlab" else 40)
    k32 = fuzzyc.compile(_mixed(), backend="torch", defuzz=mode, dtype=torch.float32)
    assert all(p.dtype == torch.float32 for p in k32.parameters())
    Y = k32(torch.tensor(X, dtype=torch.float32))
    assert Y.dtype == torch.float32
    np.testing.assert_allclose(Y.detach().numpy(), fuzzyc.compile(_mixed(), defuzz=mode)(X), rtol=0, atol=2e-5)


def test_sugeno_consequents_and_rule_weights_are_leaves_with_gradients():
    from fuzzyc.compiler.interpret_torch import TorchKernel
    from fuzzyc.compiler.plan import build_plan

    rb = _mixed("sugeno", "wtaver")
    k = TorchKernel(build_plan(rb, merge_rules=False))
    X = torch.tensor(_mixed_points()[:20])
    assert torch.autograd.gradcheck(
        lambda w: _with_weights(k, w, X), (k.rule_weights.detach().clone().requires_grad_(),)
    )
    k(X)[:, 0].sum().backward()
    for term in ("a", "b", "c"):
        assert torch.all(k.membership[("z", term)].grad != 0), term
    # ANFIS's step reads the unit strengths: the Sugeno output is their weighted average
    Xp, blank, strengths = k.unit_strengths(X)
    S = strengths[0]
    levels = torch.stack(
        [k.membership[("z", "a")][0].expand(20)]
        + [Xp @ k.membership[("z", t)][:-1] + k.membership[("z", t)][-1] for t in "bc"],
        dim=1,
    )
    fired = S.sum(dim=1) > 0
    torch.testing.assert_close(((S * levels).sum(dim=1) / S.sum(dim=1))[fired], k(X)[fired, 0].detach())


def _with_weights(k, w, X):
    k.rule_weights = w
    return k(X)[:, 0]


def test_output_term_fields_recompute_the_sampled_covers():
    # the tables' output terms (term_*, unit_term) are what cover_mu samples: the torch kernel
    # recomputes the sets from them
    from fuzzyc.compiler import lowered
    from fuzzyc.compiler import membership_array as mfa
    from fuzzyc.compiler.plan import build_plan

    t = lowered.tables(build_plan(_mixed(aggregation="probor")), "matlab")  # one unit per rule
    o, grid = 0, t.grid[0]
    for u in range(t.output_units[o], t.output_units[o + 1]):
        r = t.unit_term[u]
        name = lowered.SHAPES[t.term_shape[r]]
        if name == "singleton":
            continue  # a spike at its nearest sample, not the shape's formula
        mu = np.broadcast_to(mfa.FUNCTIONS[name](mfa.NUMPY, grid, *t.term_params[r, : t.term_n_params[r]]), grid.shape)
        sampled = np.zeros_like(grid)
        at = t.cover_unit[o] == u
        sampled[np.nonzero(at)[0]] = t.cover_mu[o][at]
        np.testing.assert_array_equal(sampled, mu)


def test_a_call_by_name_with_missing_or_unknown_inputs_reads_the_same_on_both_backends():
    rulebook = paper_rulebook()
    call = dict(linear_speed=0.1, angular_speed=0.0, distance=3.0)  # obstacle_distance misspelt
    messages = []
    for backend in ("numpy", "torch"):
        with pytest.raises(TypeError) as raised:
            fuzzyc.compile(rulebook, backend=backend)(**call)
        messages.append(str(raised.value))
    assert messages[0] == messages[1]
    assert "missing obstacle_distance" in messages[0] and "unknown distance" in messages[0]
