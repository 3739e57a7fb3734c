"""What the designer page shows, as pure functions from a rulebook's text to JSON-ready data.

Every number comes from the project's own code: the checker's diagnostics, the compiled
kernel's outputs (surface, defuzzified value), ``fuzzyc.plot.ruleview.rule_view`` for the fired
rules and their clipped consequents. The page only draws what these return. Problems the user
can fix come out as ``RequestError`` with a message; nothing here formats a traceback.
"""

from __future__ import annotations

import hashlib

import numpy as np

from fuzzyc.diagnostics import Diagnostic
from fuzzyc.model import FuzzyOutput
from fuzzyc.rules import RuleTable, leaves
from fuzzyc.source_edit import Edit, apply_edits

MF_SAMPLES = 201
"""Points per membership curve sent to the page: smooth at plot size, light to send per keystroke."""
SURFACE_GRID = 31
MAX_SURFACE_GRID = 101
MAX_RULE_ROWS = 16
EMPTY_CELL = "-"
DEFUZZ_MODES = ("matlab", "exact")


class RequestError(ValueError):
    """A request the page made that cannot be answered as asked; the message says why and what to do."""


def digest(data: str | bytes) -> str:
    """sha256 of text (as UTF-8) or bytes, hex."""
    return hashlib.sha256(data.encode("utf-8") if isinstance(data, str) else data).hexdigest()


def read(text: str, format: str, path: str | None):
    """(rulebook or None, diagnostics): the loader's parse and the full checker, as ``fuzzyc validate``."""
    from fuzzyc.loader import parse

    return parse(text, format, path)


def diagnostics_json(diagnostics: list[Diagnostic]) -> list[dict]:
    out = []
    for d in diagnostics:
        span = d.span
        out.append(
            {
                "code": d.code,
                "severity": d.severity,
                "line": d.line,
                "column": d.column,
                "end_line": span.end_line if span and span.end_line else d.line,
                "end_column": span.end_column if span and span.end_column else d.column + max(d.length, 1),
                "message": d.message,
                "hint": d.hint,
            }
        )
    return out


def expectations_json(rulebook, kernel=None) -> list[dict]:
    """Each ``expect`` statement of a rulebook without errors, as the page lists it: whether it
    holds (``passed``), fuzzyc's message, its line and column, and where it fails, the points that
    show it (``counterexample``: inputs and outputs, as ``--format json`` gives them). ``kernel``:
    the rulebook's matlab-mode kernel where the caller has one (else it is compiled)."""
    import fuzzyc

    results = []
    for result in fuzzyc.check_expectations(rulebook, kernel):
        span = result.expectation.span
        item = {"passed": bool(result.holds), "message": result.message}
        if span is not None:
            item.update(line=span.line, column=span.column)
        if result.counterexample:
            item["counterexample"] = [point.to_json() for point in result.counterexample]
        results.append(item)
    return results


def summary(rulebook) -> dict:
    """Names and ranges of the inputs and outputs, for the page's sliders and menus."""
    outputs = []
    for o in rulebook.outputs:
        outputs.append(
            {"name": o.name, "fuzzy": isinstance(o, FuzzyOutput), "range": list(o.range) if o.range else None}
        )
    return {
        "name": rulebook.name,
        "system": rulebook.system,
        "inputs": [{"name": v.name, "range": list(v.range), "unit": v.unit} for v in rulebook.inputs],
        "outputs": outputs,
    }


def memberships(rulebook) -> list[dict]:
    """Each variable's membership curves (MATLAB's plotmf), sampled for drawing."""
    from fuzzyc.plot.memberships import plottable, sample_term

    inputs = {v.name for v in rulebook.inputs}
    out = []
    for var in plottable(rulebook):
        lo, hi = var.range
        terms = []
        for term in var.terms:
            shape = term.membership
            if shape.type == "singleton":
                xs, mu = np.array([shape.x, shape.x]), np.array([0.0, 1.0])
            else:
                xs, mu = sample_term(shape, lo, hi, MF_SAMPLES)
            terms.append({"name": term.name, "x": _floats(xs), "mu": _floats(mu)})
        out.append(
            {
                "name": var.name,
                "role": "input" if var.name in inputs else "output",
                "range": [lo, hi],
                "unit": var.unit,
                "terms": terms,
            }
        )
    return out


def tables(rulebook) -> list[dict]:
    """Each rule table as a grid: headers, and every cell's term with where it is written."""
    out = []
    for block in rulebook.rules:
        if not isinstance(block, RuleTable):
            continue
        output = rulebook.output(block.output.name)
        terms = [t.name for t in output.terms] if isinstance(output, FuzzyOutput) else []
        out.append(
            {
                "output": block.output.name,
                "rows": [r.name for r in block.rows],
                "column": block.column.name,
                "header": [h.name for h in block.header],
                "terms": terms,
                "line": block.span.line if block.span else None,
                "entries": [
                    {
                        "keys": [k.name for k in entry.keys],
                        "cells": [
                            {"term": c.term, "line": c.span.line if c.span else None, "column": _column(c)}
                            for c in entry.cells
                        ],
                    }
                    for entry in block.entries
                ],
            }
        )
    return out


def edit_cell(text: str, format: str, path: str | None, table: int, row: int, column: int, term: str) -> str:
    """``text`` with one rule-table cell changed to ``term`` (or ``-``, empty), everything else kept."""
    rulebook, _ = read(text, format, path)
    if rulebook is None:
        raise RequestError("the text does not parse, so its table cannot be edited; fix the syntax errors first")
    blocks = [b for b in rulebook.rules if isinstance(b, RuleTable)]
    if not 0 <= table < len(blocks):
        raise RequestError(f"there is no table {table + 1}; the text has {len(blocks)}")
    block = blocks[table]
    if not (0 <= row < len(block.entries) and 0 <= column < len(block.entries[row].cells)):
        raise RequestError(f"table {table + 1} has no cell at row {row + 1}, column {column + 1}")
    output = rulebook.output(block.output.name)
    names = [t.name for t in output.terms] if isinstance(output, FuzzyOutput) else []
    if term != EMPTY_CELL and term not in names:
        raise RequestError(f"'{term}' is not a term of {block.output.name}; expected one of: {', '.join(names)}")
    cell = block.entries[row].cells[column]
    if cell.span is None or cell.span.end_column is None:
        raise RequestError("this table's cells were not read with their positions, so they cannot be edited in place")
    return apply_edits(text, [Edit(cell.span, term)])


def kernel_outputs(kernel) -> list[str]:
    return [o.name for o in kernel.outputs]


def held_point(rulebook, point: dict) -> dict[str, float]:
    """Every input's value from ``point`` (a number per input name), mid-range where missing."""
    values = {}
    for var in rulebook.inputs:
        raw = point.get(var.name)
        if raw is None:
            values[var.name] = (var.range[0] + var.range[1]) / 2
            continue
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not np.isfinite(raw):
            raise RequestError(f"the value of {var.name} must be a finite number, got {raw!r}")
        values[var.name] = float(raw)
    return values


def surface(rulebook, kernel, x: str, y: str, point: dict, output: str, grid: int = SURFACE_GRID) -> dict:
    """The output over inputs ``x`` and ``y``, the others held at ``point`` (MATLAB's gensurf)."""
    from fuzzyc.plot.surface import surface_grid

    names = [v.name for v in rulebook.inputs]
    if len(names) < 2:
        raise RequestError("a surface needs a rulebook with at least two inputs")
    for name in (x, y):
        if name not in names:
            raise RequestError(f"there is no input '{name}'; the inputs are {', '.join(names)}")
    if x == y:
        raise RequestError("choose two different inputs for the surface's axes")
    if output not in kernel_outputs(kernel):
        raise RequestError(f"there is no output '{output}'")
    if not isinstance(grid, int) or not 2 <= grid <= MAX_SURFACE_GRID:
        raise RequestError(f"the surface grid must be between 2 and {MAX_SURFACE_GRID} points per axis")
    hold = held_point(rulebook, point)
    X, Y, Z = surface_grid(kernel, rulebook, x, y, hold, grid, output)
    finite = Z[np.isfinite(Z)]
    return {
        "x": x,
        "y": y,
        "output": output,
        "xs": _floats(X[0]),
        "ys": _floats(Y[:, 0]),
        "z": _floats(Z),
        "zmin": float(finite.min()) if finite.size else 0.0,
        "zmax": float(finite.max()) if finite.size else 1.0,
        "hold": {k: v for k, v in hold.items() if k not in (x, y)},
    }


def evaluate(rulebook, kernel, point: dict) -> dict[str, float]:
    """Every output of the compiled kernel at ``point``."""
    hold = held_point(rulebook, point)
    row = np.array([[hold[i.name] for i in kernel.inputs]])
    values = np.asarray(kernel(row), dtype=float).reshape(-1)
    return {name: _float(v) for name, v in zip(kernel_outputs(kernel), values)}


def rule_view(rulebook, kernel, point: dict, output: str, defuzz: str, rules=None) -> dict:
    """The rule viewer (MATLAB's ruleview) at ``point``: the rules that fire, strongest first,
    their clipped consequents, the aggregated set and the defuzzified value."""
    from fuzzyc.compiler import explain
    from fuzzyc.plot.ruleview import rule_view as view_of

    hold = held_point(rulebook, point)
    values = evaluate(rulebook, kernel, hold)
    if output not in values:
        raise RequestError(f"there is no output '{output}'")
    out = rulebook.output(output)
    result = {"output": output, "value": values[output], "values": values, "defuzz": defuzz, "point": hold}
    if not isinstance(out, FuzzyOutput) or rulebook.system != "mamdani":
        why = "an expression output" if not isinstance(out, FuzzyOutput) else "a Sugeno output"
        return {**result, "note": f"'{output}' is {why}: it has no clipped sets to show", "rules": []}
    view = view_of(rulebook, hold, output, defuzz, kernel=kernel, rules=rules)
    plan_rules = kernel.plan.rules
    rows = []
    for strength, index in view.firing[:MAX_RULE_ROWS]:
        rule = view.rules[index]
        terms = [c.term for c in rule.consequents if c.variable == output]
        implied = sum(view.implied(strength, t, rulebook) for t in terms) if len(terms) > 1 else None
        rows.append(
            {
                "index": index,
                "line": rule.span.line if rule.span else None,
                "column": rule.span.column if rule.span else None,
                "text": plan_rules[index].text,
                "strength": float(strength),
                "terms": terms,
                "atoms": [
                    {"variable": a.variable, "term": a.term, "degree": float(explain.degree(a, rulebook, view.x))}
                    for a in leaves(rule.antecedent)
                ],
                "implied": _floats(implied if implied is not None else view.implied(strength, terms[0], rulebook)),
            }
        )
    return {
        **result,
        "x": view.x,
        "range": list(out.range),
        "samples": len(view.grid),
        "aggregated": _floats(view.aggregated),
        "fired": len(view.firing),
        "total": len(view.rules),
        "rules": rows,
    }


def _column(node) -> int | None:
    return node.span.column if node.span else None


def _float(v) -> float | None:
    v = float(v)
    return v if np.isfinite(v) else None


def _floats(a) -> list:
    """Numbers for JSON, rounded to what a plot can show; NaN and inf as null."""
    a = np.asarray(a, dtype=float)
    finite = np.isfinite(a)
    if finite.all():
        return np.round(a, 9).tolist()
    out = np.round(np.where(finite, a, 0.0), 9).astype(object)
    out[~finite] = None
    return out.tolist()
