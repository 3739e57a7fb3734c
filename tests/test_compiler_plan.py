"""The planner's common-subexpression sharing: the incremental version takes the same pairs, in
the same order, as the plain greedy rule it implements (recount every pair, take the most shared,
ties to the smallest), on random n-ary nodes. And the order it computes outputs in: an expression
output after those it reads, and outputs that read each other a PlanError naming the cycle."""

from collections import Counter
from itertools import count

import numpy as np
import pytest

from fuzzyc.compiler.plan import PlanError, _share_pairs, build_plan
from fuzzyc.loader import parse


def _greedy(nary, op, next_id, pair_ids):
    """The rule as stated, recounting everything each round (quadratic in the nodes)."""
    while True:
        counts = Counter()
        for kids in nary:
            if len(kids) > 2:
                s = sorted(kids)
                counts.update({(s[i], s[j]) for i in range(len(s)) for j in range(i + 1, len(s))})
        if not counts:
            return
        pair, c = max(counts.items(), key=lambda kv: (kv[1], -kv[0][0], -kv[0][1]))
        for kids in nary:
            if len(kids) <= 2:
                continue
            if c < 2:
                a, b = kids[0], kids[1]
            elif pair[0] in kids and pair[1] in kids and (pair[0] != pair[1] or kids.count(pair[0]) >= 2):
                a, b = pair
            else:
                continue
            key = (op, min(a, b), max(a, b))
            if key not in pair_ids:
                pair_ids[key] = next_id()
            kids.remove(a)
            kids.remove(b)
            kids.insert(0, pair_ids[key])


@pytest.mark.parametrize("seed", range(200))
def test_incremental_pair_sharing_equals_the_greedy_rule(seed):
    rng = np.random.default_rng(seed)
    atoms = int(rng.integers(3, 12))
    nodes = [[int(a) for a in rng.integers(0, atoms, int(rng.integers(1, 7)))] for _ in range(int(rng.integers(1, 60)))]
    results = []
    for share in (_share_pairs, _greedy):
        nary, pair_ids, ids = [list(k) for k in nodes], {}, count(1000)
        share(nary, "and", ids.__next__, pair_ids)
        results.append((nary, pair_ids))
    assert results[0] == results[1]
    assert all(len(kids) <= 2 for kids in results[0][0])


def _unchecked(outputs: str):
    """A model as the reader builds it, before the checker (which rejects a cycle first)."""
    rulebook, _ = parse("rulebook t\ninput x [0, 1]\n" + outputs)
    return rulebook


def test_an_expression_output_is_computed_after_the_outputs_it_reads():
    rulebook = _unchecked(
        "output c [0, 2] = b + 1\noutput a [0, 1] = x\noutput b [0, 2] = a * 2\noutput d [0, 3] = c + a\n"
    )
    order = build_plan(rulebook).order
    assert sorted(order) == [0, 1, 2, 3]
    position = {o: k for k, o in enumerate(order)}
    for reader, read in ((0, 2), (2, 1), (3, 0), (3, 1)):
        assert position[read] < position[reader]


def test_outputs_that_read_each_other_are_a_plan_error_that_names_the_cycle_as_read():
    rulebook = _unchecked("output z [0, 1] = a\noutput a [0, 1] = b\noutput b [0, 1] = c\noutput c [0, 1] = a + x\n")
    with pytest.raises(PlanError, match=r"in a cycle: (a -> b -> c -> a|b -> c -> a -> b|c -> a -> b -> c)$"):
        build_plan(rulebook)
