"""A slow, obviously-correct evaluator: one row at a time, plain loops over rules and samples,
membership functions transcribed from the toolbox's index assignments: the tests' oracle,
independent of the compiler (it imports nothing from ``fuzzyc.compiler``).

``evaluate(rulebook, {input: value}, defuzz)`` -> {output: value}. ``exact`` integrates the
aggregated set with scipy's adaptive quadrature split at the terms' parameters and where a
fired term crosses its clip level (a kink quadrature can step over at low strengths), so compare
exact mode against it with a tolerance around 1e-7 of the range. The bisector is where that
integral reaches half the area (a root of it, by brentq); mom, som and lom read the set where
the aggregated set is at its top, found from a dense sample, the kinks, and bounded
maximisation near the best samples. Where the answer is not a continuous function of the
inputs (a vanishing area, the half area reached in a gap, the top reached in several separate
places) or rounding decides it (a top set whose edge one rounding of the set moves by more than
1e-6 of the range), the reference declines: NaN.
"""

from __future__ import annotations

import math
import sys
import warnings

from scipy.integrate import quad as _quad
from scipy.optimize import brentq, minimize_scalar

from fuzzyc import expression as ex
from fuzzyc.model import ExpressionOutput, FuzzyOutput
from fuzzyc.rules import HEDGES, And, Is, Not


def quad(f, a, b, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # kinks slow convergence; the tolerance is still met closely
        return _quad(f, a, b, **kw)


def _sig(x, a, c):
    z = -a * (x - c)
    if z > 700:
        return 0.0
    return 1.0 / (1.0 + math.exp(z))


def mf(shape, x: float) -> float:
    return membership(shape.type, [float(v) for v in shape.params()], x)


def membership(t: str, p: list[float], x: float) -> float:
    """The membership of ``x`` in the shape of type ``t`` with parameters ``p``."""
    if t == "triangle":
        a, b, c = p
        y = 0.0
        if a != b and a < x < b:
            y = (x - a) / (b - a)
        if b != c and b < x < c:
            y = (c - x) / (c - b)
        if x == b:
            y = 1.0
        return y
    if t == "trapezoid":
        a, b, c, d = p
        y1 = 1.0 if x >= b else 0.0
        if a != b and a <= x < b:
            y1 = (x - a) / (b - a)
        y2 = 1.0 if x <= c else 0.0
        if c != d and c < x <= d:
            y2 = (d - x) / (d - c)
        return min(y1, y2)
    if t == "gaussian":
        sigma, c = p
        return math.exp(-((x - c) ** 2) / (2 * sigma**2)) if math.isfinite(x) else 0.0
    if t == "gaussian2":
        s1, c1, s2, c2 = p
        y1 = math.exp(-((x - c1) ** 2) / (2 * s1**2)) if x <= c1 else 1.0
        y2 = math.exp(-((x - c2) ** 2) / (2 * s2**2)) if x >= c2 else 1.0
        return y1 * y2
    if t == "bell":
        a, b, c = p
        return 1.0 / (1.0 + (((x - c) / a) ** 2) ** b)
    if t == "sigmoid":
        return 0.5 if p[0] == 0 else _sig(x, *p)
    if t == "dsigmoid":
        return abs(mf_sig(x, p[0], p[1]) - mf_sig(x, p[2], p[3]))
    if t == "psigmoid":
        return mf_sig(x, p[0], p[1]) * mf_sig(x, p[2], p[3])
    if t == "s":
        return _smf(x, *p)
    if t == "z":
        return _zmf(x, *p)
    if t == "pi":
        return _smf(x, p[0], p[1]) * _zmf(x, p[2], p[3])
    if t == "linear_s":
        a, b = p
        if a == b:
            return 1.0 if x >= a else 0.0
        return 0.0 if x < a else 1.0 if x > b else (x - a) / (b - a)
    if t == "linear_z":
        a, b = p
        if a == b:
            return 1.0 if x < a else 0.0
        return 1.0 if x < a else 0.0 if x > b else (b - x) / (b - a)
    if t == "singleton":
        return 1.0 if x == p[0] else 0.0
    if t == "points":
        xs, ys = p[0::2], p[1::2]
        if x <= xs[0]:
            return ys[0]
        if x >= xs[-1]:
            return ys[-1]
        for i in range(len(xs) - 1):
            if xs[i] <= x <= xs[i + 1]:
                if xs[i + 1] == xs[i]:
                    return ys[i + 1]
                # a convex combination, t clamped: never outside [y_i, y_i+1] (the difference form
                # rounded to -1e-16 at a breakpoint whose y is 0)
                t = min(1.0, (x - xs[i]) / (xs[i + 1] - xs[i]))
                return (1.0 - t) * ys[i] + t * ys[i + 1]
    raise ValueError(t)


def mf_sig(x, a, c):
    return 0.5 if a == 0 else _sig(x, a, c)


def _smf(x, a, b):
    if a >= b:
        return 1.0 if x >= (a + b) / 2 else 0.0
    if x <= a:
        return 0.0
    if x <= (a + b) / 2:
        return 2 * ((x - a) / (b - a)) ** 2
    if x <= b:
        return 1 - 2 * ((b - x) / (b - a)) ** 2
    return 1.0


def _zmf(x, a, b):
    if a >= b:
        return 1.0 if x <= (a + b) / 2 else 0.0
    if x <= a:
        return 1.0
    if x <= (a + b) / 2:
        return 1 - 2 * ((x - a) / (b - a)) ** 2
    if x <= b:
        return 2 * ((b - x) / (b - a)) ** 2
    return 0.0


def _antecedent(node, rb, values) -> float:
    ops = rb.operators
    if isinstance(node, Is):
        var = rb.input(node.variable)
        term = next(t for t in var.terms if t.name == node.term)
        mu = mf(term.membership, values[node.variable])
        for hedge in node.hedges:
            mu = mu ** HEDGES[hedge]
        return 1.0 - mu if node.negated else mu
    if isinstance(node, Not):
        return 1.0 - _antecedent(node.item, rb, values)
    vals = [_antecedent(i, rb, values) for i in node.items]
    out = vals[0]
    for v in vals[1:]:
        if isinstance(node, And):
            out = min(out, v) if ops.and_ == "min" else out * v
        else:
            out = max(out, v) if ops.or_ == "max" else out + v - out * v
    return out


def firing(rb, values) -> list[float]:
    """Each rule's firing strength (times its weight), in ``expanded_rules()`` order."""
    return [r.weight * _antecedent(r.antecedent, rb, values) for r in rb.expanded_rules()]


def _apply_policy(rb, row):
    values, blank = {}, False
    for var in rb.inputs:
        x = float(row[var.name])
        lo, hi = var.range
        if math.isnan(x) and var.out_of_range != "nan":
            raise ValueError(f"input {var.name} is NaN")
        if var.out_of_range == "error" and not (lo <= x <= hi):
            raise ValueError(f"input {var.name} out of range")
        if var.out_of_range == "nan" and not (lo <= x <= hi):
            blank = True
            x = lo if math.isnan(x) else x
        if var.out_of_range != "matlab":
            x = min(max(x, lo), hi)
        values[var.name] = x
    return values, blank


def _aggregated(rb, out, values, strengths):
    """mu(y) of the aggregated output set, as a function (loops over rules). Rules that do not
    fire are left out: a zero strength adds nothing under any implication and aggregation."""
    ops = rb.operators
    terms = {t.name: (t.membership.type, [float(v) for v in t.membership.params()]) for t in out.terms}
    implied = [
        (w, *terms[c.term])
        for w, r in zip(strengths, rb.expanded_rules())
        if w > 0
        for c in r.consequents
        if c.variable == out.name
    ]

    def mu(y):
        acc = 0.0
        for w, kind, params in implied:
            m = membership(kind, params, y)
            v = min(w, m) if ops.implication == "min" else w * m
            if ops.aggregation == "max":
                acc = max(acc, v)
            elif ops.aggregation == "sum":
                acc = acc + v
            else:
                acc = acc + v - acc * v
        return acc

    return mu


def _matlab_defuzz(xs, ms, method, no_fire):
    total = sum(ms)
    if method == "centroid":
        return sum(x * m for x, m in zip(xs, ms)) / total if total > 0 else no_fire
    if method == "bisector":
        if total <= 0:
            return no_fire
        run = 0.0
        for x, m in zip(xs, ms):
            run += m
            if run >= total / 2:
                return x
    top = max(ms)
    if top <= 0:
        return no_fire
    at = [x for x, m in zip(xs, ms) if m == top]
    if method == "mom":
        return sum(at) / len(at)
    if method == "som":
        best = at[0]
        for x in at:
            if abs(x) < abs(best):
                best = x
        return best
    if method == "lom":
        best = at[0]
        for x in at:
            if abs(x) > abs(best):
                best = x
        return best
    raise ValueError(method)


def _grid(lo, hi, n):
    return [lo + (k * (hi - lo)) / (n - 1) for k in range(n - 1)] + [hi]


def _nearest_singletons(rb, out, xs):
    return {
        t.name: min(range(len(xs)), key=lambda k: abs(xs[k] - t.membership.x))
        for t in out.terms
        if t.membership.type == "singleton"
    }


def evaluate(rb, row: dict, defuzz: str = "matlab", samples: int = 101) -> dict:
    values, blank = _apply_policy(rb, row)
    strengths = firing(rb, values)
    results: dict = {}
    for out in rb.outputs:
        if not isinstance(out, FuzzyOutput):
            continue
        fired = [
            (w, r) for w, r in zip(strengths, rb.expanded_rules()) if any(c.variable == out.name for c in r.consequents)
        ]
        if rb.system == "sugeno":
            num = den = 0.0
            for w, r in fired:
                for c in r.consequents:
                    if c.variable != out.name:
                        continue
                    shape = next(t for t in out.terms if t.name == c.term).membership
                    if shape.type == "constant":
                        z = shape.value
                    else:
                        z = shape.constant + sum(k * values[v.name] for k, v in zip(shape.coefficients, rb.inputs))
                    num += w * z
                    den += w
            if den == 0:
                results[out.name] = out.no_fire_value
            else:
                results[out.name] = num if rb.operators.defuzzifier == "wtsum" else num / den
            continue
        mu = _aggregated(rb, out, values, strengths)
        lo, hi = out.range
        if defuzz == "matlab":
            xs = _grid(lo, hi, samples)
            spikes = _nearest_singletons(rb, out, xs)
            if spikes:
                ms = [_mu_with_spikes(rb, out, strengths, k, x, spikes) for k, x in enumerate(xs)]
            else:
                ms = [mu(x) for x in xs]
            results[out.name] = _matlab_defuzz(xs, ms, rb.operators.defuzzifier, out.no_fire_value)
        else:
            results[out.name] = _exact(rb, out, mu, fired)
    for out in rb.outputs:
        if isinstance(out, ExpressionOutput):
            results[out.name] = None
    pending = [o for o in rb.outputs if isinstance(o, ExpressionOutput)]
    while pending:
        for o in list(pending):
            deps = [n.name for n in ex.names(o.expression) if rb.input(n.name) is None]
            if all(results.get(d) is not None for d in deps):
                results[o.name] = _expr(o.expression, values, results)
                pending.remove(o)
    if blank:
        results = {k: math.nan for k in results}
    return {o.name: results[o.name] for o in rb.outputs}


def _exact(rb, out, mu, fired) -> float:
    """The exact-mode value of one output: quadrature of the aggregated set ``mu``."""
    lo, hi = out.range
    method = rb.operators.defuzzifier
    cuts = _kinks(rb, out, fired)
    areas = [quad(mu, a, b, epsabs=1e-13, epsrel=1e-12, limit=400)[0] for a, b in zip(cuts[:-1], cuts[1:])]
    total = sum(areas)
    if total <= 0:
        return out.no_fire_value
    if total < 1e-10 * (hi - lo):
        return math.nan  # a vanishing set: its centroid is beyond this quadrature
    if method == "centroid":
        moment = sum(
            quad(lambda y: y * mu(y), a, b, epsabs=1e-13, epsrel=1e-12, limit=400)[0]
            for a, b in zip(cuts[:-1], cuts[1:])
        )
        return moment / total
    if method == "bisector":
        return _bisector(mu, cuts, areas, total)
    return _of_maxima(mu, cuts, method)


def _kinks(rb, out, fired) -> list[float]:
    """Every term's parameters inside the range, the ends, and where a fired term crosses its clip level."""
    lo, hi = out.range
    cuts = {lo, hi} | {float(p) for t in out.terms for p in t.membership.params() if lo < p < hi}
    if rb.operators.implication == "min":
        for w, r in fired:
            for c in r.consequents:
                if c.variable == out.name and 0 < w < 1:
                    shape = next(t for t in out.terms if t.name == c.term).membership
                    cuts |= _crossings(shape, w, lo, hi)
    return sorted(cuts)


def _bisector(mu, cuts, areas, total) -> float:
    """Where the area to the left is half the total; NaN where half is reached in a gap (any point there is one)."""
    half, before = total / 2, 0.0
    for (a, b), area in zip(zip(cuts[:-1], cuts[1:]), areas):
        if before + area >= half:
            left = lambda y, a=a, before=before: (  # noqa: E731
                before + quad(mu, a, y, epsabs=1e-14, epsrel=1e-13, limit=400)[0] - half
            )
            y = b if left(b) <= 0 else brentq(left, a, b, xtol=1e-14)
            if mu(y) <= 0:
                return math.nan
            return y
        before += area
    return cuts[-1]


ROUNDING = sys.float_info.epsilon
"""One rounding of the set, relative to its top."""
CONDITION = 1e-6
"""How far (relative to the range) one rounding of the set may move the top set's edge before the
reference declines: the tolerance the maxima of smooth sets are compared to."""


def _of_maxima(mu, cuts, method, n=2001) -> float:
    """mom, som or lom of the set where ``mu`` reaches its top; NaN where that set is in several
    parts, or where rounding places its edge: the set leaves its top so slowly there (7e-12 per
    unit, seen, where probabilistic OR added a falling term to one at 1 - 6e-12) that one
    rounding of the set moves the edge by more than ``CONDITION`` of the range."""
    lo, hi = cuts[0], cuts[-1]
    ys = sorted(set(cuts) | {lo + (hi - lo) * k / (n - 1) for k in range(n)})
    ms = [mu(y) for y in ys]
    # kinks are in ``cuts``; a smooth or probabilistic-OR top between samples is found by maximising
    best = sorted(range(len(ys)), key=lambda k: -ms[k])[:3]
    for k in best:
        a, b = ys[max(k - 1, 0)], ys[min(k + 1, len(ys) - 1)]
        if b > a:
            found = minimize_scalar(lambda y: -mu(y), bounds=(a, b), method="bounded", options={"xatol": 1e-14})
            ys.append(float(found.x))
            ms.append(mu(float(found.x)))
    order = sorted(range(len(ys)), key=lambda k: ys[k])
    ys, ms = [ys[k] for k in order], [ms[k] for k in order]
    top = max(ms)
    level = top - 1e-12 * max(top, 1.0)
    parts: list[list[float]] = []  # [start, end] of each run of samples at the top
    slopes = []  # how fast the set falls away from each edge: to the sample outside it
    for k, (y, m) in enumerate(zip(ys, ms)):
        if m < level:
            continue
        gap_before = (
            k == 0 or ms[k - 1] < level or any(mu(ys[k - 1] + (y - ys[k - 1]) * f) < level for f in (0.25, 0.5, 0.75))
        )
        if not parts or gap_before:
            start = y
            if k > 0 and ms[k - 1] < level:
                start = _edge(mu, level, ys[k - 1], y)
                slopes.append((level - ms[k - 1]) / max(start - ys[k - 1], 1e-300))
            parts.append([start, y])
        else:
            parts[-1][1] = y
        if k + 1 < len(ys) and ms[k + 1] < level:
            parts[-1][1] = _edge(mu, level, ys[k + 1], y)
            slopes.append((level - ms[k + 1]) / max(ys[k + 1] - parts[-1][1], 1e-300))
    if len(parts) > 1 or any(ROUNDING * max(top, 1.0) > CONDITION * (hi - lo) * s for s in slopes):
        return math.nan
    a, b = parts[0]
    if method == "mom":
        return (a + b) / 2
    if method == "som":
        return 0.0 if a <= 0 <= b else min((a, b), key=abs)
    return max((b, a), key=abs) if abs(a) != abs(b) else a


def _edge(mu, level, outside, inside) -> float:
    """Where ``mu`` reaches ``level`` between a point below it and one at it."""
    if mu(outside) >= level:
        return outside
    return brentq(lambda y: mu(y) - level, min(outside, inside), max(outside, inside), xtol=1e-15)


def _crossings(shape, level, lo, hi, n=801):
    """Where ``mf(shape, y) == level`` on [lo, hi]: sign changes on a grid that holds the
    shape's parameters (so a piecewise-linear shape crosses at most once between two points),
    refined."""
    kind, params = shape.type, [float(v) for v in shape.params()]
    ys = sorted({lo + (hi - lo) * k / (n - 1) for k in range(n)} | {p for p in params if lo < p < hi})
    d = [membership(kind, params, y) - level for y in ys]
    out = set()
    for k in range(len(ys) - 1):
        if d[k] == 0:
            out.add(ys[k])
        elif d[k] * d[k + 1] < 0:
            out.add(brentq(lambda y: membership(kind, params, y) - level, ys[k], ys[k + 1], xtol=1e-15))
    return out


def _mu_with_spikes(rb, out, strengths, k, x, spikes):
    ops = rb.operators
    acc = 0.0
    for w, r in zip(strengths, rb.expanded_rules()):
        for c in r.consequents:
            if c.variable != out.name:
                continue
            term = next(t for t in out.terms if t.name == c.term)
            m = (1.0 if spikes[term.name] == k else 0.0) if term.name in spikes else mf(term.membership, x)
            v = min(w, m) if ops.implication == "min" else w * m
            acc = (
                max(acc, v) if ops.aggregation == "max" else acc + v if ops.aggregation == "sum" else acc + v - acc * v
            )
    return acc


def _expr(e, values, results):
    if isinstance(e, ex.Number):
        return e.value
    if isinstance(e, ex.Name):
        return values[e.name] if e.name in values else results[e.name]
    if isinstance(e, ex.Negate):
        return -_expr(e.operand, values, results)
    if isinstance(e, ex.Binary):
        a, b = _expr(e.left, values, results), _expr(e.right, values, results)
        if e.op == "+":
            return a + b
        if e.op == "-":
            return a - b
        if e.op == "*":
            return a * b
        if e.op == "/":
            return a / b if b else (math.copysign(math.inf, a) if a else math.nan)
        return a**b
    args = [_expr(a, values, results) for a in e.args]
    f = e.function
    if f == "min":
        return min(args)
    if f == "max":
        return max(args)
    if f == "clip":
        return min(max(args[0], args[1]), args[2])
    return {"abs": abs, "sqrt": math.sqrt, "exp": math.exp, "log": math.log, "tanh": math.tanh}[f](args[0])
