"""Membership-function shapes, as data.

Each shape is a frozen pydantic model with a ``type`` tag and its parameters in the order
MATLAB's Fuzzy Logic Toolbox writes them (``trimf [a b c]``, ``gaussmf [sigma c]``, ...), so a
``.fis`` file and our text forms map one to one. ``PARAMS`` names that order; ``MATLAB`` is the
toolbox's name for the shape. Shapes say nothing about how to evaluate them: that is the
compiler's job, in two definitions per shape, one per kind of code: array code for numpy and
torch (``fuzzyc.compiler.membership_array``) and scalar code for the compiled loop
(``fuzzyc.compiler.loop_numba``); the tests' reference evaluator (``tests/reference_evaluator.py``,
the oracle) keeps its own, independent of both.
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

from pydantic import Field

from fuzzyc.node import Node, Span


class Shape(Node):
    """Base of all membership shapes: ``params()`` returns the numbers in MATLAB order."""

    PARAMS: ClassVar[tuple[str, ...]] = ()
    MATLAB: ClassVar[str] = ""
    param_spans: tuple[Span, ...] | None = Field(default=None, exclude=True, repr=False)
    """Where each of ``params()`` was written (``fuzzyc fit`` rewrites the numbers there), if known."""

    def params(self) -> tuple[float, ...]:
        return tuple(getattr(self, name) for name in self.PARAMS)

    @classmethod
    def from_params(cls, values, span=None):
        return cls(**dict(zip(cls.PARAMS, values)), span=span)


class Triangle(Shape):
    """``trimf``: 0 at ``a``, 1 at ``b``, 0 at ``c`` (0 outside ``[a, c]``)."""

    type: Literal["triangle"] = "triangle"
    a: float
    b: float
    c: float
    PARAMS: ClassVar = ("a", "b", "c")
    MATLAB: ClassVar = "trimf"


class Trapezoid(Shape):
    """``trapmf``: rises over ``[a, b]``, 1 on ``[b, c]``, falls over ``[c, d]``."""

    type: Literal["trapezoid"] = "trapezoid"
    a: float
    b: float
    c: float
    d: float
    PARAMS: ClassVar = ("a", "b", "c", "d")
    MATLAB: ClassVar = "trapmf"


class Gaussian(Shape):
    """``gaussmf [sigma c]``: ``exp(-(x - c)^2 / (2 sigma^2))``."""

    type: Literal["gaussian"] = "gaussian"
    sigma: float
    c: float
    PARAMS: ClassVar = ("sigma", "c")
    MATLAB: ClassVar = "gaussmf"


class Gaussian2(Shape):
    """``gauss2mf [sigma1 c1 sigma2 c2]``: left gaussian below ``c1``, right above ``c2``, 1 between."""

    type: Literal["gaussian2"] = "gaussian2"
    sigma1: float
    c1: float
    sigma2: float
    c2: float
    PARAMS: ClassVar = ("sigma1", "c1", "sigma2", "c2")
    MATLAB: ClassVar = "gauss2mf"


class Bell(Shape):
    """``gbellmf [a b c]``: ``1 / (1 + |(x - c) / a|^(2 b))``."""

    type: Literal["bell"] = "bell"
    a: float
    b: float
    c: float
    PARAMS: ClassVar = ("a", "b", "c")
    MATLAB: ClassVar = "gbellmf"


class Sigmoid(Shape):
    """``sigmf [a c]``: ``1 / (1 + exp(-a (x - c)))``."""

    type: Literal["sigmoid"] = "sigmoid"
    a: float
    c: float
    PARAMS: ClassVar = ("a", "c")
    MATLAB: ClassVar = "sigmf"


class DiffSigmoid(Shape):
    """``dsigmf [a1 c1 a2 c2]``: ``sigmf(x, a1, c1) - sigmf(x, a2, c2)``."""

    type: Literal["dsigmoid"] = "dsigmoid"
    a1: float
    c1: float
    a2: float
    c2: float
    PARAMS: ClassVar = ("a1", "c1", "a2", "c2")
    MATLAB: ClassVar = "dsigmf"


class ProdSigmoid(Shape):
    """``psigmf [a1 c1 a2 c2]``: ``sigmf(x, a1, c1) * sigmf(x, a2, c2)``."""

    type: Literal["psigmoid"] = "psigmoid"
    a1: float
    c1: float
    a2: float
    c2: float
    PARAMS: ClassVar = ("a1", "c1", "a2", "c2")
    MATLAB: ClassVar = "psigmf"


class SShape(Shape):
    """``smf [a b]``: spline rise from 0 at ``a`` to 1 at ``b``."""

    type: Literal["s"] = "s"
    a: float
    b: float
    PARAMS: ClassVar = ("a", "b")
    MATLAB: ClassVar = "smf"


class ZShape(Shape):
    """``zmf [a b]``: spline fall from 1 at ``a`` to 0 at ``b``."""

    type: Literal["z"] = "z"
    a: float
    b: float
    PARAMS: ClassVar = ("a", "b")
    MATLAB: ClassVar = "zmf"


class LinearS(Shape):
    """``linsmf [a b]``: 0 below ``a``, linear up to 1 at ``b``, 1 above (a step at ``a`` when
    ``a == b``). fuzzylite's rising ``Ramp start end`` is this shape."""

    type: Literal["linear_s"] = "linear_s"
    a: float
    b: float
    PARAMS: ClassVar = ("a", "b")
    MATLAB: ClassVar = "linsmf"


class LinearZ(Shape):
    """``linzmf [a b]``: 1 below ``a``, linear down to 0 at ``b``, 0 above (with ``a == b``: 1
    below ``a``, 0 from it on). fuzzylite's falling ``Ramp start end`` is ``linzmf [end start]``."""

    type: Literal["linear_z"] = "linear_z"
    a: float
    b: float
    PARAMS: ClassVar = ("a", "b")
    MATLAB: ClassVar = "linzmf"


class PiShape(Shape):
    """``pimf [a b c d]``: ``smf(a, b)`` times ``zmf(c, d)``."""

    type: Literal["pi"] = "pi"
    a: float
    b: float
    c: float
    d: float
    PARAMS: ClassVar = ("a", "b", "c", "d")
    MATLAB: ClassVar = "pimf"


class Singleton(Shape):
    """Membership 1 at ``x`` and 0 elsewhere (a spike on the output grid)."""

    type: Literal["singleton"] = "singleton"
    x: float
    PARAMS: ClassVar = ("x",)
    MATLAB: ClassVar = ""


class Points(Shape):
    """Piecewise-linear through ``(x, mu)`` points, constant beyond the first and last."""

    type: Literal["points"] = "points"
    points: tuple[tuple[float, float], ...]
    MATLAB: ClassVar = ""

    def params(self) -> tuple[float, ...]:
        return tuple(v for point in self.points for v in point)

    @classmethod
    def from_params(cls, values, span=None):
        values = list(values)
        return cls(points=tuple(zip(values[0::2], values[1::2])), span=span)


class Constant(Shape):
    """Sugeno output term: the constant ``value``."""

    type: Literal["constant"] = "constant"
    value: float
    PARAMS: ClassVar = ("value",)
    MATLAB: ClassVar = "constant"


class Linear(Shape):
    """Sugeno output term: ``sum(coefficients[i] * input_i) + constant`` (MATLAB ``linear [c1..cn k]``)."""

    type: Literal["linear"] = "linear"
    coefficients: tuple[float, ...]
    constant: float = 0.0
    MATLAB: ClassVar = "linear"

    def params(self) -> tuple[float, ...]:
        return (*self.coefficients, self.constant)

    @classmethod
    def from_params(cls, values, span=None):
        values = list(values)
        return cls(coefficients=tuple(values[:-1]), constant=values[-1] if values else 0.0, span=span)


Membership = Annotated[
    Triangle
    | Trapezoid
    | Gaussian
    | Gaussian2
    | Bell
    | Sigmoid
    | DiffSigmoid
    | ProdSigmoid
    | SShape
    | ZShape
    | LinearS
    | LinearZ
    | PiShape
    | Singleton
    | Points
    | Constant
    | Linear,
    Field(discriminator="type"),
]

SHAPES: dict[str, type[Shape]] = {
    cls.model_fields["type"].default: cls
    for cls in (
        Triangle,
        Trapezoid,
        Gaussian,
        Gaussian2,
        Bell,
        Sigmoid,
        DiffSigmoid,
        ProdSigmoid,
        SShape,
        ZShape,
        LinearS,
        LinearZ,
        PiShape,
        Singleton,
        Points,
        Constant,
        Linear,
    )
}
"""Shape name as written in rulebooks (``triangle``) -> class."""

SUGENO_SHAPES = frozenset({"constant", "linear"})
"""Shapes only a Sugeno output may use (and the only ones it may use)."""

MATLAB_NAMES: dict[str, str] = {cls.MATLAB: name for name, cls in SHAPES.items() if cls.MATLAB}
"""MATLAB's name (``trimf``) -> ours (``triangle``); our text also accepts MATLAB's names."""


def arity(shape: str) -> int | None:
    """How many parameters a shape takes, or None where the count varies (points, linear)."""
    cls = SHAPES[shape]
    return len(cls.PARAMS) if cls.PARAMS else None
