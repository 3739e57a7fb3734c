"""The compile plan: a rulebook flattened into index tables, built once.

Everything later stages need is numbered here: inputs, the membership rows (one per input term a
rule reads), atoms (``x is [not] [hedges] t``), antecedent nodes (binary after common
subexpressions are shared), rules with their consequents, and outputs in evaluation order.
Names stay in the plan only as data (for ``explain`` and error messages); the lowered tables
refer to everything by index.
"""

from __future__ import annotations

import heapq
from collections import Counter
from dataclasses import dataclass, field
from graphlib import CycleError, TopologicalSorter
from itertools import combinations, count

from fuzzyc import expression as ex
from fuzzyc.membership import Constant, Linear
from fuzzyc.model import ExpressionOutput, FuzzyOutput, Rulebook
from fuzzyc.rules import HEDGES, And, Is, Not

DEFAULT_SAMPLES = 101


class PlanError(ValueError):
    """The rulebook cannot be compiled (the checker should have said so first)."""


class _Ranged:
    """``lo`` and ``hi``: the ends of a variable's ``range``, as floats."""

    @property
    def lo(self) -> float:
        return float(self.range[0])

    @property
    def hi(self) -> float:
        return float(self.range[1])


@dataclass(frozen=True)
class InputPlan(_Ranged):
    index: int
    name: str
    signal: str
    range: tuple[float, float]
    policy: str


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

    op: str  # "and" | "or" | "not" | "max" (the aggregation's max, from merged rules)
    children: tuple[int, ...]


@dataclass(frozen=True)
class RulePlan:
    index: int
    weight: float
    consequents: tuple[tuple[int, int], ...]  # (output index, term index)
    text: str
    line: int | None


@dataclass(frozen=True)
class TermPlan:
    name: str
    shape: object


@dataclass(frozen=True)
class FuzzyOutputPlan(_Ranged):
    index: int
    name: str
    range: tuple[float, float]
    terms: tuple[TermPlan, ...]
    no_fire: float
    units: tuple[tuple[int, tuple[tuple[int, float], ...]], ...] = ()
    """What the kernel aggregates: (term, ((root, weight), ...)) per unit; a unit's strength is
    ``agg(weight * firing)`` over its entries. A unit is a term where rules can be grouped by term
    before the grid (max aggregation, where its roots are the term's rules after merging; sum
    with prod; Sugeno), otherwise one (rule, term) pair."""
    unit_rules: tuple[tuple[int, ...], ...] | None = None
    """Per unit, the rule behind each of its entries; None where rules were merged (then an
    entry may stand for several rules and a rule's weight is not its own)."""

    @property
    def unit_terms(self) -> tuple[int, ...]:
        return tuple(t for t, _ in self.units)


@dataclass(frozen=True)
class ExpressionOutputPlan:
    index: int
    name: str
    range: tuple[float, float] | None
    expression: object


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
    def fuzzy_outputs(self) -> tuple[FuzzyOutputPlan, ...]:
        return tuple(o for o in self.outputs if isinstance(o, FuzzyOutputPlan))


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
        self.leaf_ids: dict[tuple, int] = {}  # (variable, term, hedges, negated): a rule table reads each often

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
        key = (leaf.variable, leaf.term, tuple(leaf.hedges), bool(leaf.negated))
        if key not in self.leaf_ids:
            if leaf.variable not in self.inputs:
                raise PlanError(f"rule reads '{leaf.variable}', which is not an input")
            power = 1.0
            for hedge in leaf.hedges:
                if hedge not in HEDGES:
                    raise PlanError(f"unknown hedge '{hedge}'")
                power *= HEDGES[hedge]
            atom = Atom(self.row(self.inputs[leaf.variable], leaf.term), power, bool(leaf.negated))
            self.leaf_ids[key] = self.intern(atom)
        return self.leaf_ids[key]

    def intern(self, atom: Atom) -> int:
        if atom not in self.atom_ids:
            self.atom_ids[atom] = len(self.atoms)
            self.atoms.append(atom)
        return self.atom_ids[atom]

    def tree(self, a):
        """An antecedent as hashable data: an atom id, or (op, children sorted by ``_key``) with
        nested same-op nodes merged."""
        if isinstance(a, Is):
            return self.atom(a)
        if isinstance(a, Not):
            inner = self.tree(a.item)
            if isinstance(inner, int) and not self.atoms[inner].negated:
                # not (x is [hedges] t) is x is not [hedges] t: 1 - mu^p, one atom. Not twice
                # stays 1 - (1 - mu^p), as the toolbox rounds it (0 where mu^p < 1e-16)
                atom = self.atoms[inner]
                return self.intern(Atom(atom.row, atom.power, not atom.negated))
            return ("not", (inner,))
        op = "and" if isinstance(a, And) else "or"
        children = []
        for item in a.items:
            child = self.tree(item)
            if isinstance(child, tuple) and child[0] == op:
                children.extend(child[1])  # and/or are associative: flatten
            else:
                children.append(child)
        return children[0] if len(children) == 1 else (op, tuple(sorted(children, key=_key)))


def _pairs(kids: list) -> set:
    """The operand pairs of one n-ary node (none for a binary one). Duplicates count: with prod,
    ``x and x`` is x^2."""
    return set(combinations(sorted(kids), 2)) if len(kids) > 2 else set()


def _share_pairs(nary: list[list], op: str, next_id, pair_ids: dict) -> None:
    """Greedy common-subexpression sharing for one commutative, associative op: repeatedly
    replace the pair of operands shared by most nodes (ties: the smallest pair) with one new
    node, so a table of rules like ``a_i and b_j and c_k`` costs i*j + i*j*k binary ops instead
    of 2*i*j*k. Pair counts are kept up to date per changed node (a heap with stale entries
    skipped), so the cost grows with the rules, not with their square."""
    held = [_pairs(kids) for kids in nary]
    counts: dict[tuple, int] = {}
    users: dict[tuple, list] = {}  # nodes that held the pair at some time: checked when it is taken
    for i, pairs in enumerate(held):
        for pair in pairs:
            counts[pair] = counts.get(pair, 0) + 1
            users.setdefault(pair, []).append(i)
    heap = [(-c, pair) for pair, c in counts.items()]
    heapq.heapify(heap)

    def replace(i: int, a: int, b: int) -> None:
        kids = nary[i]
        key = (op, a, b) if a <= b else (op, b, a)
        nid = pair_ids.get(key)
        if nid is None:
            nid = pair_ids[key] = next_id()
        kids.remove(a)
        kids.remove(b)
        kids.insert(0, nid)
        old, new = held[i], _pairs(kids)
        for pair in old - new:  # its heap entry now counts too high: fixed when it surfaces
            c = counts[pair] - 1
            if c:
                counts[pair] = c
            else:
                del counts[pair]
        for pair in new - old:
            c = counts[pair] = counts.get(pair, 0) + 1
            users.setdefault(pair, []).append(i)
            heapq.heappush(heap, (-c, pair))
        held[i] = new

    while counts:
        while -heap[0][0] != counts.get(heap[0][1], 0):
            _, stale = heapq.heappop(heap)  # its count changed since: push it again as it is now
            if counts.get(stale, 0):
                heapq.heappush(heap, (-counts[stale], stale))
        count, pair = -heap[0][0], heap[0][1]
        if count >= 2:
            holders = sorted({i for i in users.pop(pair) if pair in held[i]})
            for i in holders:
                replace(i, *pair)
            # a node with the pair twice (x, x, y, y) still holds it once
            users.setdefault(pair, []).extend(i for i in holders if pair in held[i])
        else:  # no more sharing: split the rest left to right
            for i, kids in enumerate(nary):
                if len(kids) > 2:
                    replace(i, kids[0], kids[1])


def _topological_outputs(rulebook: Rulebook) -> tuple[int, ...]:
    """Output indices in an order where an expression output follows the outputs it reads."""
    names = {o.name: i for i, o in enumerate(rulebook.outputs)}
    reads = {
        i: [names[n.name] for n in ex.names(o.expression) if n.name in names and rulebook.input(n.name) is None]
        if isinstance(o, ExpressionOutput)
        else []
        for i, o in enumerate(rulebook.outputs)
    }
    try:
        return tuple(TopologicalSorter(reads).static_order())
    except CycleError as error:  # each output in its cycle reads the one before it: name them as read
        cycle = " -> ".join(rulebook.outputs[j].name for j in reversed(error.args[1]))
        raise PlanError(f"outputs depend on each other in a cycle: {cycle}") from None


def _key(item):
    """A deterministic order for antecedent items (atom ids and canonical subtrees)."""
    if isinstance(item, int):
        return (0, item, ())
    return (1, item[0], tuple(_key(k) for k in item[1]))


def _conjunction(tree) -> tuple:
    return tree[1] if isinstance(tree, tuple) and tree[0] == "and" else (tree,)


MAX_MERGE = 1000


def _merge_rules(conjs: list[tuple]) -> list[tuple]:
    """Rules of one term (equal weights) as conjunctions, merged under the term's max:
    ``max(min(C, x), min(C, y)) = min(C, max(x, y))`` (also for prod, on degrees >= 0), and a
    rule implied by another (a superset of its items) is dropped, since it never fires higher.

    Each round merges the largest group of rules that differ in one item (the first such group
    in rule order on a tie) into one rule, placed last. The groups and the subset index are kept
    up to date as rules come and go, not rebuilt per round: 3 125 rules took 608 rebuilds."""
    conjs = list(dict.fromkeys(tuple(sorted(c, key=_key)) for c in conjs))
    if len(conjs) > MAX_MERGE:
        return conjs
    return _Merger(conjs).run()


class _Merger:
    """The state of ``_merge_rules``: live rules by sequence number (their order), each rule's
    item set, which rules hold each item, and the groups ``rest -> {rule: (sequence, item index,
    removed item)}`` with a lazy heap of (-size, first member's place, rest)."""

    def __init__(self, conjs: list[tuple]):
        self.seq = count()
        self.live: dict[int, tuple] = {}
        self.ids: dict[tuple, int] = {}
        self.sets: dict[int, frozenset] = {}
        self.holders: dict[object, set[int]] = {}
        self.groups: dict[tuple, dict[int, tuple]] = {}
        self.heap: list = []
        for c in conjs:
            self._add(c)
        smallest = min((len(s) for s in self.sets.values()), default=0)
        for j in [j for j in self.live if len(self.sets[j]) > smallest and self._subsets(self.sets[j])]:
            self._remove(j)

    def _subsets(self, items: frozenset) -> set[int]:
        """Rules whose item set is a proper subset of ``items``."""
        hits: Counter = Counter(j for x in items for j in self.holders.get(x, ()))
        return {j for j, n in hits.items() if n == len(self.sets[j]) < len(items)}

    def _supersets(self, items: frozenset) -> set[int]:
        """Rules whose item set is a proper superset of ``items``."""
        found = None
        for x in items:
            found = set(self.holders.get(x, ())) if found is None else found & self.holders.get(x, set())
        return {j for j in found or () if len(self.sets[j]) > len(items)}

    def _push(self, rest: tuple) -> None:
        members = self.groups[rest]
        if len(members) >= 2:
            heapq.heappush(self.heap, (-len(members), min(members.values())[:2], rest))

    def _add(self, c: tuple) -> None:
        j = next(self.seq)
        self.live[j], self.ids[c], self.sets[j] = c, j, frozenset(c)
        for x in self.sets[j]:
            self.holders.setdefault(x, set()).add(j)
        for i, x in enumerate(c):
            rest = c[:i] + c[i + 1 :]
            members = self.groups.setdefault(rest, {})
            if j not in members:
                members[j] = (j, i, x)
                self._push(rest)

    def _remove(self, j: int) -> None:
        c = self.live.pop(j)
        del self.ids[c]
        for x in self.sets.pop(j):
            self.holders[x].discard(j)
        for i in range(len(c)):
            rest = c[:i] + c[i + 1 :]
            if self.groups[rest].pop(j, None) is not None:
                self._push(rest)

    def _best(self):
        while self.heap:
            size, place, rest = self.heap[0]
            members = self.groups[rest]
            if len(members) == -size and len(members) >= 2 and min(members.values())[:2] == place:
                return rest, members
            heapq.heappop(self.heap)
        return None

    def run(self) -> list[tuple]:
        # Items are a multiset (with prod, "x and x" is x^2): take one occurrence out at a time.
        # Each merge replaces >= 2 distinct rules by one, so the loop ends.
        while (best := self._best()) is not None:
            rest, members = best
            flat = []
            for _, _, x in sorted(members.values()):
                flat.extend(x[1] if isinstance(x, tuple) and x[0] == "max" else (x,))
            item = ("max", tuple(sorted(dict.fromkeys(flat), key=_key)))
            merged = tuple(sorted(rest + (item,), key=_key))
            for j in list(members):
                self._remove(j)
            if merged in self.ids:  # the same rule already stands (in its place)
                continue
            items = frozenset(merged)
            if self._subsets(items):
                continue  # implied by a rule that stays
            for j in self._supersets(items):
                self._remove(j)
            self._add(merged)
        return [self.live[j] for j in sorted(self.live)]


def build_plan(rulebook: Rulebook, merge_rules: bool = True) -> Plan:
    """Number everything once; raise PlanError for what cannot be compiled.

    ``merge_rules=False`` keeps one entry per rule (``unit_rules``), so each rule's weight can be
    a parameter of its own (``fuzzyc.fit``); the kernel computes the same values either way."""
    ops = rulebook.operators
    b = _Builder(rulebook)
    out_index = {o.name: i for i, o in enumerate(rulebook.outputs)}
    rule_models = rulebook.expanded_rules()

    # Consequents first: they decide how rules are grouped.
    consequents = []
    term_index = [  # the first term of each name, as a search would find it
        {term.name: k for k, term in reversed(list(enumerate(o.terms)))} if isinstance(o, FuzzyOutput) else {}
        for o in rulebook.outputs
    ]
    for i, r in enumerate(rule_models):
        cons = []
        for c in r.consequents:
            if c.variable not in out_index:
                raise PlanError(f"rule {i + 1} sets '{c.variable}', which is not an output")
            o = rulebook.outputs[out_index[c.variable]]
            if not isinstance(o, FuzzyOutput):
                raise PlanError(f"rule {i + 1} sets expression output '{o.name}'")
            t = term_index[out_index[c.variable]].get(c.term)
            if t is None:
                raise PlanError(f"output '{o.name}' has no term '{c.term}'")
            cons.append((out_index[c.variable], t))
        consequents.append(tuple(cons))

    trees = [b.tree(r.antecedent) for r in rule_models]
    n_atoms = len(b.atoms)
    weights = [float(r.weight) for r in rule_models]
    mamdani = rulebook.system == "mamdani"
    merge = mamdani and ops.aggregation == "max" and merge_rules
    # rules grouped by term before the grid where agg(impl(w_r, mu_t)) over a term's rules is
    # impl(agg(w_r), mu_t): max with either implication, sum with prod; Sugeno sums levels
    by_term = not mamdani or ops.aggregation == "max" or (ops.aggregation == "sum" and ops.implication == "prod")

    # Units per fuzzy output, as trees: what the kernel aggregates.
    unit_trees: dict[int, list[tuple[int, list[tuple[object, float]]]]] = {}
    rules_of_units: dict[int, list[tuple[int, ...]] | None] = {}
    for j, o in enumerate(rulebook.outputs):
        if not isinstance(o, FuzzyOutput):
            continue
        pairs = [(r, t) for r in range(len(rule_models)) for (oo, t) in consequents[r] if oo == j]
        units = []
        if by_term:
            for t in sorted({t for _, t in pairs}):
                members = [r for r, tt in pairs if tt == t]
                entries = []
                if merge:
                    for w in sorted({weights[r] for r in members}):
                        group = [_conjunction(trees[r]) for r in members if weights[r] == w]
                        for conj in _merge_rules(group):
                            entries.append((("and", conj) if len(conj) > 1 else conj[0], w))
                else:
                    entries = [(trees[r], weights[r]) for r in members]
                units.append((t, entries))
            rules_of_units[j] = None if merge else [tuple(r for r, tt in pairs if tt == t) for t, _ in units]
        else:
            ordered = sorted(pairs, key=lambda p: (p[1], p[0]))
            units = [(t, [(trees[r], weights[r])]) for r, t in ordered]
            rules_of_units[j] = [(r,) for r, _ in ordered]
        unit_trees[j] = units

    node_ids: dict = {}
    pending: dict[int, tuple[str, list[int]]] = {}  # node id -> (op, children), numbered on from the atoms
    new_id = count(n_atoms).__next__

    def materialise(t) -> int:
        if isinstance(t, int):
            return t
        op, kids = t
        kid_ids = [materialise(k) for k in kids]
        if op == "not":
            key = ("not", kid_ids[0])
        else:
            kid_ids = sorted(kid_ids)
            if len(kid_ids) == 1:
                return kid_ids[0]
            key = (op, tuple(kid_ids))
        if key not in node_ids:
            node_ids[key] = new_id()
            pending[node_ids[key]] = (op, list(kid_ids))
        return node_ids[key]

    unit_roots = {
        j: [(t, [(materialise(tree), w) for tree, w in entries]) for t, entries in units]
        for j, units in unit_trees.items()
    }

    pair_ids: dict = {}
    for op in ("and", "or", "max"):
        group = [kids for nid, (o, kids) in pending.items() if o == op and len(kids) > 2]
        _share_pairs(group, op, new_id, pair_ids)
    for (op, a, c), nid in pair_ids.items():
        pending[nid] = (op, [a, c])
    final_nodes = [Node(pending[n_atoms + k][0], tuple(pending[n_atoms + k][1])) for k in range(len(pending))]

    levels: dict[int, int] = {}

    def level(i: int) -> int:
        if i < n_atoms:
            return 0
        if i not in levels:
            levels[i] = 1 + max(level(c) for c in final_nodes[i - n_atoms].children)
        return levels[i]

    levels = [level(n_atoms + k) for k in range(len(final_nodes))]
    # Renumber by level (shared pair nodes were created after their users); within a level one
    # op at a time, so each (level, op) is one stacked op, and unit roots in unit order, so the
    # members' gather reads adjacent rows (6 % of the numpy interpreter's time at 100 000 rows).
    root_key = {}
    for j, units in unit_roots.items():
        for u, (_, entries) in enumerate(units):
            for root, _ in entries:
                if root >= n_atoms:
                    root_key.setdefault(root - n_atoms, (j, u))
    op_rank = {"not": 0, "and": 1, "or": 2, "max": 3}
    order = sorted(
        range(len(final_nodes)),
        key=lambda k: (levels[k], op_rank[final_nodes[k].op], root_key.get(k, (-1, -1)), k),
    )
    renumber = {n_atoms + old: n_atoms + new for new, old in enumerate(order)}

    def rn(i):
        return renumber.get(i, i)

    final_nodes = [Node(final_nodes[old].op, tuple(rn(c) for c in final_nodes[old].children)) for old in order]
    levels = [levels[old] for old in order]

    inputs = tuple(
        InputPlan(i, v.name, v.signal_name, (float(v.range[0]), float(v.range[1])), v.out_of_range)
        for i, v in enumerate(rulebook.inputs)
    )
    rules = []
    for i, r in enumerate(rule_models):
        line = r.span.line if r.span else None
        rules.append(RulePlan(i, weights[i], consequents[i], _rule_text(r), line))

    outputs = []
    for j, o in enumerate(rulebook.outputs):
        if isinstance(o, FuzzyOutput):
            for term in o.terms:
                sugeno_shape = isinstance(term.membership, (Constant, Linear))
                if sugeno_shape != (rulebook.system == "sugeno"):
                    raise PlanError(
                        f"output '{o.name}' term '{term.name}': {term.membership.type} does not fit a "
                        f"{rulebook.system} system"
                    )
                if isinstance(term.membership, Linear) and len(term.membership.coefficients) != len(inputs):
                    raise PlanError(
                        f"output '{o.name}' term '{term.name}': linear needs {len(inputs)} coefficients, one per input"
                    )
            units = tuple((t, tuple((rn(root), w) for root, w in entries)) for t, entries in unit_roots[j])
            lo, hi = float(o.range[0]), float(o.range[1])
            outputs.append(
                FuzzyOutputPlan(
                    j,
                    o.name,
                    (lo, hi),
                    tuple(TermPlan(t.name, t.membership) for t in o.terms),
                    float(o.no_fire_value),
                    units,
                    None if rules_of_units[j] is None else tuple(rules_of_units[j]),
                )
            )
        else:
            for n in ex.names(o.expression):
                if n.name not in b.inputs and n.name not in out_index:
                    raise PlanError(
                        f"expression output '{o.name}' reads '{n.name}', which is neither an input nor an output"
                    )
            rng = None if o.range is None else (float(o.range[0]), float(o.range[1]))
            outputs.append(ExpressionOutputPlan(j, o.name, rng, o.expression))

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
        node_levels=tuple(levels),
    )
