"""Hypothesis draws that depend on the strategies and the seed alone, not on what was imported.

Recent Hypothesis versions now and then draw a literal they collected from the source of every
non-test module in ``sys.modules`` (its "local constants"). So a derandomised test's examples
change with the ``fuzzyc`` modules the process happened to import before it, and with any literal
edited anywhere in ``fuzzyc``: moving a module out of the package changed the rulebooks the
property tests saw. Without that pool a seed gives the same examples in every process.

Hypothesis has no setting for this; the pool is read through one private function, replaced
here. ``tests/test_stable_draws.py`` fails if a new Hypothesis reads it another way.
"""

from __future__ import annotations

import contextlib

try:
    from hypothesis.internal.conjecture import providers
except ImportError:  # a Hypothesis older than the module, and than the pool
    providers = None


def _no_code_constants():
    return providers.Constants()


@contextlib.contextmanager
def code_constants_ignored():
    """Within: Hypothesis draws no literals from the imported modules' source (its global
    constants, the same in every process, stay)."""
    if not hasattr(providers, "_get_local_constants"):  # a Hypothesis before the pool existed (or None)
        yield
        return
    previous = providers._get_local_constants
    providers._get_local_constants = _no_code_constants
    providers.CONSTANTS_CACHE.cache.clear()  # it holds the pool filtered per kind of draw
    try:
        yield
    finally:
        providers._get_local_constants = previous
        providers.CONSTANTS_CACHE.cache.clear()
