"""A standalone module for one rulebook: readable, deterministic, needing only numpy.

The module holds the lowered tables (``lowered.Tables``) as literals, the numpy interpreter over
them (``interpret_numpy``, its text copied), the membership shapes, defuzzifier and input
policies it calls (``membership_array``, ``defuzzify``, ``input_policy``: their source, copied),
and a small ``evaluate(X)`` / ``evaluate_one(*row)`` / ``evaluate_named(**inputs)`` front applying the input policies as
the Kernel does. Rulebook names reach the text only as ``repr`` string literals or sanitised
comments, never as code. ``Kernel.source`` is this text.
"""

from __future__ import annotations

import inspect

import numpy as np

from fuzzyc import __version__
from fuzzyc.compiler import defuzzify as dz
from fuzzyc.compiler import input_policy, interpret_numpy, lowered
from fuzzyc.compiler import membership_array as mfn
from fuzzyc.compiler.plan import build_plan
from fuzzyc.compiler.workspace import Workspace

MARKER = "# --- the interpreter (a standalone module embeds the text from here on) ---"
NOT_CLOSED_FORM = (
    "a standalone module supports exact mode only where it is closed form "
    "(min/max or prod/sum centroid over polyline terms); use defuzz='matlab'"
)

FRONT = '''

_WORKSPACE = Workspace()  # scratch buffers, reused across calls (not thread-safe: one per thread if needed)
_INTERPRETER = Interpreter(TABLES, InputPolicies(INPUTS, RANGES, POLICIES))


def evaluate(X):
    """X [B, n_inputs] in INPUTS order -> [B] for one output, else [B, n_outputs]."""
    return _INTERPRETER.evaluate(bind(INPUTS, (X,), {})[0], _WORKSPACE)


def evaluate_one(*values):
    """One row of numbers in INPUTS order -> a tuple of floats, one per output."""
    try:
        out = _INTERPRETER.row([float(v) for v in values], _WORKSPACE) if len(values) == len(INPUTS) else None
    except (TypeError, ValueError):
        out = None
    if out is None:  # NaN, a value its policy refuses, or not a row: the array path says what
        return tuple(float(v) for v in np.reshape(evaluate(np.array([values], dtype=float)), -1))
    return tuple(out)


def evaluate_named(**inputs):
    """Inputs by name (scalars or 1-D arrays)."""
    X, shape = bind(INPUTS, (), inputs)
    out = _INTERPRETER.evaluate(X, _WORKSPACE)
    return out[0] if shape == () else out
'''

TABLES_CLASS = '''class Tables:
    """The lowered rulebook, one attribute per table (fuzzyc's ``lowered.Tables`` describes them)."""

    def __init__(self, **tables):
        self.__dict__.update(tables)'''


def _comment(text: str) -> str:
    """A rulebook name made safe for a ``#`` comment: printable ASCII, no line breaks."""
    return "".join(c if 32 <= ord(c) < 127 else "?" for c in str(text))[:80]


def _number(v: float) -> str:
    return "NAN" if v != v else ("INF" if v == np.inf else ("(-INF)" if v == -np.inf else repr(v)))


def _literal(value) -> str:
    """An array as ``np.array([...]).reshape(shape)``, wrapped at 100 columns."""
    arr = np.asarray(value)
    ints = arr.dtype.kind in "iu"
    items = [str(int(v)) if ints else _number(float(v)) for v in arr.reshape(-1)]
    lines, line = [], ""
    for item in items:
        if len(line) + len(item) > 88:
            lines.append(line)
            line = ""
        line += item + ", "
    lines.append(line)
    text = "[" + "\n        ".join(line.rstrip() for line in lines).rstrip(",") + "]"
    return f"np.array({text}, dtype={'np.int64' if ints else 'float'}).reshape({arr.shape!r})"


def _helpers(tables) -> list[str]:
    """The source of what the interpreter calls for these tables, as the library writes it."""
    used = sorted({lowered.SHAPES[int(s)] for s in tables.row_shape} - {"points"})
    calls = {"dsigmoid": ["sigmoid"], "psigmoid": ["sigmoid"], "pi": ["s", "z"]}
    needed = sorted(set(used) | {c for t in used for c in calls.get(t, ())})
    helpers = [inspect.getsource(mfn.NumpyOps) + "\n\nNUMPY = NumpyOps()"]
    helpers.extend(
        inspect.getsource(f) for f in (input_policy.InputError, input_policy.InputPolicies, input_policy._first)
    )
    helpers.extend(inspect.getsource(mfn.FUNCTIONS[t]) for t in needed)
    helpers.append("FUNCTIONS = {" + "".join(f"{t!r}: {mfn.FUNCTIONS[t].__name__}, " for t in used) + "}")
    name = lowered.DEFUZZIFIERS[int(tables.codes[5])]
    grid = np.any(tables.output_kind == lowered.GRID)
    fn = dz.MATLAB_DEFUZZIFIERS.get(name) if grid else None  # none for the centroid: the interpreter sums it
    if fn is not None:
        helpers.extend(inspect.getsource(f) for f in ((dz._max_set,) if fn in (dz.mom, dz.som, dz.lom) else ()) + (fn,))
    helpers.append("MATLAB_DEFUZZIFIERS = {" + (f"{name!r}: {fn.__name__}, " if fn else "") + "}")
    helpers.append(inspect.getsource(Workspace))
    return helpers


def module_text(plan, tables, defuzz: str) -> str:
    """The module's text for a plan's tables; identical for identical rulebooks, in any process.
    An output exact mode integrates row by row (no closed form) raises ``NOT_CLOSED_FORM`` when
    the module evaluates it."""
    out = [
        f"# Generated by fuzzyc {__version__} from rulebook {_comment(plan.name)!s} (defuzz={defuzz}). "
        "Needs only numpy.",
        "# Do not edit: regenerate with `fuzzyc compile`.",
        '"""A compiled fuzzy rulebook: ``evaluate(X)`` with X [B, n_inputs] in INPUTS order,',
        '``evaluate_one(*row)`` for one row, or ``evaluate_named(**inputs)``."""',
        "",
        "import numpy as np",
        "",
        "INF = np.inf",
        "NAN = np.nan",
        f"INPUTS = {tuple(i.name for i in plan.inputs)!r}",
        f"RANGES = {tuple((i.lo, i.hi) for i in plan.inputs)!r}",
        f"POLICIES = {tuple(i.policy for i in plan.inputs)!r}",
        f"OUTPUTS = {tuple(o.name for o in plan.outputs)!r}",
    ]
    for name in ("SHAPES", "NODE_OPS", "DEFUZZIFIERS", "OUTPUT_KINDS", "EXPR_OPS"):
        out.append(f"{name} = {getattr(lowered, name)!r}")
    out += ["", "", TABLES_CLASS, "", "", "TABLES = Tables("]
    for name in lowered.Tables._fields:
        out.append(f"    {name}={_literal(getattr(tables, name))},")
    out.append(")")
    interpreter = inspect.getsource(interpret_numpy)
    interpreter = interpreter[interpreter.index(MARKER) + len(MARKER) :].strip("\n")
    return "\n".join(out) + "\n\n\n" + "\n\n\n".join(_helpers(tables)) + "\n\n\n" + interpreter + "\n" + FRONT


def module_source(rulebook, defuzz: str = "matlab") -> str:
    """The module's text for a rulebook (``fuzzyc compile -o``); refuses exact mode where an
    output has no closed form."""
    plan = build_plan(rulebook)
    tables = lowered.tables(plan, defuzz)
    if np.any(tables.output_kind == lowered.ROWS):
        raise ValueError(NOT_CLOSED_FORM)
    return module_text(plan, tables, defuzz)
