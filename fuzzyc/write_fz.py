"""Rulebook model -> canonical ``.fz`` text (what ``fuzzyc fmt`` prints).

Canonical means: one fixed order (header, settings, inputs, outputs, rules as written), every
setting spelled out, numbers in their shortest exact form, tables aligned in columns, and only
the parentheses the grammar needs. Parsing the result gives an equal model.
"""

from __future__ import annotations

import json

from fuzzyc import expression as ex
from fuzzyc import rules as ru
from fuzzyc.membership import Points
from fuzzyc.model import ExpressionOutput, Rulebook

INDENT = "    "


def number(value: float) -> str:
    """Shortest text that reads back as exactly ``value``: ``15``, ``0.075``, ``1e-05``."""
    value = float(value)
    if value.is_integer() and abs(value) < 1e16:
        return str(int(value))
    return repr(value)


def string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)


def membership(shape) -> str:
    if isinstance(shape, Points):
        return "points(" + ", ".join(f"({number(x)}, {number(y)})" for x, y in shape.points) + ")"
    return f"{shape.type}(" + ", ".join(number(v) for v in shape.params()) + ")"


def range_(bounds) -> str:
    return f"[{number(bounds[0])}, {number(bounds[1])}]"


# ---- antecedents ---------------------------------------------------------------------
def antecedent(node, parent: str | None = None) -> str:
    if isinstance(node, ru.Is):
        words = [node.variable, "is"] + (["not"] if node.negated else []) + list(node.hedges) + [node.term]
        return " ".join(words)
    if isinstance(node, ru.Not):
        inner = antecedent(node.item, "not")
        return f"not {inner}"
    joiner = " and " if isinstance(node, ru.And) else " or "
    text = joiner.join(antecedent(item, node.kind) for item in node.items)
    # 'and' binds tighter than 'or'; anything else nested keeps its parentheses to stay the same tree.
    if parent is None or (parent == "or" and node.kind == "and"):
        return text
    return f"({text})"


def rule(node: ru.Rule) -> str:
    text = f"if {antecedent(node.antecedent)} then " + ", ".join(f"{c.variable} is {c.term}" for c in node.consequents)
    if node.weight != 1.0:
        text += f" weight {number(node.weight)}"
    return text


def table(node: ru.RuleTable) -> list[str]:
    head = f"table {node.output.name}" + (f" weight {number(node.weight)}" if node.weight != 1.0 else "")
    lines = [head, f"{INDENT}rows " + ", ".join(r.name for r in node.rows), f"{INDENT}columns {node.column.name}"]
    key_rows = [[k.name for k in e.keys] for e in node.entries]
    cell_rows = [[c.term or "-" for c in e.cells] for e in node.entries]
    n_keys = max([len(node.rows)] + [len(k) for k in key_rows])
    key_widths = [max([len(k[i]) for k in key_rows if i < len(k)] + [0]) for i in range(n_keys)]
    n_cols = max([len(node.header)] + [len(c) for c in cell_rows])
    header = [h.name for h in node.header]
    col_widths = [max([len(r[i]) for r in cell_rows + [header] if i < len(r)]) for i in range(n_cols)]
    key_text_width = sum(key_widths) + 2 * max(n_keys - 1, 0)

    def cells(values):
        return "  ".join(v.ljust(col_widths[i]) for i, v in enumerate(values)).rstrip()

    lines.append(f"{INDENT}{'':{key_text_width}}  |  {cells(header)}".rstrip())
    for keys, values in zip(key_rows, cell_rows):
        key_text = "  ".join(k.ljust(key_widths[i]) for i, k in enumerate(keys))
        lines.append(f"{INDENT}{key_text:{key_text_width}}  |  {cells(values)}".rstrip())
    return lines


# ---- expressions ---------------------------------------------------------------------
PRECEDENCE = {"+": 1, "-": 1, "*": 2, "/": 2, "neg": 3, "^": 4, "atom": 5}


def _precedence(node) -> int:
    if isinstance(node, ex.Binary):
        return PRECEDENCE[node.op]
    if isinstance(node, ex.Negate):
        return PRECEDENCE["neg"]
    return PRECEDENCE["atom"]


def _wrap(text: str, wrap: bool) -> str:
    return f"({text})" if wrap else text


def expression(node) -> str:
    if isinstance(node, ex.Number):
        return number(node.value) if node.value >= 0 else f"({number(node.value)})"
    if isinstance(node, ex.Name):
        return node.name
    if isinstance(node, ex.Call):
        return f"{node.function}(" + ", ".join(expression(a) for a in node.args) + ")"
    if isinstance(node, ex.Negate):
        return "-" + _wrap(expression(node.operand), _precedence(node.operand) < PRECEDENCE["neg"])
    own = PRECEDENCE[node.op]
    if node.op == "^":
        left = _wrap(expression(node.left), _precedence(node.left) < PRECEDENCE["atom"])
        right = _wrap(expression(node.right), _precedence(node.right) < PRECEDENCE["neg"])
        return f"{left}^{right}"
    left = _wrap(expression(node.left), _precedence(node.left) < own)
    right = _wrap(expression(node.right), _precedence(node.right) <= own)
    return f"{left} {node.op} {right}"


# ---- the whole rulebook --------------------------------------------------------------
def write_fz(rulebook: Rulebook) -> str:
    out = [f"rulebook {rulebook.name}"]
    if rulebook.description:
        out.append(f"description {string(rulebook.description)}")
    ops = rulebook.operators
    out += [
        "",
        f"system {rulebook.system}",
        f"and {ops.and_}",
        f"or {ops.or_}",
        f"implication {ops.implication}",
        f"aggregation {ops.aggregation}",
        f"defuzzify {ops.defuzzifier}",
    ]
    for var in rulebook.inputs:
        head = f"input {var.name} {range_(var.range)}"
        if var.unit is not None:
            head += f" unit {string(var.unit)}"
        if var.signal is not None:
            head += f" signal {var.signal}"
        if var.out_of_range != "clip":
            head += f" out_of_range {var.out_of_range}"
        out += ["", head] + _terms(var.terms)
    for var in rulebook.outputs:
        if isinstance(var, ExpressionOutput):
            head = f"output {var.name}" + (f" {range_(var.range)}" if var.range else "")
            if var.unit is not None:
                head += f" unit {string(var.unit)}"
            out += ["", f"{head} = {expression(var.expression)}"]
            continue
        head = f"output {var.name} {range_(var.range)}"
        if var.unit is not None:
            head += f" unit {string(var.unit)}"
        if var.default is not None:
            head += f" default {number(var.default)}"
        out += ["", head] + _terms(var.terms)
    previous = None
    for block in rulebook.rules:
        if isinstance(block, ru.RuleTable):
            out += [""] + table(block)
        else:
            if previous != "rule":
                out.append("")
            out.append(rule(block))
        previous = block.kind
    return "\n".join(out) + "\n"


def _terms(terms) -> list[str]:
    width = max((len(t.name) for t in terms), default=0) + 1
    return [f"{INDENT}{(t.name + ':').ljust(width)} {membership(t.membership)}" for t in terms]
