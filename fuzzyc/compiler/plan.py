"""The compile plan: a rulebook flattened into index tables, built once.

Everything later stages need is numbered here: inputs, the membership rows (one per input term a
rule reads), atoms (``x is [not] [hedges] t``), antecedent nodes (binary after common
subexpressions are shared), rules with their consequents, and outputs in evaluation order.
Names stay in the plan only as data (for ``explain`` and error messages); generated code refers
to everything by index.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from fuzzyc import expression as ex
from fuzzyc.membership import Constant, Linear
from fuzzyc.model import ExpressionOutput, FuzzyOutput, Rulebook
from fuzzyc.rules import HEDGES, And, Is, Not, Or

DEFAULT_SAMPLES = 101


class PlanError(ValueError):
    """The rulebook cannot be compiled (the checker should have said so first)."""


@dataclass(frozen=True)
class InputPlan:
    index: int
    name: str
    signal: str
    range: tuple[float, float]
    policy: str

    @property
    def lo(self) -> float:
        return float(self.range[0])

    @property
    def hi(self) -> float:
        return float(self.range[1])


@dataclass(frozen=True)
class MembershipRow:
    """One input term whose membership degree the rules read."""

    input: int
    term: str
    shape: object  # a fuzzyc.membership shape


@dataclass(frozen=True)
class Atom:
    row: int  # MembershipRow index
    power: float  # product of the hedges' powers (1: none)
    negated: bool


@dataclass(frozen=True)
class Node:
    """``op`` over ``children``: ids of atoms (0..n_atoms-1) or of earlier nodes."""

    op: str  # "and" | "or" | "not"
    children: tuple[int, ...]


@dataclass(frozen=True)
class RulePlan:
    index: int
    root: int  # an atom or node id
    weight: float
    consequents: tuple[tuple[int, int], ...]  # (output index, term index)
    text: str
    line: int | None


@dataclass(frozen=True)
class TermPlan:
    name: str
    shape: object


@dataclass(frozen=True)
class FuzzyOutputPlan:
    index: int
    name: str
    range: tuple[float, float]
    terms: tuple[TermPlan, ...]
    no_fire: float
    rules: tuple[tuple[int, int], ...]  # (rule index, term index), grouped by term

    @property
    def lo(self) -> float:
        return float(self.range[0])

    @property
    def hi(self) -> float:
        return float(self.range[1])


@dataclass(frozen=True)
class ExpressionOutputPlan:
    index: int
    name: str
    range: tuple[float, float] | None
    expression: object
    reads: tuple[tuple[str, int], ...]  # ("input" | "output", index)


@dataclass(frozen=True)
class Plan:
    name: str
    system: str
    and_: str
    or_: str
    implication: str
    aggregation: str
    defuzzifier: str
    inputs: tuple[InputPlan, ...]
    rows: tuple[MembershipRow, ...]
    atoms: tuple[Atom, ...]
    nodes: tuple[Node, ...]
    rules: tuple[RulePlan, ...]
    outputs: tuple[FuzzyOutputPlan | ExpressionOutputPlan, ...]
    order: tuple[int, ...]  # output indices in evaluation order
    samples: int = DEFAULT_SAMPLES
    node_levels: tuple[int, ...] = field(default=())

    @property
    def n_atoms(self) -> int:
        return len(self.atoms)

    @property
    def fuzzy_outputs(self) -> tuple[FuzzyOutputPlan, ...]:
        return tuple(o for o in self.outputs if isinstance(o, FuzzyOutputPlan))

    @property
    def reducible(self) -> bool:
        """Whether rules may be merged per output term before the grid: max aggregation with
        either implication, or sum aggregation with prod (both distribute over the term)."""
        return self.aggregation == "max" or (self.aggregation == "sum" and self.implication == "prod")


def _rule_text(rule) -> str:
    def ante(a) -> str:
        if isinstance(a, Is):
            words = [a.variable, "is"] + (["not"] if a.negated else []) + list(a.hedges) + [a.term]
            return " ".join(words)
        if isinstance(a, Not):
            return f"not ({ante(a.item)})"
        joiner = " and " if isinstance(a, And) else " or "
        return "(" + joiner.join(ante(i) for i in a.items) + ")" if len(a.items) > 1 else ante(a.items[0])

    text = ante(rule.antecedent)
    if text.startswith("(") and text.endswith(")"):
        text = text[1:-1]
    then = ", ".join(f"{c.variable} is {c.term}" for c in rule.consequents)
    weight = f" weight {rule.weight:g}" if rule.weight != 1 else ""
    return f"if {text} then {then}{weight}"


class _Builder:
    def __init__(self, rulebook: Rulebook):
        self.rb = rulebook
        self.inputs = {v.name: i for i, v in enumerate(rulebook.inputs)}
        self.rows: list[MembershipRow] = []
        self.row_ids: dict[tuple[int, str], int] = {}
        self.atoms: list[Atom] = []
        self.atom_ids: dict[Atom, int] = {}
        self.nary: list[tuple[str, tuple[int, ...]]] = []  # provisional nodes, ids offset later

    def row(self, input_index: int, term: str) -> int:
        key = (input_index, term)
        if key not in self.row_ids:
            var = self.rb.inputs[input_index]
            found = next((t for t in var.terms if t.name == term), None)
            if found is None:
                raise PlanError(f"input '{var.name}' has no term '{term}'")
            self.row_ids[key] = len(self.rows)
            self.rows.append(MembershipRow(input_index, term, found.membership))
        return self.row_ids[key]

    def atom(self, leaf: Is) -> int:
        if leaf.variable not in self.inputs:
            raise PlanError(f"rule reads '{leaf.variable}', which is not an input")
        power = 1.0
        for hedge in leaf.hedges:
            if hedge not in HEDGES:
                raise PlanError(f"unknown hedge '{hedge}'")
            power *= HEDGES[hedge]
        atom = Atom(self.row(self.inputs[leaf.variable], leaf.term), power, bool(leaf.negated))
        if atom not in self.atom_ids:
            self.atom_ids[atom] = len(self.atoms)
            self.atoms.append(atom)
        return self.atom_ids[atom]

    def tree(self, a):
        """An antecedent as ("atom", id) or (op, [children]) with nested same-op nodes merged."""
        if isinstance(a, Is):
            return ("atom", self.atom(a))
        if isinstance(a, Not):
            inner = self.tree(a.item)
            if inner[0] == "atom":
                # not (x is [hedges] t) is x is not [hedges] t: 1 - mu^p, one atom
                atom = self.atoms[inner[1]]
                flipped = Atom(atom.row, atom.power, not atom.negated)
                if flipped not in self.atom_ids:
                    self.atom_ids[flipped] = len(self.atoms)
                    self.atoms.append(flipped)
                return ("atom", self.atom_ids[flipped])
            return ("not", [inner])
        op = "and" if isinstance(a, And) else "or"
        children = []
        for item in a.items:
            child = self.tree(item)
            if child[0] == op:
                children.extend(child[1])  # and/or are associative: flatten
            else:
                children.append(child)
        if len(children) == 1:
            return children[0]
        return (op, children)


def _share_pairs(nary: list[list], op: str, next_id, pair_ids: dict) -> None:
    """Greedy common-subexpression sharing for one commutative, associative op: repeatedly
    replace the pair of operands shared by most nodes with one new node, so a table of rules
    like ``a_i and b_j and c_k`` costs i*j + i*j*k binary ops instead of 2*i*j*k."""
    while True:
        counts: Counter = Counter()
        for kids in nary:
            if len(kids) > 2:
                uniq = sorted(set(kids))
                for i in range(len(uniq)):
                    for j in range(i + 1, len(uniq)):
                        counts[(uniq[i], uniq[j])] += 1
        if not counts:
            break
        pair, count = max(counts.items(), key=lambda kv: (kv[1], -kv[0][0], -kv[0][1]))
        if count < 2:
            # no more sharing: split the rest left to right
            pair = None
        for kids in nary:
            if len(kids) <= 2:
                continue
            if pair is None:
                a, b = kids[0], kids[1]
            elif pair[0] in kids and pair[1] in kids:
                a, b = pair
            else:
                continue
            key = (op, min(a, b), max(a, b))
            if key not in pair_ids:
                pair_ids[key] = next_id()
            kids.remove(a)
            kids.remove(b)
            kids.insert(0, pair_ids[key])
        if pair is None:
            continue


def _topological_outputs(rulebook: Rulebook) -> tuple[int, ...]:
    names = {o.name: i for i, o in enumerate(rulebook.outputs)}
    deps = {}
    for i, o in enumerate(rulebook.outputs):
        if isinstance(o, ExpressionOutput):
            deps[i] = sorted({names[n.name] for n in ex.names(o.expression) if n.name in names and rulebook.input(n.name) is None})
        else:
            deps[i] = []
    order, state = [], {}

    def visit(i, stack):
        if state.get(i) == 2:
            return
        if state.get(i) == 1:
            cycle = " -> ".join(rulebook.outputs[j].name for j in stack + [i])
            raise PlanError(f"outputs depend on each other in a cycle: {cycle}")
        state[i] = 1
        for d in deps[i]:
            visit(d, stack + [i])
        state[i] = 2
        order.append(i)

    for i in range(len(rulebook.outputs)):
        visit(i, [])
    return tuple(order)


def build_plan(rulebook: Rulebook, samples: int = DEFAULT_SAMPLES) -> Plan:
    """Number everything once; raise PlanError for what cannot be compiled."""
    ops = rulebook.operators
    b = _Builder(rulebook)
    out_index = {o.name: i for i, o in enumerate(rulebook.outputs)}

    # Antecedent trees, then shared binary nodes.
    rule_models = rulebook.expanded_rules()
    trees = [b.tree(r.antecedent) for r in rule_models]
    n_atoms = len(b.atoms)
    nodes: list[tuple[str, list[int]]] = []
    node_ids: dict = {}

    def new_id():
        nodes.append(None)  # filled below
        return n_atoms + len(nodes) - 1

    # Post-order: children first, collecting n-ary nodes per op for pair sharing.
    def lower(t) -> int | list:
        if t[0] == "atom":
            return t[1]
        kids = [lower(c) for c in t[1]]
        return (t[0], kids)

    lowered = [lower(t) for t in trees]
    # Create nodes bottom-up; an n-ary node is kept as a mutable list until shared.
    pending: dict[int, tuple[str, list[int]]] = {}

    def materialise(t) -> int:
        if isinstance(t, int):
            return t
        op, kids = t
        kid_ids = [materialise(k) for k in kids]
        if op == "not":
            key = ("not", kid_ids[0])
            if key not in node_ids:
                node_ids[key] = new_id()
                pending[node_ids[key]] = ("not", kid_ids)
            return node_ids[key]
        key = (op, tuple(sorted(kid_ids)))
        if key not in node_ids:
            node_ids[key] = new_id()
            pending[node_ids[key]] = (op, sorted(kid_ids))
        return node_ids[key]

    roots = [materialise(t) for t in lowered]
    # Share pairs per op among n-ary nodes (and/or), then split what remains.
    pair_ids: dict = {}
    for op in ("and", "or"):
        group = [kids for nid, (o, kids) in pending.items() if o == op and len(kids) > 2]
        _share_pairs(group, op, new_id, pair_ids)
    for (op, a, c), nid in pair_ids.items():
        pending[nid] = (op, [a, c])
    # Pair nodes may coincide with existing binary nodes: keep both (harmless, rare).
    final_nodes = []
    for k in range(len(nodes)):
        op, kids = pending[n_atoms + k]
        final_nodes.append(Node(op, tuple(kids)))

    # Levels: atoms are level 0; a node is one above its highest child.
    levels: dict[int, int] = {}

    def level(i: int) -> int:
        if i < n_atoms:
            return 0
        if i not in levels:
            levels[i] = 1 + max(level(c) for c in final_nodes[i - n_atoms].children)
        return levels[i]

    levels = [level(n_atoms + k) for k in range(len(final_nodes))]
    # Shared pair nodes were numbered after the nodes that use them: renumber by level.
    # Within a level, one op at a time and rule roots grouped by their consequent, so each
    # (level, op) is one stacked op and a term's rules are adjacent rows for a reduceat.
    root_key = {}
    for r, root in zip(rule_models, roots):
        if root >= n_atoms and r.consequents:
            c = r.consequents[0]
            out = rulebook.output(c.variable)
            terms = [t.name for t in getattr(out, "terms", ())]
            key = (out_index.get(c.variable, -1), terms.index(c.term) if c.term in terms else -1)
            root_key.setdefault(root - n_atoms, key)
    op_rank = {"not": 0, "and": 1, "or": 2}
    order = sorted(
        range(len(final_nodes)),
        key=lambda k: (levels[k], op_rank[final_nodes[k].op], root_key.get(k, (-1, -1)), k),
    )
    renumber = {n_atoms + old: n_atoms + new for new, old in enumerate(order)}

    def rn(i):
        return renumber.get(i, i)

    final_nodes = [Node(final_nodes[old].op, tuple(rn(c) for c in final_nodes[old].children)) for old in order]
    levels = [levels[old] for old in order]
    roots = [rn(r) for r in roots]

    # Inputs and outputs.
    inputs = tuple(
        InputPlan(i, v.name, v.signal_name, (float(v.range[0]), float(v.range[1])), v.out_of_range)
        for i, v in enumerate(rulebook.inputs)
    )
    rules = []
    for i, (r, root) in enumerate(zip(rule_models, roots)):
        cons = []
        for c in r.consequents:
            if c.variable not in out_index:
                raise PlanError(f"rule {i + 1} sets '{c.variable}', which is not an output")
            o = rulebook.outputs[out_index[c.variable]]
            if not isinstance(o, FuzzyOutput):
                raise PlanError(f"rule {i + 1} sets expression output '{o.name}'")
            t = next((k for k, term in enumerate(o.terms) if term.name == c.term), None)
            if t is None:
                raise PlanError(f"output '{o.name}' has no term '{c.term}'")
            cons.append((out_index[c.variable], t))
        line = r.span.line if r.span else None
        rules.append(RulePlan(i, root, float(r.weight), tuple(cons), _rule_text(r), line))

    outputs = []
    for j, o in enumerate(rulebook.outputs):
        if isinstance(o, FuzzyOutput):
            pairs = sorted(((r.index, t) for r in rules for (oo, t) in r.consequents if oo == j), key=lambda p: (p[1], p[0]))
            for term in o.terms:
                sugeno_shape = isinstance(term.membership, (Constant, Linear))
                if sugeno_shape != (rulebook.system == "sugeno"):
                    raise PlanError(f"output '{o.name}' term '{term.name}': {term.membership.type} does not fit a {rulebook.system} system")
                if isinstance(term.membership, Linear) and len(term.membership.coefficients) != len(inputs):
                    raise PlanError(f"output '{o.name}' term '{term.name}': linear needs {len(inputs)} coefficients, one per input")
            lo, hi = float(o.range[0]), float(o.range[1])
            outputs.append(FuzzyOutputPlan(j, o.name, (lo, hi), tuple(TermPlan(t.name, t.membership) for t in o.terms), float(o.no_fire_value), tuple(pairs)))
        else:
            reads = []
            for n in ex.names(o.expression):
                if n.name in b.inputs:
                    reads.append(("input", b.inputs[n.name]))
                elif n.name in out_index:
                    reads.append(("output", out_index[n.name]))
                else:
                    raise PlanError(f"expression output '{o.name}' reads '{n.name}', which is neither an input nor an output")
            outputs.append(ExpressionOutputPlan(j, o.name, None if o.range is None else (float(o.range[0]), float(o.range[1])), o.expression, tuple(reads)))

    return Plan(
        name=rulebook.name,
        system=rulebook.system,
        and_=ops.and_,
        or_=ops.or_,
        implication=ops.implication,
        aggregation=ops.aggregation,
        defuzzifier=ops.defuzzifier,
        inputs=inputs,
        rows=tuple(b.rows),
        atoms=tuple(b.atoms),
        nodes=tuple(final_nodes),
        rules=tuple(rules),
        outputs=tuple(outputs),
        order=_topological_outputs(rulebook),
        samples=samples,
        node_levels=tuple(levels),
    )
