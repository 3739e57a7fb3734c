"""Every membership shape once, as array code, as MATLAB's Fuzzy Logic Toolbox computes it.

Each shape is ``shape(xp, x, *params)``: ``xp`` is the array namespace (``NUMPY`` here, the
torch backend's ``TorchOps``), ``x`` an array, the parameters in MATLAB order, each a number or
an array that broadcasts against ``x`` (the torch backend evaluates all terms of one shape at
once, ``x`` [B, n] against parameters [n]). The formulas follow the toolbox's index assignments
(``trimf`` is 0 outside ``[a, c]`` and 1 at ``x == b``, the degenerate shoulders ``a == b`` and
``b == c`` included) as selections (``where``), never as branches on a parameter's value, so one
text serves Python floats and differentiable tensors alike; divisions go through ``safe``, so no
parameter and no input (+-inf included) divides by zero.

The compiled loop's scalar definitions are in ``loop_numba``; the tests' reference evaluator
(``tests/reference_evaluator.py``, the oracle) is independent of both.
"""

from __future__ import annotations

import numpy as np

from fuzzyc import membership as mf


class NumpyOps:
    """The array operations the shapes use, for numpy (float64)."""

    where = staticmethod(np.where)
    minimum = staticmethod(np.minimum)
    maximum = staticmethod(np.maximum)
    exp = staticmethod(np.exp)
    abs = staticmethod(np.abs)
    # for expression outputs
    sqrt, log, tanh = staticmethod(np.sqrt), staticmethod(np.log), staticmethod(np.tanh)

    @staticmethod
    def safe(d):
        """``d`` with zeros replaced by 1: the divisor of a branch ``where`` does not take."""
        return np.where(d == 0, 1.0, d)

    @staticmethod
    def clip(x, lo, hi):
        # C order whatever x's: the inputs [n, B] arrive as a transposed [B, n] array, and the
        # interpreter reads each input's row
        # (in place where hi broadcasts into y: a scalar, or lo's shape; broadcast_shapes costs 3 us)
        y = np.maximum(x, lo, order="C")
        if type(y) is np.ndarray and (np.ndim(hi) == 0 or np.shape(hi) == np.shape(lo)):
            return np.minimum(y, hi, out=y)
        return np.minimum(y, hi)

    @staticmethod
    def logistic(t):
        """``1 / (1 + exp(-t))`` as the toolbox computes it. Past -t = 709 exp overflows and
        MATLAB's 1 / (1 + inf) is exactly 0, so say so without the overflow warning. ``t`` is NaN
        only where a slope of 0 meets an infinite input (0 * inf): flat, so 0.5 there too."""
        z = -t
        y = np.where(z > 709.0, 0.0, 1.0 / (1.0 + np.exp(np.minimum(z, 709.0))))
        return np.where(np.isnan(z), 0.5, y)

    @staticmethod
    def interp(x, xs, ys):
        """Piecewise-linear through (xs, ys), constant beyond the ends."""
        return np.interp(x, np.asarray(xs, float), np.asarray(ys, float))


NUMPY = NumpyOps()


def triangle(xp, x, a, b, c):
    left = xp.where((a < x) & (x < b), (x - a) / xp.safe(b - a), 0.0)
    right = xp.where((b < x) & (x < c), (c - x) / xp.safe(c - b), 0.0)
    return xp.where(x == b, 1.0, left + right)


def trapezoid(xp, x, a, b, c, d):
    y1 = xp.where(x >= b, 1.0, xp.where((a <= x) & (x < b), (x - a) / xp.safe(b - a), 0.0))
    y2 = xp.where(x <= c, 1.0, xp.where((c < x) & (x <= d), (d - x) / xp.safe(d - c), 0.0))
    return xp.minimum(y1, y2)


def gaussian(xp, x, sigma, c):
    return xp.exp(-((x - c) ** 2) / (2 * sigma**2))


def gaussian2(xp, x, sigma1, c1, sigma2, c2):
    y1 = xp.where(x <= c1, xp.exp(-((xp.minimum(x, c1) - c1) ** 2) / (2 * sigma1**2)), 1.0)
    y2 = xp.where(x >= c2, xp.exp(-((xp.maximum(x, c2) - c2) ** 2) / (2 * sigma2**2)), 1.0)
    return y1 * y2


def bell(xp, x, a, b, c):
    tmp = ((x - c) / a) ** 2
    return 1.0 / (1.0 + tmp**b)


def sigmoid(xp, x, a, c):
    return xp.logistic(a * (x - c))


def dsigmoid(xp, x, a1, c1, a2, c2):
    return xp.abs(sigmoid(xp, x, a1, c1) - sigmoid(xp, x, a2, c2))


def psigmoid(xp, x, a1, c1, a2, c2):
    return sigmoid(xp, x, a1, c1) * sigmoid(xp, x, a2, c2)


def s_shape(xp, x, a, b):
    mid = (a + b) / 2
    w = xp.safe(b - a)
    y = xp.where((a < x) & (x <= mid), 2 * ((x - a) / w) ** 2, 0.0)
    y = xp.where((mid < x) & (x <= b), 1 - 2 * ((b - x) / w) ** 2, y)
    y = xp.where(b <= x, 1.0, y)
    return xp.where(a >= b, xp.where(x >= mid, 1.0, 0.0), y)


def z_shape(xp, x, a, b):
    mid = (a + b) / 2
    w = xp.safe(b - a)
    y = xp.where(x <= a, 1.0, 0.0)
    y = xp.where((a < x) & (x <= mid), 1 - 2 * ((x - a) / w) ** 2, y)
    y = xp.where((mid < x) & (x <= b), 2 * ((b - x) / w) ** 2, y)
    y = xp.where(b <= x, 0.0, y)
    return xp.where(a >= b, xp.where(x <= mid, 1.0, 0.0), y)


def pi_shape(xp, x, a, b, c, d):
    return s_shape(xp, x, a, b) * z_shape(xp, x, c, d)


def linear_s(xp, x, a, b):
    return xp.where(a == b, xp.where(x >= a, 1.0, 0.0), xp.clip((x - a) / xp.safe(b - a), 0.0, 1.0))


def linear_z(xp, x, a, b):
    return xp.where(a == b, xp.where(x < a, 1.0, 0.0), xp.clip((b - x) / xp.safe(b - a), 0.0, 1.0))


def singleton(xp, x, value):
    return xp.where(x == value, 1.0, 0.0)


def points(xp, x, *flat):
    return xp.interp(x, flat[0::2], flat[1::2])


FUNCTIONS = {
    "triangle": triangle,
    "trapezoid": trapezoid,
    "gaussian": gaussian,
    "gaussian2": gaussian2,
    "bell": bell,
    "sigmoid": sigmoid,
    "dsigmoid": dsigmoid,
    "psigmoid": psigmoid,
    "s": s_shape,
    "z": z_shape,
    "linear_s": linear_s,
    "linear_z": linear_z,
    "pi": pi_shape,
    "singleton": singleton,
    "points": points,
}

PIECEWISE_LINEAR = frozenset({"triangle", "trapezoid", "points", "linear_s", "linear_z"})
"""Shapes whose graph is a polyline (exact mode integrates them in closed form)."""


def evaluate(shape, x):
    """Membership degree of ``shape`` at ``x`` (array), in float64."""
    x = np.asarray(x, dtype=float)
    with np.errstate(all="ignore"):  # only far inputs reach inf/0 limits; values stay right
        y = FUNCTIONS[shape.type](NUMPY, x, *[float(p) for p in shape.params()])
    return np.asarray(np.broadcast_to(y, x.shape), dtype=float)


def on_grid(shape, grid):
    """Membership sampled on an output grid. A singleton is a spike at the nearest sample."""
    if isinstance(shape, mf.Singleton):
        y = np.zeros(len(grid))
        y[int(np.argmin(np.abs(grid - shape.x)))] = 1.0
        return y
    return evaluate(shape, grid)


def vertices(shape_type: str, p) -> list[tuple]:
    """Vertices (y, mu) of a piecewise-linear shape from its parameters ``p`` (MATLAB order;
    numbers, or tensors for the torch backend's exact mode), in order. Beyond its first and last
    vertex a shape keeps that vertex's value."""
    if shape_type == "triangle":
        return [(p[0], 0.0), (p[1], 1.0), (p[2], 0.0)]
    if shape_type == "trapezoid":
        return [(p[0], 0.0), (p[1], 1.0), (p[2], 1.0), (p[3], 0.0)]
    if shape_type == "linear_s":  # a == b: a vertical edge, 1 from a on (the right limit)
        return [(p[0], 0.0), (p[1], 1.0)]
    if shape_type == "linear_z":
        return [(p[0], 1.0), (p[1], 0.0)]
    if shape_type == "points":
        return [(p[2 * i], p[2 * i + 1]) for i in range(len(p) // 2)]
    raise ValueError(f"{shape_type} is not piecewise linear")
