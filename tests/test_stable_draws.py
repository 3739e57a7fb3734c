"""The generated rulebooks are a function of the strategies alone: a fresh process draws the same
sample as one that imported other modules and drew other examples first."""

import os
import subprocess
import sys
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st
from rulebook_strategies import sample, shapes

TESTS = Path(__file__).parent

FRESH = """
import conftest  # the profile the suite runs with
from rulebook_strategies import sample
print(repr((sample(), sample(smooth_out=False))))
"""


def test_sample_is_the_same_whatever_was_imported_or_drawn_before():
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
    fresh = subprocess.run(
        [sys.executable, "-c", FRESH], capture_output=True, text=True, env=env, cwd=TESTS, check=True
    ).stdout.strip()

    # modules with literals of their own that the fresh process never imported, and other draws
    import fuzzyc.fit.api  # noqa: F401
    import fuzzyc.interop.fcl  # noqa: F401
    import fuzzyc.interop.fll  # noqa: F401

    @settings(max_examples=20, database=None)
    @given(shapes(-1.0, 1.0), st.floats(-1e3, 1e3))
    def other_draws(shape, x):
        pass

    other_draws()
    here = repr((sample.__wrapped__(), sample.__wrapped__(smooth_out=False)))
    assert here == fresh
    assert len(set(map(repr, sample()))) == len(sample())  # independent draws, no near copies repeated
