"""Loading, checking and compiling grow with the rulebook, no faster: a generated rulebook of 3 125
rules (5 inputs x 5 terms, one rule per cell) reads, checks and compiles in well under two seconds
of CPU each (about 0.4 s each on the development machine; before the rule-line reader, reading
took 2.2 s; before the planner kept its merge groups up to date, compiling took 2.2-2.8 s)."""

import gc
import time

from grid_rulebooks import grid_rulebook

import fuzzyc
from fuzzyc.checker import check
from fuzzyc.read_fz import read_fz

LIMIT = 1.5  # CPU seconds: the 1 s on an idle core, with room for a loaded one


def _cpu(fn):
    """CPU seconds of ``fn()`` with the objects that already exist frozen out of the cyclic
    collector: in the full suite earlier tests leave millions of tracked objects alive, and every
    full collection the reader's allocations trigger walked them all (3M small dicts alone took a
    read from 0.42 s to 0.65 s; the full suite measured 1.75 s). Frozen, what is timed is the
    reader's own work, as in a user's process."""
    gc.collect()
    gc.freeze()
    try:
        start = time.process_time()
        out = fn()
        return time.process_time() - start, out
    finally:
        gc.unfreeze()


def test_a_3125_rule_rulebook_loads_and_checks_in_bounded_time():
    text = grid_rulebook(5, 5)
    read_fz(grid_rulebook(2, 2), "warm.fz")  # the grammar's parser is built once per process
    seconds, (rulebook, problems, _) = _cpu(lambda: read_fz(text, "grid.fz"))
    assert not problems and len(rulebook.rules) == 3125
    assert seconds < LIMIT, f"reading took {seconds:.2f} s"
    seconds, found = _cpu(lambda: check(rulebook))
    assert not any(d.severity == "error" for d in found)
    assert seconds < LIMIT, f"checking took {seconds:.2f} s"


def test_a_3125_rule_rulebook_compiles_in_bounded_time():
    rulebook = fuzzyc.loads(grid_rulebook(5, 5))
    fuzzyc.compile(fuzzyc.loads(grid_rulebook(2, 2)))  # imports and the compiled loop: once per process
    seconds, kernel = _cpu(lambda: fuzzyc.compile(rulebook))
    assert seconds < LIMIT, f"compiling took {seconds:.2f} s"
    assert kernel.row(*[0.3] * 5)[0] >= 0
