"""Loading and checking grow with the rulebook, no faster: a generated rulebook of 3 125 rules
(5 inputs x 5 terms, one rule per cell) reads and checks in well under two seconds of CPU each
(about 0.4 s each on the development machine; before the rule-line reader, reading took 2.2 s)."""

import time

from grid_rulebooks import grid_rulebook

from fuzzyc.checker import check
from fuzzyc.read_fz import read_fz

LIMIT = 1.5  # CPU seconds: the 1 s on an idle core, with room for a loaded one


def _cpu(fn):
    start = time.process_time()
    out = fn()
    return time.process_time() - start, out


def test_a_3125_rule_rulebook_loads_and_checks_in_bounded_time():
    text = grid_rulebook(5, 5)
    read_fz(grid_rulebook(2, 2), "warm.fz")  # the grammar's parser is built once per process
    seconds, (rulebook, problems, _) = _cpu(lambda: read_fz(text, "grid.fz"))
    assert not problems and len(rulebook.rules) == 3125
    assert seconds < LIMIT, f"reading took {seconds:.2f} s"
    seconds, found = _cpu(lambda: check(rulebook))
    assert not any(d.severity == "error" for d in found)
    assert seconds < LIMIT, f"checking took {seconds:.2f} s"
